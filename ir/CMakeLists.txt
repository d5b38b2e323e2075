# natmo::ir - the contract between the compiler and the runtime: the IR's
# plain data (program, scenes, tasks, terms, expressions, the DH table), its
# text and JSON forms, validation, and the enums that cross a boundary
# (declared once in include/natmo/ir/enums/*.def). Eigen, fmt and
# nlohmann-json only.
add_library(natmo_ir
  src/arm_description.cpp
  src/enums.cpp
  src/expr.cpp
  src/ir.cpp
  src/ir_print.cpp
  src/ir_json.cpp
  src/read_file.cpp
)
add_library(natmo::ir ALIAS natmo_ir)
target_include_directories(natmo_ir PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Consumers outside this build must agree on Eigen's alignment (see
# cmake/natmo_arch.cmake).
target_compile_definitions(natmo_ir PUBLIC ${NATMO_EIGEN_ABI_DEFINITIONS})
target_link_libraries(natmo_ir
  PUBLIC Eigen3::Eigen fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json $<BUILD_INTERFACE:natmo_warnings>)
natmo_install_library(natmo_ir ir)
