# Tests: Catch2 v2 (Debian's). One Catch2 main, compiled once into
# natmo_catch_main and linked into a few test executables, one per area, so
# that each area builds on its own and the heavy headers stay in few units.
find_package(Catch2 2 REQUIRED)

add_library(natmo_catch_main STATIC catch_main.cpp)
target_link_libraries(natmo_catch_main PUBLIC Catch2::Catch2)

# natmo_add_test(NAME SOURCES... [LIBS lib...])
function(natmo_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE natmo_catch_main natmo::planning
                        natmo_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    NATMO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    NATMO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
endfunction()

# Each area keeps its tests in its own CMake file, included here.
file(GLOB NATMO_TEST_AREAS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(area ${NATMO_TEST_AREAS})
  include(${area})
endforeach()

# Fitted mesh spheres are cached per build, never in the user's cache.
get_property(natmo_tests DIRECTORY PROPERTY TESTS)
foreach(test ${natmo_tests})
  set_property(TEST ${test} APPEND PROPERTY ENVIRONMENT
               "NATMO_SPHERE_CACHE=${PROJECT_BINARY_DIR}/sphere_cache")
endforeach()
