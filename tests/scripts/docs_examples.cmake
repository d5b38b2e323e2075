# Runs the expectations of every ```natmo block of a document that has any:
# each block is written to OUT_DIR as <document>_line<N>.natmo (N: the
# block's first line) and checked with `natmo test`. Used by
# tests/docs.cmake.
#   -DNATMO=... -DDOC=path/to/doc.md -DOUT_DIR=...
# A planner budget of state checks instead of wall-clock time: the same
# replans however loaded the machine is (natmo test --planner-budget).
file(READ ${DOC} text)
get_filename_component(doc_name ${DOC} NAME_WE)
file(REMOVE_RECURSE ${OUT_DIR})
file(MAKE_DIRECTORY ${OUT_DIR})
string(REGEX MATCHALL "```natmo\n[^`]*```" blocks "${text}")
set(failed "")
set(count 0)
set(offset 0)
foreach(block IN LISTS blocks)
  # The block's line in the document: the newlines before it, plus one.
  string(SUBSTRING "${text}" ${offset} -1 rest)
  string(FIND "${rest}" "${block}" at)
  math(EXPR at "${offset} + ${at}")
  string(SUBSTRING "${text}" 0 ${at} before)
  string(REGEX MATCHALL "\n" newlines "${before}")
  list(LENGTH newlines line)
  math(EXPR line "${line} + 2")
  string(LENGTH "${block}" length)
  math(EXPR offset "${at} + ${length}")
  if(NOT block MATCHES "\n *expect ")
    continue()
  endif()
  string(REGEX REPLACE "^```natmo\n" "" body "${block}")
  string(REGEX REPLACE "```$" "" body "${body}")
  set(file ${OUT_DIR}/${doc_name}_line${line}.natmo)
  file(WRITE ${file} "${body}")
  execute_process(COMMAND ${NATMO} test ${file} --jobs 1
                          --planner-budget 100000
                  WORKING_DIRECTORY ${OUT_DIR}
                  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE code)
  math(EXPR count "${count} + 1")
  if(NOT code EQUAL 0)
    list(APPEND failed "${doc_name}.md line ${line}")
    message("${DOC}:${line}: natmo test exit ${code}\n${out}${err}")
  endif()
endforeach()
if(count EQUAL 0)
  message(FATAL_ERROR "${DOC}: no ```natmo block with an expectation")
endif()
if(failed)
  message(FATAL_ERROR "blocks failing their expectations: ${failed}")
endif()
message("${DOC}: ${count} blocks with expectations, all held")
