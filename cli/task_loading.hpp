// Compiling a task file for the commands that execute it (run, test): load,
// check, print the diagnostics, lower, and pick one task.
#pragma once

#include <iosfwd>
#include <memory>
#include <string>

#include "natmo/compiler/compilation.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo::cli {

struct LoadedTask {
  std::unique_ptr<compiler::Compilation> compilation;
  ir::Program program;
  const ir::Task* task = nullptr;  // in program
  std::shared_ptr<const ArmModel> arm;
};

// Prints the file's diagnostics (warnings too) to `err`. Throws UsageError
// when the file has errors, has no task, or `task_name` is not one of its
// tasks (naming them); an empty `task_name` picks the file's only task.
LoadedTask load_task(const std::string& path, const std::string& task_name,
                     std::ostream& err);

}  // namespace natmo::cli
