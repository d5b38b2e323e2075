# natmo::mbm - the MotionBenchMaker reader: a request's start and goal, and
# the problems of a benchmark folder. `natmo bench mbm` and tests/test_mbm
# link it; always built (the benchmarks in bench/ are optional).
find_package(yaml-cpp REQUIRED)
add_library(natmo_mbm STATIC src/mbm_problem.cpp)
add_library(natmo::mbm ALIAS natmo_mbm)
target_include_directories(natmo_mbm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(natmo_mbm
  PUBLIC natmo::model Eigen3::Eigen
  PRIVATE yaml-cpp fmt::fmt natmo_warnings)
