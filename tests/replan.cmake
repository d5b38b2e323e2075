# Replanning on stall: waypoint funnels, stall -> replan -> converged, and
# every failure status (test_replan.cpp).
natmo_add_test(test_replan ${CMAKE_CURRENT_LIST_DIR}/test_replan.cpp)
