# Collision meshes: reading, the sphere fit and its cache, URDF meshes.
natmo_add_test(test_mesh ${CMAKE_CURRENT_LIST_DIR}/test_mesh.cpp)
