# Malformed inputs (issue 17): the built natmo on each input of
# tests/malformed/ and on inputs the test makes (deep expressions, FIFOs,
# devices, option values) must exit 2 with a message, never crash or hang.
natmo_add_test(test_malformed test_malformed.cpp)
target_compile_definitions(test_malformed PRIVATE
  NATMO_EXE="$<TARGET_FILE:natmo>")
add_dependencies(test_malformed natmo)
