// The contract between main.cpp and the subcommand files: each cmd_NAME.cpp
// adds its subcommand (options, help) to the top-level app and hands back the
// function that runs it, so a new subcommand is one new file plus one line in
// main.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>

namespace natmo::cli {

// Exit statuses shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the command ran and said "no"
inline constexpr int kExitUsage = 2;     // bad input: options, names, files
inline constexpr int kExitInternal = 3;  // a bug in natmo: please report it

// An error in what the user typed or named. main() prints it as one line,
// "natmo: error: <message>", and exits with kExitUsage. natmo::ModelError
// (unknown robot, bad URDF) is treated the same way.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Command {
  CLI::App* app = nullptr;   // the subcommand; app->parsed() when chosen
  std::function<int()> run;  // its body, run after parsing; the exit status
};

// One per subcommand file.
Command add_inspect_command(CLI::App& natmo);  // cmd_inspect.cpp
Command add_check_command(CLI::App& natmo);    // cmd_check.cpp
Command add_compile_command(CLI::App& natmo);  // cmd_compile.cpp
Command add_fmt_command(CLI::App& natmo);      // cmd_fmt.cpp
Command add_run_command(CLI::App& natmo);      // cmd_run.cpp
Command add_report_command(CLI::App& natmo);   // cmd_report.cpp
Command add_test_command(CLI::App& natmo);     // cmd_test.cpp
Command add_bench_command(CLI::App& natmo);    // cmd_bench.cpp
Command add_sweep_command(CLI::App& natmo);    // cmd_sweep.cpp

}  // namespace natmo::cli
