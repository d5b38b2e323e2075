# The include-graph check: every #include of a natmo header points down the
# pipeline, never up, and the heavy third-party libraries stay behind their
# adapters. Run as a build step (target check_layers, part of ALL) and as a
# test on a tree with a wrong-way include (tests/layers.cmake).
#
#   cmake -DROOT=<source tree> -P cmake/check_layers.cmake
#
# The layers, lowest first, and what each may include (docs/architecture.md):
#   ir        natmo/ir
#   model     natmo/ir, natmo/model
#   compiler  natmo/ir, natmo/model, natmo/compiler
#   runtime   natmo/ir, natmo/model, natmo/runtime
#   planning  natmo/ir, natmo/model, natmo/runtime, natmo/planning
# cli, python, bench, tests and fuzz sit on top and may include any layer.
# Adapters: <ompl/...> only in planning/src/ompl_adapter.cpp, <fcl/...> only
# in model/src/fcl_adapter.cpp, <urdf_parser/...> and <tinyxml2.h> only in
# model/src/urdf_loader.cpp, <assimp/...> only in model/src/mesh_file.cpp
# (tests may use them as oracles).
# Exits non-zero, listing each offending line as FILE:LINE, when any rule is
# broken.
cmake_minimum_required(VERSION 3.20)

if(NOT ROOT)
  message(FATAL_ERROR "check_layers: pass -DROOT=<source tree>")
endif()

set(allowed_ir ir)
set(allowed_model ir model)
set(allowed_compiler ir model compiler)
set(allowed_runtime ir model runtime)
set(allowed_planning ir model runtime planning)
set(layers ir model compiler runtime planning)

set(adapter_ompl "planning/src/ompl_adapter.cpp")
set(adapter_fcl "model/src/fcl_adapter.cpp")
set(adapter_urdf_parser "model/src/urdf_loader.cpp")
set(adapter_tinyxml2 "model/src/urdf_loader.cpp")
set(adapter_assimp "model/src/mesh_file.cpp")
set(adapters ompl fcl urdf_parser tinyxml2 assimp)

set(violations "")
foreach(layer IN LISTS layers)
  file(GLOB_RECURSE sources RELATIVE "${ROOT}"
       "${ROOT}/${layer}/*.cpp" "${ROOT}/${layer}/*.hpp"
       "${ROOT}/${layer}/*.h" "${ROOT}/${layer}/*.def")
  foreach(source IN LISTS sources)
    file(STRINGS "${ROOT}/${source}" lines)
    set(number 0)
    foreach(line IN LISTS lines)
      math(EXPR number "${number} + 1")
      if(line MATCHES "^[ \t]*#[ \t]*include[ \t]*[<\"]natmo/([a-z_]+)/")
        set(target "${CMAKE_MATCH_1}")
        if(NOT target IN_LIST allowed_${layer})
          string(APPEND violations
                 "${source}:${number}: ${layer} includes natmo/${target} "
                 "(${layer} may include: ${allowed_${layer}})\n")
        endif()
      else()
        set(library "")
        if(line MATCHES "^[ \t]*#[ \t]*include[ \t]*<(ompl|fcl|urdf_parser|assimp)/")
          set(library "${CMAKE_MATCH_1}")
        elseif(line MATCHES "^[ \t]*#[ \t]*include[ \t]*<(tinyxml2)\\.h>")
          set(library "${CMAKE_MATCH_1}")
        endif()
        if(library AND NOT source STREQUAL adapter_${library})
          string(APPEND violations
                 "${source}:${number}: ${library} outside its adapter "
                 "(${adapter_${library}})\n")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()

if(violations)
  message(FATAL_ERROR
          "check_layers: includes that point the wrong way:\n${violations}"
          "Move the code to the layer it needs, or pass what it needs down "
          "through an interface of the lower layer (see docs/architecture.md).")
endif()
message(STATUS "check_layers: every include points down the pipeline")
