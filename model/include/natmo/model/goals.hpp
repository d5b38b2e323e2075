// The goals of a task: which terms are goals (quadratic joint and point
// goals, orientation goals), their errors, and the task's full joint goal.
// Shared by the runtime's goal monitor and stall classifier, the planner's
// inverse kinematics and goal regions, and the compiler's analysis.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo {

enum class GoalKind { kJoints, kPoint, kOrientation };
std::string_view to_string(GoalKind kind);

struct GoalError {
  int term = -1;     // index into Task::terms
  std::string name;  // the term's name
  GoalKind kind = GoalKind::kJoints;
  double error = 0.0;      // rad (joints, orientation) or m (point)
  double tolerance = 0.0;  // same unit
  std::string_view unit() const {
    return kind == GoalKind::kPoint ? "m" : "rad";
  }
  bool met() const { return error <= tolerance; }
};

// True for the terms GoalMonitor and classify_stall count as goals.
bool is_goal_term(const ir::Term& term);

// The index of the task's joint goal term (quadratic on kJoints) when it
// selects every joint and is the task's only goal term, else -1.
int full_joint_goal_term(const ArmModel& model, const ir::Task& task);

// The configuration of the task's full joint goal (full_joint_goal_term),
// in joint order; empty when the task has none.
Eigen::VectorXd full_joint_goal(const ArmModel& model, const ir::Task& task);

}  // namespace natmo
