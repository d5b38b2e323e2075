# natmo::compiler - the task language front end (lexer, parser, checks,
# formatter) and the lowering to IR.
find_package(yaml-cpp REQUIRED)

add_library(natmo_compiler
  src/ast.cpp
  src/diagnostic.cpp
  src/driver.cpp
  src/formatter.cpp
  src/keywords.cpp
  src/lexer.cpp
  src/parser.cpp
  src/scene_yaml.cpp
  src/sema/sema_definitions.cpp
  src/sema/sema_expectations.cpp
  src/sema/sema_expressions.cpp
  src/sema/sema_robot.cpp
  src/sema/sema_scene.cpp
  src/sema/sema_task.cpp
  src/sema/sema_sequence.cpp
  src/sema/sema_values.cpp
  src/source.cpp
  src/lower.cpp
  src/analysis.cpp
)
add_library(natmo::compiler ALIAS natmo_compiler)
target_include_directories(natmo_compiler PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(natmo_compiler
  PUBLIC natmo::ir natmo::model fmt::fmt
  PRIVATE yaml-cpp $<BUILD_INTERFACE:natmo_warnings>)
natmo_install_library(natmo_compiler compiler)
