# natmo::planning - collision checking of whole configurations, OMPL (behind
# one adapter, src/ompl_adapter.cpp), inverse kinematics for goal regions,
# and replanning on stall (the runtime's Replanner). On natmo::runtime.
add_library(natmo_planning
  src/collision_checker.cpp
  src/ik.cpp
  src/ompl_adapter.cpp
  src/planner_names.cpp
  src/replan.cpp
)
add_library(natmo::planning ALIAS natmo_planning)
target_include_directories(natmo_planning PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(natmo_planning
  PUBLIC natmo::runtime
  PRIVATE $<BUILD_INTERFACE:natmo_warnings>)

# OMPL plans joint-space paths (the stall fallback). Its headers are heavy and
# stay in one translation unit, src/ompl_adapter.cpp; -isystem keeps their
# warnings out (OMPL_INCLUDE_DIRS also lists /usr/include, which must not be
# a system include directory, so only OMPL's own directory is used).
find_package(ompl REQUIRED)
set_source_files_properties(src/ompl_adapter.cpp PROPERTIES
  COMPILE_OPTIONS "-isystem;${OMPL_INCLUDE_DIR}")
target_link_libraries(natmo_planning PRIVATE ${OMPL_LIBRARIES})
natmo_install_library(natmo_planning planning)
