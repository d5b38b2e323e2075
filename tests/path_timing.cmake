# Timing a joint-space path under velocity and acceleration limits.
natmo_add_test(test_path_timing ${CMAKE_CURRENT_LIST_DIR}/test_path_timing.cpp)
