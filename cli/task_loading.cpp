#include "task_loading.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <ostream>

#include "command.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/ir/read_file.hpp"
#include "natmo/model/robots.hpp"

namespace natmo::cli {

namespace {

// `task_name`, or the only one of `names` when it is empty. Throws
// UsageError when there is no task, no choice among several, or no such
// task.
std::string choose_task(const std::string& path, std::vector<std::string> names,
                        const std::string& task_name,
                        const std::vector<std::string>& sequences = {}) {
  if (names.empty())
    throw UsageError(fmt::format("'{}' defines no task to run", path));
  std::string chosen = task_name;
  // A file with one sequence runs it: its tasks are its steps.
  if (chosen.empty() && sequences.size() == 1) return sequences.front();
  names.insert(names.end(), sequences.begin(), sequences.end());
  if (chosen.empty()) {
    if (names.size() > 1) {
      throw UsageError(
          fmt::format("'{}' defines {} tasks ({}): choose one with --task",
                      path, names.size(), fmt::join(names, ", ")));
    }
    chosen = names.front();
  }
  if (std::find(names.begin(), names.end(), chosen) == names.end()) {
    throw UsageError(fmt::format("'{}' has no task '{}'; its tasks: {}", path,
                                 chosen, fmt::join(names, ", ")));
  }
  return chosen;
}

// The IR as `natmo compile --emit json` writes it: read, checked by
// ir::validate, and its robot built from the IR's reference.
LoadedTask load_ir_json(const std::string& path, const std::string& task_name) {
  std::string text, why;
  if (!read_regular_file(path, &text, &why))
    throw UsageError(fmt::format("cannot read '{}': {}", path, why));
  LoadedTask loaded;
  try {
    loaded.program = ir::from_json(text);
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("'{}': {}", path, e.what()));
  }
  const std::vector<std::string> problems = ir::validate(loaded.program);
  if (!problems.empty()) {
    throw UsageError(fmt::format("'{}' is not a valid natmo IR: {}", path,
                                 fmt::join(problems, "; ")));
  }
  std::vector<std::string> names, sequences;
  for (const ir::Task& task : loaded.program.tasks) names.push_back(task.name);
  for (const ir::Sequence& s : loaded.program.sequences)
    sequences.push_back(s.name);
  const std::string chosen = choose_task(path, names, task_name, sequences);
  loaded.sequence = loaded.program.find_sequence(chosen);
  loaded.task = loaded.sequence
                    ? &loaded.program.tasks[static_cast<std::size_t>(
                          loaded.sequence->steps.front().task)]
                    : loaded.program.find_task(chosen);
  loaded.arm =
      std::make_shared<const ArmModel>(load_model(loaded.program.robot));
  return loaded;
}

}  // namespace

LoadedTask load_task(const std::string& path, const std::string& task_name,
                     std::ostream& err) {
  if (path.ends_with(".json")) return load_ir_json(path, task_name);
  LoadedTask loaded;
  loaded.compilation = compiler::load_file(path);
  compiler::Compilation& c = *loaded.compilation;
  // As natmo check, compile and test do: the same diagnostics everywhere.
  compiler::check_if_parsed(c);
  err << c.diags.render();
  if (c.diags.has_errors()) {
    throw UsageError(fmt::format("'{}' has {} error{}; nothing was run", path,
                                 c.diags.error_count(),
                                 c.diags.error_count() == 1 ? "" : "s"));
  }
  std::vector<std::string> sequences;
  for (const ast::SequenceDecl* s : c.sequences)
    sequences.push_back(s->name.text);
  const std::string chosen =
      choose_task(path, c.task_names(), task_name, sequences);
  compiler::LowerOptions options;
  options.task = chosen;
  try {
    loaded.program = compiler::lower(c, options);
  } catch (const compiler::LowerError& e) {
    throw UsageError(e.what());
  }
  loaded.sequence = loaded.program.find_sequence(chosen);
  loaded.task = loaded.sequence
                    ? &loaded.program.tasks[static_cast<std::size_t>(
                          loaded.sequence->steps.front().task)]
                    : loaded.program.find_task(chosen);
  if (!loaded.task)
    throw UsageError(fmt::format("task '{}' was not lowered", chosen));
  if (!c.arm)
    throw UsageError(
        fmt::format("'{}' names no robot (add `use robot NAME`)", path));
  loaded.arm = c.arm;
  // The simulation needs a body to move.
  if (loaded.arm->dof() == 0) {
    throw UsageError(fmt::format(
        "'{}': robot '{}' has no moving joint between its base '{}' and its tip '{}': there is nothing to run; choose a tip below a moving joint with `use robot NAME tip LINK`",
        path, loaded.arm->name, loaded.arm->base_link, loaded.arm->tip_link));
  }
  return loaded;
}

}  // namespace natmo::cli
