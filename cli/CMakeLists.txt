# natmo: the command line. Each subcommand lives in its own cmd_NAME.cpp,
# declared in command.hpp and registered in main.cpp (one line each).

# The report's script and style (report/CMakeLists.txt), embedded as the
# built-in robots are; none when natmo is built without the report.
set(NATMO_EMBEDDED_REPORT_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_report.cpp)
natmo_embed_files(${NATMO_EMBEDDED_REPORT_CPP} FUNCTION embedded_report
                  KEEP_EXTENSION FILES ${NATMO_REPORT_BUNDLE}
                  COMMENT "Embedding the report's script")

add_executable(natmo
  main.cpp
  cmd_inspect.cpp
  cmd_check.cpp
  cmd_compile.cpp
  cmd_fmt.cpp
  cmd_run.cpp
  cmd_report.cpp
  cmd_test.cpp
  cmd_bench.cpp
  cmd_sweep.cpp
  sweep_output.cpp
  sweep_mpi.cpp
  task_loading.cpp
  json_output.cpp
  output_file.cpp
  number_list.cpp
  option_checks.cpp
  text_table.cpp
  trajectory_log.cpp
  run_files.cpp
  report_html.cpp
  ${NATMO_EMBEDDED_REPORT_CPP}
  mesh_options.cpp
)
if(TARGET natmo_report_bundle)
  add_dependencies(natmo natmo_report_bundle)
endif()
target_compile_definitions(natmo PRIVATE NATMO_VERSION="${PROJECT_VERSION}")
target_link_libraries(natmo PRIVATE
  natmo::compiler natmo::planning natmo::mbm CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt
  natmo_warnings)
# build/natmo, not build/cli/natmo: the path the scripts and docs use.
set_target_properties(natmo PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# MPI is optional: with it, `mpirun -n P natmo sweep ...` splits the samples
# over the ranks; without it natmo sweep runs in one process (and says so
# when started by mpirun).
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  target_compile_definitions(natmo PRIVATE NATMO_HAVE_MPI)
  target_link_libraries(natmo PRIVATE MPI::MPI_CXX)
  message(STATUS "natmo: MPI found (${MPI_CXX_LIBRARY_VERSION_STRING}): natmo sweep runs under mpirun")
else()
  message(STATUS "natmo: MPI not found: natmo sweep runs in one process (install libopenmpi-dev for mpirun)")
endif()
set(NATMO_HAVE_MPI ${MPI_CXX_FOUND} CACHE INTERNAL "natmo sweep has MPI")
