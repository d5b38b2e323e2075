natmo_add_test(test_law ${CMAKE_CURRENT_LIST_DIR}/test_law.cpp)
natmo_add_test(test_cull ${CMAKE_CURRENT_LIST_DIR}/test_cull.cpp)
