# natmo::runtime - arm model, dynamics, law evaluation, simulation.

find_package(fcl 0.6 REQUIRED)

# The built-in robots (robots/*.urdf) are embedded in the library so that
# `natmo` finds them wherever it is run from.
file(GLOB NATMO_ROBOT_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/robots/*.urdf)
string(REPLACE ";" "|" NATMO_ROBOT_FILES_ARG "${NATMO_ROBOT_FILES}")
set(NATMO_EMBEDDED_ROBOTS_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_robots.cpp)
add_custom_command(
  OUTPUT ${NATMO_EMBEDDED_ROBOTS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${NATMO_EMBEDDED_ROBOTS_CPP}
          "-DINPUTS=${NATMO_ROBOT_FILES_ARG}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_robots.cmake
  DEPENDS ${NATMO_ROBOT_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_robots.cmake
  COMMENT "Embedding built-in robot models"
  VERBATIM)

add_library(natmo_runtime
  src/arm_model.cpp
  src/arm_data.cpp
  src/kinematics.cpp
  src/dynamics.cpp
  src/urdf_loader.cpp
  src/dh_builder.cpp
  src/builtin_robots.cpp
  src/geometry.cpp
  src/fcl_adapter.cpp
  src/law.cpp
  src/simulation.cpp
  src/joint_stops.cpp
  src/replan.cpp
  src/stall.cpp
  src/expectations.cpp
  src/planner_names.cpp
  src/planning/collision_checker.cpp
  src/planning/ik.cpp
  src/ompl_adapter.cpp
  src/ir/expr.cpp
  src/ir/ir.cpp
  src/ir/ir_print.cpp
  src/ir/ir_json.cpp
  src/ir/potentials.cpp
  ${NATMO_EMBEDDED_ROBOTS_CPP}
)
add_library(natmo::runtime ALIAS natmo_runtime)
target_include_directories(natmo_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# tinyxml2 reads natmo's <natmo> URDF extension and the document order.
find_package(tinyxml2 REQUIRED)
# Consumers outside this build must agree on Eigen's alignment (see
# cmake/natmo_arch.cmake).
target_compile_definitions(natmo_runtime PUBLIC ${NATMO_EIGEN_ABI_DEFINITIONS})
target_link_libraries(natmo_runtime
  PUBLIC Eigen3::Eigen fmt::fmt
  PRIVATE fcl urdfdom::urdfdom_model tinyxml2::tinyxml2 natmo_warnings
          nlohmann_json::nlohmann_json)

# OMPL plans joint-space paths (the stall fallback). Its headers are heavy and
# stay in one translation unit, src/ompl_adapter.cpp; -isystem keeps their
# warnings out (OMPL_INCLUDE_DIRS also lists /usr/include, which must not be
# a system include directory, so only OMPL's own directory is used).
find_package(ompl REQUIRED)
set_source_files_properties(src/ompl_adapter.cpp PROPERTIES
  COMPILE_OPTIONS "-isystem;${OMPL_INCLUDE_DIR}")
target_link_libraries(natmo_runtime PRIVATE ${OMPL_LIBRARIES})
