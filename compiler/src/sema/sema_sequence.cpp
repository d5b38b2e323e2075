// A sequence's steps against the file's tasks, and its expectations.
#include <algorithm>

#include "sema/checker.hpp"

namespace natmo::compiler::sema {

bool Checker::task_adapts(const std::string& task) const {
  const ast::TaskDecl* decl = c_.find_task(task);
  if (!decl) return false;
  const ast::GravityMode* gravity = decl->find<ast::GravityMode>();
  return gravity && gravity->adaptive;
}

// `then` and `else` go forward only, so that every sequence ends.
void Checker::check_step_target(const ast::SequenceDecl& sequence,
                                const ast::Step& step, const ast::Name& target,
                                const char* end_word) {
  if (target.text == end_word) return;
  std::vector<std::string> names;
  int step_index = -1, target_index = -1;
  for (const ast::SequenceStmt& stmt : sequence.body) {
    const auto* s = std::get_if<ast::Step>(&stmt);
    if (!s) continue;
    if (s == &step) step_index = static_cast<int>(names.size());
    if (s->task.text == target.text && target_index < 0)
      target_index = static_cast<int>(names.size());
    names.push_back(s->task.text);
  }
  if (target_index < 0) {
    d_.report(DK::kUnknownStepTarget, target.range, target.text,
              sequence.name.text, end_word);
    names.emplace_back(end_word);
    did_you_mean(target, names);
  } else if (target_index <= step_index) {
    d_.report(DK::kStepTargetNotLater, target.range, step.task.text,
              target.text, target.text, step.task.text);
  }
}

void Checker::check_sequence(const ast::SequenceDecl& sequence) {
  const std::string& name = sequence.name.text;
  std::map<std::string, ast::SourceRange> steps;
  bool adaptive = false;
  for (const ast::SequenceStmt& stmt : sequence.body) {
    const auto* step = std::get_if<ast::Step>(&stmt);
    if (!step) continue;
    const ast::Name& task = step->task;
    if (!c_.find_task(task.text)) {
      d_.report(DK::kUnknownStepTask, task.range, name, task.text,
                join(c_.task_names()));
      did_you_mean(task, c_.task_names());
    } else if (auto [it, added] = steps.emplace(task.text, task.range);
               !added) {
      d_.report(DK::kDuplicateStep, task.range, task.text, name);
      d_.report(DK::kPreviousDefinition, it->second, task.text);
    }
    adaptive = adaptive || task_adapts(task.text);
    if (step->grasp && c_.arm) check_plant_payload(step->grasp->payload);
    if (step->until) {
      const ast::StepCriterion& until = *step->until;
      if (until.time &&
          quantity_ok(*until.time, Dimension::kTime, "the time of `until`")) {
        time_limit(*until.time, "the time of `until`");
      }
      if (until.stall_class) {
        known_word(*until.stall_class, known_stall_classes(),
                   DK::kUnknownStallClass);
      }
    }
    if (step->then) check_step_target(sequence, *step, *step->then, "end");
    if (step->otherwise)
      check_step_target(sequence, *step, *step->otherwise, "stop");
  }
  if (steps.empty() &&
      std::none_of(sequence.body.begin(), sequence.body.end(),
                   [](const ast::SequenceStmt& s) {
                     return std::holds_alternative<ast::Step>(s);
                   })) {
    d_.report(DK::kEmptySequence, sequence.name.range, name);
  }
  for (const ast::SequenceStmt& stmt : sequence.body) {
    const auto* expect = std::get_if<ast::Expect>(&stmt);
    if (!expect) continue;
    if (expect->step && !steps.count(expect->step->text)) {
      std::vector<std::string> names;
      for (const auto& [step_name, range] : steps) names.push_back(step_name);
      d_.report(DK::kUnknownStepTarget, expect->step->range, expect->step->text,
                name, "a step");
      did_you_mean(*expect->step, names);
      continue;
    }
    if (expect->sampling) {
      d_.report(DK::kSampledInSequence, expect->range,
                c_.sources.statement_text(expect->range));
      continue;
    }
    // Without a model the tasks have said so (no_robot), and nothing that
    // depends on the robot (a joint vector) can be checked.
    if (!c_.arm) continue;
    const bool adapts =
        expect->step ? task_adapts(expect->step->text) : adaptive;
    check_expect(*expect, name, true, adapts);
  }
}

}  // namespace natmo::compiler::sema
