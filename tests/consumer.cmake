# The installed package (cmake/natmo_install.cmake): installs this build into
# a temporary prefix, then configures, builds and runs tests/consumer against
# it with find_package(natmo), asks pkg-config for natmo's flags, and with
# the Python module runs tasks/panda_reach.natmo through the installed one.
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_LIST_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
                 -DCONFIG=$<CONFIG>
                 -DPYTHON=$<$<TARGET_EXISTS:natmo_python>:${NATMO_PYTHON_EXECUTABLE}>
                 -DTASK=${PROJECT_SOURCE_DIR}/tasks/panda_reach.natmo
                 -DSANITIZE=${NATMO_SANITIZE}
                 -DASAN_RUNTIME=${NATMO_ASAN_RUNTIME}
                 -P ${CMAKE_CURRENT_LIST_DIR}/scripts/install_consumer.cmake)
# The install reads the whole build: nothing else may be writing it.
set_tests_properties(install_consumer PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
