# natmo::model - the arm model and its data, robots (URDF, DH tables, the
# built-ins), kinematics, dynamics, geometry (FCL behind one adapter), joint
# stops and the scene geometry of distance maps. On natmo::ir only.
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

add_library(natmo_model
  src/arm_model.cpp
  src/goals.cpp
  src/payload.cpp
  src/arm_data.cpp
  src/kinematics.cpp
  src/dynamics.cpp
  src/urdf_loader.cpp
  src/dh_builder.cpp
  src/builtin_robots.cpp
  src/load_model.cpp
  src/geometry.cpp
  src/fcl_adapter.cpp
  src/joint_stops.cpp
  src/motion_limits.cpp
  src/scene_geometry.cpp
  src/broad_phase.cpp
  src/mesh_file.cpp
  src/sphere_fit.cpp
  src/mesh_spheres.cpp
  ${NATMO_EMBEDDED_ROBOTS_CPP}
)
add_library(natmo::model ALIAS natmo_model)
target_include_directories(natmo_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# tinyxml2 reads natmo's <natmo> URDF extension and the document order.
find_package(tinyxml2 REQUIRED)
# assimp reads collision meshes (mesh_file.cpp only).
find_package(assimp REQUIRED)
target_link_libraries(natmo_model
  PUBLIC natmo::ir Eigen3::Eigen fmt::fmt
  PRIVATE fcl urdfdom::urdfdom_model tinyxml2::tinyxml2 assimp::assimp
          $<BUILD_INTERFACE:natmo_warnings>)
natmo_install_library(natmo_model model)
