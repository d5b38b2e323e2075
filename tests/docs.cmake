# The examples of the documentation: every ```natmo block with an `expect`
# must hold what it says under `natmo test` (that they check clean is
# test_front_golden's).
foreach(doc language)
  add_test(NAME docs_examples_${doc}
           COMMAND ${CMAKE_COMMAND} -DNATMO=$<TARGET_FILE:natmo>
                   -DDOC=${PROJECT_SOURCE_DIR}/docs/${doc}.md
                   -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/docs_examples/${doc}
                   -P ${CMAKE_CURRENT_LIST_DIR}/scripts/docs_examples.cmake)
endforeach()
