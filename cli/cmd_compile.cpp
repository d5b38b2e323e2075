// natmo compile FILE [--task NAME] [--emit ir|json] [--dump-after PASS]: the
// lowered IR of a task file as stable text or JSON, or the AST after parse
// or check, or the IR after one lowering pass.
#include <iostream>
#include <string>

#include "command.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"

namespace natmo::cli {

Command add_compile_command(CLI::App& natmo) {
  auto options = std::make_shared<compiler::CompileOptions>();
  CLI::App* app = natmo.add_subcommand(
      "compile", "Check a task file and print its IR (text or JSON).");
  app->add_option("FILE", options->path, "Task file (.natmo)")->required();
  app->add_option("--task", options->task, "Lower only this task");
  app->add_option("--emit", options->emit, "Output format")
      ->check(CLI::IsMember({"ir", "json"}));
  std::vector<std::string> passes = {"parse", "check"};
  for (const std::string& pass : compiler::lowering_passes())
    passes.push_back(pass);
  app->add_option(
         "--dump-after", options->dump_after,
         "Print the program after this pass (parse, check, or a lowering pass)")
      ->check(CLI::IsMember(passes));
  return {app, [options] {
            return compiler::run_compile(*options, std::cout, std::cerr);
          }};
}

}  // namespace natmo::cli
