# natmo: the command line. Each subcommand lives in its own cmd_NAME.cpp,
# declared in command.hpp and registered in main.cpp (one line each).
add_executable(natmo
  main.cpp
  cmd_inspect.cpp
  cmd_check.cpp
  cmd_compile.cpp
  cmd_fmt.cpp
  cmd_run.cpp
  cmd_test.cpp
  cmd_bench.cpp
  task_loading.cpp
  json_output.cpp
  output_file.cpp
  number_list.cpp
  option_checks.cpp
  text_table.cpp
  mesh_options.cpp
)
target_compile_definitions(natmo PRIVATE NATMO_VERSION="${PROJECT_VERSION}")
target_link_libraries(natmo PRIVATE
  natmo::compiler natmo::planning natmo::mbm CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt
  natmo_warnings)
# build/natmo, not build/cli/natmo: the path the scripts and docs use.
set_target_properties(natmo PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
