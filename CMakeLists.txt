cmake_minimum_required(VERSION 3.20)
project(natmo VERSION 0.1.0 DESCRIPTION "Robot tasks as potential fields"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NATMO_BUILD_TESTS "Build the unit, golden and conformance tests" ON)
option(NATMO_BUILD_BENCH "Build the benchmarks in bench/ (not part of CI)" OFF)
option(NATMO_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(NATMO_BUILD_PYTHON
       "Build the Python module (skipped without pybind11 and numpy)" ON)
include(cmake/natmo_arch.cmake)
include(cmake/natmo_install.cmake)
include(cmake/natmo_embed.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# Warnings on, for our own targets only.
add_library(natmo_warnings INTERFACE)
target_compile_options(natmo_warnings INTERFACE -Wall -Wextra)
# With AVX on, GCC 12's -Warray-bounds flags Eigen's 32-byte packet loops
# where a 2- or 3-vector is copied into a dynamic one, on paths that only
# run for 4 or more entries: a false positive inside Eigen's headers.
if(NATMO_ARCH_FLAGS AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(natmo_warnings INTERFACE -Wno-array-bounds)
endif()

# Sanitizers for every target, in a build directory of their own (off by
# default): -DNATMO_SANITIZE=address,undefined. A report ends the program, so
# that a test with one fails.
set(NATMO_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined (empty: none)")
if(NATMO_SANITIZE)
  add_compile_options(-fsanitize=${NATMO_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${NATMO_SANITIZE})
  # A program that loads natmo as a plug-in (Python) needs the address
  # sanitizer's runtime preloaded, and the C++ runtime with it (the
  # sanitizer finds the C++ runtime's exception functions when it starts);
  # the tests that do so use this LD_PRELOAD list.
  if(NATMO_SANITIZE MATCHES "address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE asan_runtime
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER}
                            -print-file-name=libstdc++.so
                    OUTPUT_VARIABLE cxx_runtime
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(NATMO_ASAN_RUNTIME "${asan_runtime}:${cxx_runtime}")
  endif()
endif()

# Fuzzing: every library gets the sanitizer coverage; fuzz/ has the targets.
if(NATMO_BUILD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address -g)
  add_link_options(-fsanitize=address)
endif()

# The pipeline, lowest layer first (docs/architecture.md):
#   ir <- model <- {compiler, runtime} ; runtime <- planning ; all <- cli.
# Includes point down only; check_layers fails the build otherwise.
add_custom_target(check_layers ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking that includes point down the pipeline"
  VERBATIM)

add_subdirectory(ir)
add_subdirectory(model)
add_subdirectory(runtime)
add_subdirectory(planning)
add_subdirectory(compiler)
add_subdirectory(bench/mbm)
add_subdirectory(report)
add_subdirectory(cli)
if(NATMO_BUILD_PYTHON)
  add_subdirectory(python)
  if(TARGET natmo_python)
    add_subdirectory(bench/python)
  endif()
endif()
natmo_install_package()

if(NATMO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NATMO_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(NATMO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
