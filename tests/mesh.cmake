# Collision meshes: reading, the sphere fit and its cache, URDF meshes.
natmo_add_test(test_mesh ${CMAKE_CURRENT_LIST_DIR}/test_mesh.cpp)
# Mesh robots through the natmo command (inspect, test).
natmo_add_test(test_mesh_cli ${CMAKE_CURRENT_LIST_DIR}/test_mesh_cli.cpp
               LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_mesh_cli PRIVATE NATMO_EXE="$<TARGET_FILE:natmo>")
add_dependencies(test_mesh_cli natmo)
