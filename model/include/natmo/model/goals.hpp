// The goals of a task: which terms are goals (quadratic joint and point
// goals, orientation goals, the end of a followed curve), their errors, and the
// task's full joint goal. Shared by the runtime's goal monitor and stall
// classifier, the planner's inverse kinematics and goal regions, and the
// compiler's analysis.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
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

// The tolerance the task's `expect converged` statements give a goal of
// `kind`, in its unit (the smallest of them); 0 when none gives one. Joint
// and orientation goals take an expectation's angle tolerance when it has
// one (Expectation::angle_tolerance).
double expected_goal_tolerance(const ir::Task& task, GoalKind kind);

// Where a point map's point is (base frame) and how an orientation map's
// frame is turned (base frame), at the body poses of `data` (set by forward
// kinematics).
Eigen::Vector3d map_point(const ir::TaskMap& map, const ArmData& data);
Eigen::Matrix3d map_rotation(const ArmModel& model, const ir::TaskMap& map,
                             const ArmData& data);

// The error of each kind of goal term: ||q_sel - q*|| (rad) of a joint goal
// at q; ||p - p*|| (m) of a point goal at its point p (map_point); the angle
// (rad) of R*^T R of an orientation goal at its frame's rotation R
// (map_rotation), robust near 0 and pi.
double joint_goal_error(const ir::Term& goal,
                        const Eigen::Ref<const Eigen::VectorXd>& q);
double point_goal_error(const ir::Term& goal, const Eigen::Vector3d& point);
double orientation_goal_error(const ir::Term& goal,
                              const Eigen::Matrix3d& rotation);

// The index of the task's joint goal term (quadratic on kJoints) when it
// selects every joint and is the task's only goal term, else -1.
int full_joint_goal_term(const ArmModel& model, const ir::Task& task);

// The configuration of the task's full joint goal (full_joint_goal_term),
// in joint order; empty when the task has none.
Eigen::VectorXd full_joint_goal(const ArmModel& model, const ir::Task& task);

}  // namespace natmo
