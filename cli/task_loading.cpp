#include "task_loading.hpp"

#include <fmt/format.h>

#include <ostream>

#include "command.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/sema.hpp"

namespace natmo::cli {

LoadedTask load_task(const std::string& path, const std::string& task_name,
                     std::ostream& err) {
  LoadedTask loaded;
  loaded.compilation = compiler::load_file(path);
  compiler::Compilation& c = *loaded.compilation;
  if (!c.files.empty()) compiler::resolve_and_check(c);
  err << c.diags.render();
  if (c.diags.has_errors()) {
    throw UsageError(fmt::format("'{}' has {} error{}; nothing was run", path,
                                 c.diags.error_count(),
                                 c.diags.error_count() == 1 ? "" : "s"));
  }
  const std::vector<std::string> names = c.task_names();
  if (names.empty())
    throw UsageError(fmt::format("'{}' defines no task to run", path));
  std::string chosen = task_name;
  if (chosen.empty()) {
    if (names.size() > 1) {
      throw UsageError(
          fmt::format("'{}' defines {} tasks ({}): choose one with --task",
                      path, names.size(), fmt::join(names, ", ")));
    }
    chosen = names.front();
  }
  if (!c.find_task(chosen)) {
    throw UsageError(fmt::format("'{}' has no task '{}'; its tasks: {}", path,
                                 chosen, fmt::join(names, ", ")));
  }
  compiler::LowerOptions options;
  options.task = chosen;
  try {
    loaded.program = compiler::lower(c, options);
  } catch (const compiler::LowerError& e) {
    throw UsageError(e.what());
  }
  loaded.task = loaded.program.find_task(chosen);
  if (!loaded.task)
    throw UsageError(fmt::format("task '{}' was not lowered", chosen));
  if (!c.arm)
    throw UsageError(
        fmt::format("'{}' names no robot (add `use robot NAME`)", path));
  loaded.arm = c.arm;
  return loaded;
}

}  // namespace natmo::cli
