# The planning core: collision checking against its brute-force rule, the
# IK goal regions and OMPL planning with each of its outcomes.
natmo_add_test(test_planning ${CMAKE_CURRENT_LIST_DIR}/test_planning.cpp)
# Its own executable: it replaces the global allocation functions.
natmo_add_test(test_planning_no_alloc
  ${CMAKE_CURRENT_LIST_DIR}/test_planning_no_alloc.cpp)
