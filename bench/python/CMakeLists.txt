# The overhead of one law.torque call from Python over the C++ law
# (law_overhead.py; figures in docs/api.md). bench_law_call times the C++
# side; built with the Python module, as it is only useful next to it.
add_executable(bench_law_call bench_law_call.cpp)
target_link_libraries(bench_law_call PRIVATE natmo::compiler natmo::runtime
                      fmt::fmt natmo_warnings)
