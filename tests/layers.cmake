# The include-graph check (cmake/check_layers.cmake) against a tree with
# wrong-way includes; the check itself runs on every build (check_layers).
add_test(NAME layers_check
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/layers_check.cmake)
