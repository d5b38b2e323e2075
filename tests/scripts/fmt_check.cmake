# Checks that every shipped task file is in natmo fmt's canonical form
# (`natmo fmt --check`): the examples in tasks/ and the conformance suite's
# task files (not its fail_* files, which are wrong on purpose).
#   -DNATMO=... -DROOT=<the source folder>
file(GLOB_RECURSE files "${ROOT}/tasks/*.natmo" "${ROOT}/tests/conformance/*.natmo")
set(unformatted "")
set(count 0)
foreach(file IN LISTS files)
  get_filename_component(name "${file}" NAME)
  if(name MATCHES "^fail_" OR file MATCHES "/errors/")
    continue()
  endif()
  math(EXPR count "${count} + 1")
  execute_process(COMMAND ${NATMO} fmt --check ${file} RESULT_VARIABLE code
                  OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    list(APPEND unformatted "${file} (exit ${code}) ${err}")
  endif()
endforeach()
if(count EQUAL 0)
  message(FATAL_ERROR "no task files found under ${ROOT}")
endif()
if(unformatted)
  list(JOIN unformatted "\n  " text)
  message(FATAL_ERROR "not in natmo fmt's form (run natmo fmt -i FILE):\n  ${text}")
endif()
message("${count} task files are formatted")
