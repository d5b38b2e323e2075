# ctest's install_consumer (tests/consumer.cmake): BUILD_DIR installed into
# WORK_DIR/prefix, SOURCE_DIR (tests/consumer) configured and built in
# WORK_DIR/build against it, and the consumer run; pkg-config's flags for
# natmo from the prefix; and with PYTHON (the module was built) TASK run by
# the installed module. Fails at the first step that fails, with that step's
# output.
file(REMOVE_RECURSE ${WORK_DIR})

# docs/api.md shows the consumer as it is tested.
file(READ ${SOURCE_DIR}/consumer.cpp consumer_text)
file(READ ${SOURCE_DIR}/../../docs/api.md api_text)
string(FIND "${api_text}" "${consumer_text}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "install_consumer: docs/api.md does not show tests/consumer/consumer.cpp as it is: copy it into the page")
endif()
set(prefix ${WORK_DIR}/prefix)

# Runs one step (ARGN: the command; no argument may hold a ';'), its output
# into step_output.
function(step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "install_consumer: ${what} failed (${status}):\n${out}\n${err}")
  endif()
  message(STATUS "install_consumer: ${what}: ok")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

set(config_args)
if(CONFIG)
  set(config_args --config ${CONFIG})
endif()
step("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix}
     ${config_args})
foreach(file bin/natmo lib/cmake/natmo/natmoConfig.cmake
             lib/cmake/natmo/natmoConfigVersion.cmake lib/pkgconfig/natmo.pc
             include/natmo/runtime/law.hpp share/natmo/robots/panda.urdf)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "install_consumer: the install has no ${file}")
  endif()
endforeach()

# Only the installed natmo: the source and build trees are not on the path.
# A sanitized natmo (SANITIZE: NATMO_SANITIZE) links into a program built
# with the same sanitizers.
set(sanitize_args)
if(SANITIZE)
  set(sanitize_args -DCMAKE_CXX_FLAGS=-fsanitize=${SANITIZE}
                    -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${SANITIZE})
endif()
step("configure" ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build
     -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix}
     -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF ${sanitize_args})
step("build" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
step("run" ${WORK_DIR}/build/consumer)
message(STATUS "${step_output}")
step("installed natmo" ${prefix}/bin/natmo --version)

find_program(PKG_CONFIG pkg-config)
if(PKG_CONFIG)
  step("pkg-config" ${CMAKE_COMMAND} -E env
       PKG_CONFIG_PATH=${prefix}/lib/pkgconfig
       ${PKG_CONFIG} --cflags --libs natmo)
  if(NOT step_output MATCHES "-I${prefix}/lib/pkgconfig/../../include" OR
     NOT step_output MATCHES "-lnatmo_runtime")
    message(FATAL_ERROR "install_consumer: pkg-config's flags miss the prefix's include folder or the libraries: ${step_output}")
  endif()
endif()

if(PYTHON)
  set(preload)
  if(ASAN_RUNTIME)
    set(preload LD_PRELOAD=${ASAN_RUNTIME} ASAN_OPTIONS=detect_leaks=0)
  endif()
  step("python" ${CMAKE_COMMAND} -E env ${preload}
       PYTHONPATH=${prefix}/lib/python3/dist-packages ${PYTHON} -c
       "import natmo\nprint(natmo.__file__)\nprint(natmo.compile('${TASK}').run().status)")
  if(NOT step_output MATCHES "${prefix}/lib/python3/dist-packages/natmo" OR
     NOT step_output MATCHES "converged")
    message(FATAL_ERROR "install_consumer: the installed module did not run ${TASK} to convergence: ${step_output}")
  endif()
  message(STATUS "${step_output}")
endif()
