// The checker's run, and the names a file defines (see checker.hpp).
#include <map>
#include <stdexcept>

#include "natmo/compiler/overloaded.hpp"
#include "sema/checker.hpp"

namespace natmo::compiler {

// The words of the IR's lists (natmo/ir/enums/*.def).
const std::vector<std::string>& known_stall_classes() {
  static const std::vector<std::string> classes = [] {
    std::vector<std::string> names;
    // goal_reached is the classifier's "no stall" answer, not a stall;
    // blocked is the cause of a replan ahead of any stall.
    for (ir::StallClass k : enum_values<ir::StallClass>()) {
      if (k != ir::StallClass::kGoalReached && k != ir::StallClass::kBlocked)
        names.emplace_back(to_string(k));
    }
    return names;
  }();
  return classes;
}

const std::vector<std::string>& known_run_statuses() {
  static const std::vector<std::string> statuses = enum_names<ir::RunStatus>();
  return statuses;
}

const std::vector<std::string>& known_sequence_outcomes() {
  static const std::vector<std::string> outcomes =
      enum_names<ir::SequenceOutcome>();
  return outcomes;
}

const std::vector<FunctionInfo>& known_functions() {
  static const std::vector<FunctionInfo> functions = {
      {"sin", 1},  {"cos", 1}, {"tan", 1},   {"exp", 1}, {"log", 1},
      {"sqrt", 1}, {"abs", 1}, {"atan2", 2}, {"min", 2}, {"max", 2}};
  return functions;
}

const ast::SceneDecl* Compilation::find_scene(const std::string& name) const {
  for (const ast::SceneDecl* scene : scenes) {
    if (scene->name.text == name) return scene;
  }
  return nullptr;
}

const ast::TaskDecl* Compilation::find_task(const std::string& name) const {
  for (const ast::TaskDecl* task : tasks) {
    if (task->name.text == name) return task;
  }
  return nullptr;
}

std::vector<std::string> Compilation::task_names() const {
  std::vector<std::string> names;
  for (const ast::TaskDecl* task : tasks) names.push_back(task->name.text);
  return names;
}

void check(Compilation& compilation) {
  if (!compilation.inputs_resolved) {
    throw std::logic_error(
        "check() needs the robot and scene files loaded first (resolve_inputs, or resolve_and_check of driver.hpp)");
  }
  sema::Checker(compilation).run();
}

namespace sema {

void Checker::run() {
  collect_definitions();
  resolve_robot();
  for (ast::SceneDecl* scene : scenes_) check_scene(*scene);
  for (ast::TaskDecl* task : tasks_) check_task(*task);
  for (const ast::SequenceDecl* sequence : sequences_)
    check_sequence(*sequence);
  check_collision_geometry();
  c_.checked = true;
}

void Checker::collect_definitions() {
  std::map<std::string, ast::SourceRange> robots, scenes, tasks;
  for (ast::File& file : c_.files) {
    for (ast::Item& item : file.items) {
      std::visit(overloaded{
                     [&](ast::RobotDecl& robot) {
                       if (define(robots, "robot", robot.name))
                         robot_decls_.push_back(&robot);
                     },
                     [&](ast::SceneDecl& scene) {
                       if (define(scenes, "scene", scene.name)) {
                         scenes_.push_back(&scene);
                         c_.scenes.push_back(&scene);
                       }
                     },
                     [&](ast::TaskDecl& task) {
                       if (define(tasks, "task", task.name)) {
                         tasks_.push_back(&task);
                         c_.tasks.push_back(&task);
                       }
                     },
                     // One name space with the tasks: `natmo run --task`
                     // names either.
                     [&](const ast::SequenceDecl& sequence) {
                       if (define(tasks, "sequence", sequence.name)) {
                         sequences_.push_back(&sequence);
                         c_.sequences.push_back(&sequence);
                       }
                     },
                     // The resolve step chose the first `use robot`.
                     [&](const ast::UseRobot& use) {
                       if (&use == c_.use_robot) return;
                       d_.report(DK::kMultipleRobots, use.range);
                       d_.report(DK::kPreviousStatement, c_.use_robot->range,
                                 "use robot");
                     },
                     [](const ast::Import&) {},
                 },
                 item);
    }
  }
}

bool Checker::define(std::map<std::string, ast::SourceRange>& table,
                     const char* what, const ast::Name& name) {
  auto [it, inserted] = table.emplace(name.text, name.range);
  if (!inserted) {
    d_.report(DK::kDuplicateDefinition, name.range, what, name.text);
    d_.report(DK::kPreviousDefinition, it->second, name.text);
  }
  return inserted;
}

void Checker::did_you_mean(const ast::Name& name,
                           const std::vector<std::string>& candidates) {
  const std::string near = closest_match(name.text, candidates);
  if (!near.empty()) d_.report(DK::kDidYouMean, name.range, near);
}

std::vector<std::string> Checker::frame_names() const {
  std::vector<std::string> names;
  if (!c_.arm) return names;
  for (const Frame& frame : c_.arm->frames) names.push_back(frame.name);
  if (!c_.arm->find_frame("tip")) names.push_back("tip");
  return names;
}

}  // namespace sema

}  // namespace natmo::compiler
