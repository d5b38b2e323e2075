// natmo: the command line of the natmo compiler and runtime. Parsing is
// CLI11's; the subcommands live in cmd_*.cpp (see command.hpp).
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <vector>

#include "command.hpp"
#include "mesh_options.hpp"
#include "natmo/compiler/analysis.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/runtime/potentials.hpp"
#include "output_file.hpp"

int main(int argc, char** argv) {
  using natmo::cli::Command;
  using natmo::cli::kExitUsage;

  // `check --explain` analyses with the runtime's evaluator of the potential.
  natmo::compiler::explain_hook() = [](const natmo::compiler::Compilation& c) {
    natmo::compiler::AnalysisOptions options;
    options.task_potential = natmo::evaluate_task_potential;
    return natmo::compiler::explain(c, options);
  };

  CLI::App app{"natmo: robot tasks as potential fields (natural motion).",
               "natmo"};
  app.set_version_flag("--version", "natmo " NATMO_VERSION);
  // At most one subcommand; none is reported after parsing, so that a
  // misspelt one gets CLI11's "not expected: NAME" message instead.
  app.require_subcommand(0, 1);

  // Register subcommands here, one line each, in the order --help lists them.
  std::vector<Command> commands = {
      natmo::cli::add_inspect_command(app), natmo::cli::add_check_command(app),
      natmo::cli::add_compile_command(app), natmo::cli::add_fmt_command(app),
      natmo::cli::add_run_command(app),     natmo::cli::add_report_command(app),
      natmo::cli::add_test_command(app),    natmo::cli::add_sweep_command(app),
      natmo::cli::add_bench_command(app),
  };

  // Every command that loads robots reads their meshes the same way.
  natmo::cli::MeshOptions mesh_options;
  for (const Command& command : commands) {
    if (command.app->get_name() != "fmt")
      natmo::cli::add_mesh_options(command.app, &mesh_options);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints help, the version or its own message; every parse error
    // (unknown subcommand or flag, missing argument) is a usage error.
    const int status = app.exit(e);
    return status == 0 ? 0 : kExitUsage;
  }

  for (const Command& command : commands) {
    if (!command.app->parsed()) continue;
    try {
      natmo::cli::apply_mesh_options(mesh_options);
      return command.run();
    } catch (const natmo::cli::UsageError& e) {
      fmt::print(stderr, "natmo: error: {}\n", e.what());
      return kExitUsage;
    } catch (const natmo::cli::OutputError& e) {
      fmt::print(stderr, "natmo: error: {}\n", e.what());
      return natmo::cli::kExitFailure;
    } catch (const natmo::ModelError& e) {
      fmt::print(stderr, "natmo: error: {}\n", e.what());
      return kExitUsage;
    } catch (const std::exception& e) {
      // Not the user's fault: say so, so that it gets reported.
      fmt::print(stderr, "natmo: internal error: {}\n", e.what());
      return natmo::cli::kExitInternal;
    }
  }
  fmt::print(
      stderr,
      "natmo: error: no subcommand given; run 'natmo --help' for the list\n");
  return kExitUsage;
}
