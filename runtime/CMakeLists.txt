# natmo::runtime - the compiled law, the reference evaluator of a task's
# potential, simulation, stall detection and classification, and the
# expectations. On natmo::model (and so natmo::ir); replanning reaches it
# through the Replanner interface (runtime/replanner.hpp), which
# natmo::planning implements.
add_library(natmo_runtime
  src/enums.cpp
  src/law.cpp
  src/potentials.cpp
  src/path_following.cpp
  src/path_timing.cpp
  src/limit_watch.cpp
  src/sequence.cpp
  src/simulation.cpp
  src/stall.cpp
  src/expectations.cpp
  src/sweep.cpp
)
add_library(natmo::runtime ALIAS natmo_runtime)
target_include_directories(natmo_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(natmo_runtime
  PUBLIC natmo::model Eigen3::Eigen fmt::fmt
  PRIVATE $<BUILD_INTERFACE:natmo_warnings>)
natmo_install_library(natmo_runtime runtime)
