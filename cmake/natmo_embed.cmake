# natmo_embed_files(OUTPUT FUNCTION FUNCTION_NAME [KEEP_EXTENSION] FILES ...):
# the custom command that writes OUTPUT, a C++ file defining
# natmo::detail::FUNCTION_NAME(), the map from each file's name to its text
# (cmake/embed_files.cmake), again whenever one of FILES changes.
function(natmo_embed_files output)
  cmake_parse_arguments(ARG "KEEP_EXTENSION" "FUNCTION;COMMENT" "FILES" ${ARGN})
  string(REPLACE ";" "|" files_arg "${ARG_FILES}")
  set(keep OFF)
  if(ARG_KEEP_EXTENSION)
    set(keep ON)
  endif()
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${output} "-DINPUTS=${files_arg}"
            -DFUNCTION=${ARG_FUNCTION} -DKEEP_EXTENSION=${keep}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${ARG_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "${ARG_COMMENT}"
    VERBATIM)
endfunction()
