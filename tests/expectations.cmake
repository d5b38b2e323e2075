# Expectations (runtime) and `natmo test` (through the built executable).
find_package(tinyxml2 REQUIRED)
natmo_add_test(test_expectations test_expectations.cpp
  LIBS natmo::compiler tinyxml2::tinyxml2)
target_compile_definitions(test_expectations PRIVATE
  NATMO_EXE="$<TARGET_FILE:natmo>")
add_dependencies(test_expectations natmo)
