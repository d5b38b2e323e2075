# libFuzzer targets (clang only): CXX=clang++ cmake -DNATMO_BUILD_FUZZ=ON.
# The libraries are built with the same sanitizers (set from the top level).
# Run: build/fuzz/fuzz_frontend -dict=fuzz/natmo.dict -max_len=1048576 CORPUS
# (tests/fuzz.cmake builds the same target as the test suite's smoke run).
add_executable(fuzz_frontend fuzz_frontend.cpp)
target_compile_options(fuzz_frontend PRIVATE -fsanitize=fuzzer,address)
target_link_options(fuzz_frontend PRIVATE -fsanitize=fuzzer,address)
target_compile_definitions(fuzz_frontend PRIVATE
  NATMO_FUZZ_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
target_link_libraries(fuzz_frontend PRIVATE natmo::compiler natmo_warnings)
