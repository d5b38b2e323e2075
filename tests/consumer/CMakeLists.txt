# A program outside natmo's build that uses the installed package, as a user's
# would: the install test (tests/consumer.cmake) configures and builds it
# against a temporary prefix.
cmake_minimum_required(VERSION 3.20)
project(natmo_consumer LANGUAGES CXX)

find_package(natmo 0.1 REQUIRED)

add_executable(consumer consumer.cpp)
target_compile_features(consumer PRIVATE cxx_std_20)
# natmo::planning (OMPL replanning) is not needed here; it is linked to
# test that its exported dependencies resolve.
target_link_libraries(consumer PRIVATE natmo::compiler natmo::runtime
                      natmo::planning)
