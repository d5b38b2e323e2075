// Loading a task for the commands that execute it: a task file is loaded,
// checked (its diagnostics printed), lowered, and one task picked; an IR
// file (.json, as `natmo compile --emit json` writes it) is read, validated,
// one task picked, and its robot built from the IR's robot reference.
#pragma once

#include <iosfwd>
#include <memory>
#include <string>

#include "natmo/compiler/compilation.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo::cli {

struct LoadedTask {
  std::unique_ptr<compiler::Compilation> compilation;  // none for an IR file
  ir::Program program;
  const ir::Task* task = nullptr;  // in program
  // When the name chosen is a sequence's (then `task` is its first step's).
  const ir::Sequence* sequence = nullptr;
  std::shared_ptr<const ArmModel> arm;
};

// A path ending in .json is an IR file, any other a task file. Prints a task
// file's diagnostics (warnings too) to `err`. Throws UsageError when the
// file has errors (an IR file: it cannot be read or parsed, or
// ir::validate finds problems, each named), has no task, or `task_name` is
// not one of its tasks (naming them); an empty `task_name` picks the file's
// only task, or its only sequence. A sequence's name lowers every task. Throws
// ModelError when the IR's robot cannot be built.
LoadedTask load_task(const std::string& path, const std::string& task_name,
                     std::ostream& err);

}  // namespace natmo::cli
