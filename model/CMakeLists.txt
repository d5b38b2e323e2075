# natmo::model - the arm model and its data, robots (URDF, DH tables, the
# built-ins), kinematics, dynamics, geometry (FCL behind one adapter), joint
# stops and the scene geometry of distance maps. On natmo::ir only.
find_package(fcl 0.6 REQUIRED)

# The built-in robots (robots/*.urdf) are embedded in the library so that
# `natmo` finds them wherever it is run from.
file(GLOB NATMO_ROBOT_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/robots/*.urdf)
set(NATMO_EMBEDDED_ROBOTS_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_robots.cpp)
natmo_embed_files(${NATMO_EMBEDDED_ROBOTS_CPP} FUNCTION embedded_robots
                  FILES ${NATMO_ROBOT_FILES}
                  COMMENT "Embedding built-in robot models")

add_library(natmo_model
  src/arm_model.cpp
  src/goals.cpp
  src/curve.cpp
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
