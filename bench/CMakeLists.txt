# Benchmarks (not part of CI): -DNATMO_BUILD_BENCH=ON, or scripts/bench.sh.
find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)

# The URDF -> KDL converter of the oracle tests; tests/kdl.cmake defines the
# same target when the tests are built.
if(NOT TARGET natmo_kdl_chain)
  add_library(natmo_kdl_chain STATIC ${PROJECT_SOURCE_DIR}/tests/kdl_chain.cpp)
  target_include_directories(natmo_kdl_chain PUBLIC
    ${PROJECT_SOURCE_DIR}/tests ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(natmo_kdl_chain
    PUBLIC ${orocos_kdl_LIBRARIES} Eigen3::Eigen
    PRIVATE urdfdom::urdfdom_model natmo_warnings)
endif()

# The console table and the per-name medians every benchmark's own summary
# table reads, and the default repetitions.
add_library(natmo_bench_reporter STATIC bench_reporter.cpp)
target_include_directories(natmo_bench_reporter PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(natmo_bench_reporter PUBLIC benchmark::benchmark
                      PRIVATE natmo_warnings)

# natmo against Orocos KDL: FK + Jacobian, gravity, RNEA, mass matrix,
# forward dynamics on panda_arm and puma560.
add_executable(bench_dynamics bench_dynamics.cpp)
target_link_libraries(bench_dynamics PRIVATE natmo::runtime natmo_kdl_chain
                      natmo_bench_reporter natmo_warnings)

# The compiled law of a full panda task (590 obstacle pairs) against the same
# law from KDL + FCL without culling, and a 10 s simulation of that task.
add_executable(bench_law bench_law.cpp)
target_link_libraries(bench_law PRIVATE natmo::runtime natmo_kdl_chain
                      natmo_bench_reporter natmo_warnings)

# The compiler on a generated 1,000-line task file: parse, check, lower, and
# check + lower together (target: under 5 ms).
add_executable(bench_compiler bench_compiler.cpp)
target_link_libraries(bench_compiler PRIVATE natmo::compiler
                      natmo_bench_reporter natmo_warnings)

# The sphere fit of a 50,000-triangle collision mesh and its cached load
# (targets: under 1 s and under 10 ms).
add_executable(bench_mesh bench_mesh.cpp)
target_link_libraries(bench_mesh PRIVATE natmo::model natmo_bench_reporter
                      natmo_warnings)
