# The conformance suite (tests/conformance/, see its README.md): task files
# whose expectations hold natmo to the theory, run by `natmo test`. Sampled
# expectations make it the slowest test (about 3 minutes on 2 loaded
# cores), hence the generous timeout.
add_test(NAME conformance
         COMMAND natmo test ${PROJECT_SOURCE_DIR}/tests/conformance --jobs 2
                 --planner-budget 100000
                 --junit ${PROJECT_BINARY_DIR}/conformance.xml)
set_tests_properties(conformance PROPERTIES TIMEOUT 900 LABELS conformance)
