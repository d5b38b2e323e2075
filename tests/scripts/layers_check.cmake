# Test of cmake/check_layers.cmake: it passes on the source tree, and fails,
# naming the file and line, on a tree where a lower layer includes a higher
# one or a library leaves its adapter.
#   cmake -DSOURCE_DIR=<natmo> -DWORK_DIR=<scratch> -P tests/scripts/layers_check.cmake
set(check "${SOURCE_DIR}/cmake/check_layers.cmake")

execute_process(COMMAND "${CMAKE_COMMAND}" -DROOT=${SOURCE_DIR} -P "${check}"
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "check_layers fails on the source tree:\n${out}${err}")
endif()

# A tree with one include of each wrong kind, and one right one.
set(tree "${WORK_DIR}/layers_fixture")
file(REMOVE_RECURSE "${tree}")
file(WRITE "${tree}/runtime/src/simulation.cpp"
     "#include \"natmo/model/arm_model.hpp\"\n"
     "#include \"natmo/planning/replan.hpp\"\n")
file(WRITE "${tree}/compiler/src/sema.cpp"
     "#include \"natmo/runtime/simulation.hpp\"\n")
file(WRITE "${tree}/ir/include/natmo/ir/ir.hpp"
     "  #  include <natmo/model/robots.hpp>\n")
file(WRITE "${tree}/model/src/geometry.cpp" "#include <fcl/narrowphase/distance.h>\n")
file(WRITE "${tree}/planning/src/replan.cpp"
     "#include \"natmo/runtime/law.hpp\"\n#include <ompl/base/Planner.h>\n")
execute_process(COMMAND "${CMAKE_COMMAND}" -DROOT=${tree} -P "${check}"
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(text "${out}${err}")
if(status EQUAL 0)
  message(FATAL_ERROR "check_layers passed a tree with wrong-way includes")
endif()
foreach(expected
        "runtime/src/simulation.cpp:2: runtime includes natmo/planning"
        "compiler/src/sema.cpp:1: compiler includes natmo/runtime"
        "ir/include/natmo/ir/ir.hpp:1: ir includes natmo/model"
        "model/src/geometry.cpp:1: fcl outside its adapter"
        "planning/src/replan.cpp:2: ompl outside its adapter")
  string(FIND "${text}" "${expected}" at)
  if(at LESS 0)
    message(FATAL_ERROR "check_layers did not report '${expected}':\n${text}")
  endif()
endforeach()
foreach(allowed "simulation.cpp:1" "replan.cpp:1")
  string(FIND "${text}" "${allowed}" at)
  if(at GREATER_EQUAL 0)
    message(FATAL_ERROR "check_layers reported an allowed include '${allowed}':\n${text}")
  endif()
endforeach()
message(STATUS "check_layers: passes the tree, fails each wrong-way include")
