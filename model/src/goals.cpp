// The task's goals as the runtime, the planner and the analysis see them.
#include "natmo/model/goals.hpp"

#include <algorithm>
#include <cmath>

namespace natmo {

std::string_view to_string(GoalKind kind) {
  switch (kind) {
    case GoalKind::kJoints:
      return "joints";
    case GoalKind::kPoint:
      return "point";
    case GoalKind::kOrientation:
      return "orientation";
  }
  return "?";
}

bool is_goal_term(const ir::Term& term) {
  const ir::MapKind map = term.map.kind;
  const ir::PotentialKind pot = term.potential.kind;
  if (pot == ir::PotentialKind::kQuadratic) {
    return map == ir::MapKind::kJoints || map == ir::MapKind::kPoint;
  }
  // `follow`: a point goal at the curve's end (Potential::target).
  if (pot == ir::PotentialKind::kCurve) return map == ir::MapKind::kPoint;
  return map == ir::MapKind::kOrientation &&
         pot == ir::PotentialKind::kOrientation;
}

double expected_goal_tolerance(const ir::Task& task, GoalKind kind) {
  double tolerance = 0.0;
  for (const ir::Expectation& e : task.expectations) {
    if (e.kind != ir::ExpectKind::kConverged || !(e.tolerance > 0.0)) continue;
    const double own = kind != GoalKind::kPoint && e.angle_tolerance > 0.0
                           ? e.angle_tolerance
                           : e.tolerance;
    tolerance = tolerance > 0.0 ? std::min(tolerance, own) : own;
  }
  return tolerance;
}

Eigen::Vector3d map_point(const ir::TaskMap& map, const ArmData& data) {
  return map.body < 0 ? map.point
                      : Eigen::Vector3d(data.body_pose[map.body] * map.point);
}

Eigen::Matrix3d map_rotation(const ArmModel& model, const ir::TaskMap& map,
                             const ArmData& data) {
  const Eigen::Matrix3d placement =
      model.frames[map.frame_index].placement.linear();
  return map.body < 0
             ? placement
             : Eigen::Matrix3d(data.body_pose[map.body].linear() * placement);
}

double joint_goal_error(const ir::Term& goal,
                        const Eigen::Ref<const Eigen::VectorXd>& q) {
  const std::vector<int>& joints = goal.map.joints;
  double sum = 0.0;
  for (size_t a = 0; a < joints.size(); ++a) {
    const double e = q[joints[a]] - goal.potential.target[a];
    sum += e * e;
  }
  return std::sqrt(sum);
}

double point_goal_error(const ir::Term& goal, const Eigen::Vector3d& point) {
  return (point - goal.potential.target.head<3>()).norm();
}

double orientation_goal_error(const ir::Term& goal,
                              const Eigen::Matrix3d& rotation) {
  const Eigen::Matrix3d r =
      goal.potential.target_rotation.transpose() * rotation;
  // atan2 of sin and cos stays accurate where acos or asin alone would not.
  const Eigen::Vector3d axis_sin(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0),
                                 r(1, 0) - r(0, 1));
  const double cosine = 0.5 * (r.trace() - 1.0);
  return std::atan2(0.5 * axis_sin.norm(), cosine);
}

int full_joint_goal_term(const ArmModel& model, const ir::Task& task) {
  int found = -1;
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    const ir::Term& term = task.terms[t];
    if (!is_goal_term(term)) continue;
    if (found >= 0 || term.map.kind != ir::MapKind::kJoints) return -1;
    found = t;
  }
  if (found < 0) return -1;
  std::vector<int> joints = task.terms[found].map.joints;
  std::sort(joints.begin(), joints.end());
  const int n = model.dof();
  if (static_cast<int>(joints.size()) != n) return -1;
  for (int j = 0; j < n; ++j) {
    if (joints[j] != j) return -1;
  }
  return found;
}

Eigen::VectorXd full_joint_goal(const ArmModel& model, const ir::Task& task) {
  const int term = full_joint_goal_term(model, task);
  if (term < 0) return {};
  const ir::Term& goal = task.terms[term];
  Eigen::VectorXd q(model.dof());
  for (size_t a = 0; a < goal.map.joints.size(); ++a) {
    q[goal.map.joints[a]] = goal.potential.target[a];
  }
  return q;
}

}  // namespace natmo
