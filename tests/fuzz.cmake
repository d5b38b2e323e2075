# The fuzz target's smoke run (fuzz/fuzz_smoke.cpp): a fixed number of seeded
# mutations of the example tasks and the golden files, with any compiler.
# The real fuzzing is fuzz/ with clang and libFuzzer.
add_executable(fuzz_frontend_smoke ${PROJECT_SOURCE_DIR}/fuzz/fuzz_frontend.cpp
                                   ${PROJECT_SOURCE_DIR}/fuzz/fuzz_smoke.cpp)
target_compile_definitions(fuzz_frontend_smoke PRIVATE
  NATMO_FUZZ_FIXTURES="${PROJECT_SOURCE_DIR}/fuzz/fixtures")
target_link_libraries(fuzz_frontend_smoke PRIVATE natmo::compiler natmo_warnings)
add_test(NAME fuzz_smoke
         COMMAND fuzz_frontend_smoke --seed 1 --runs 20000
                 --dict ${PROJECT_SOURCE_DIR}/fuzz/natmo.dict
                 --crash-file ${PROJECT_BINARY_DIR}/fuzz_smoke_crash.natmo
                 ${PROJECT_SOURCE_DIR}/tasks ${PROJECT_SOURCE_DIR}/tests/golden
                 ${PROJECT_SOURCE_DIR}/fuzz/fixtures)
set_tests_properties(fuzz_smoke PROPERTIES TIMEOUT 300)
