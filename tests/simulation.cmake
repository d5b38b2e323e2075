# The simulated plant, energy watch, convergence, penetration and divergence
# (test_simulation.cpp), and stall detection and classification
# (test_stall.cpp). The speed figure is a hidden test: run
#   test_simulation "[.speed]"
natmo_add_test(test_simulation
  ${CMAKE_CURRENT_LIST_DIR}/test_simulation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_stall.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_limit_watch.cpp
  LIBS natmo::compiler)
# Its own executable: it replaces the global allocation functions.
natmo_add_test(test_sim_no_alloc ${CMAKE_CURRENT_LIST_DIR}/test_sim_no_alloc.cpp)
