# The Python module's tests (python/, tests/python/test_*.py), with pytest on
# the interpreter the module was built for, importing it from the build.
# natmo_law_probe prints the C++ law's torque for the comparison with the
# module's.
if(TARGET natmo_python AND NATMO_PYTEST_FOUND)
  add_executable(natmo_law_probe ${CMAKE_CURRENT_LIST_DIR}/python/law_probe.cpp)
  target_link_libraries(natmo_law_probe PRIVATE natmo::compiler natmo::runtime
                        fmt::fmt natmo_warnings)
  # -p no:cacheprovider and no bytecode: the tests leave the source tree as
  # they found it.
  add_test(NAME python_module
           COMMAND ${NATMO_PYTHON_EXECUTABLE} -B -m pytest -q
                   -p no:cacheprovider ${CMAKE_CURRENT_LIST_DIR}/python)
  set(python_environment
      "PYTHONPATH=${NATMO_PYTHON_MODULE_DIR}" PYTHONDONTWRITEBYTECODE=1
      "NATMO_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
      "NATMO_LAW_PROBE=$<TARGET_FILE:natmo_law_probe>"
      "NATMO_CLI=$<TARGET_FILE:natmo>")
  if(NATMO_ASAN_RUNTIME)
    # The interpreter is not sanitized: the runtime goes first, and the
    # interpreter's own allocations are not leak-checked.
    list(APPEND python_environment "LD_PRELOAD=${NATMO_ASAN_RUNTIME}"
         "ASAN_OPTIONS=detect_leaks=0")
  endif()
  set_tests_properties(python_module PROPERTIES
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    ENVIRONMENT "${python_environment}"
    TIMEOUT 600)
endif()
