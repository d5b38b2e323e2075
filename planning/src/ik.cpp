// solve_goal_region: configurations that meet a task's goals, for the planner
// to plan to. Damped least squares on the stacked goal residuals from many
// seeds (the hint, then uniform samples inside the joint limits), keeping the
// converged, valid and mutually distinct solutions.
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "natmo/model/goals.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo/runtime/stall.hpp"

namespace natmo {
namespace {

// One goal term in the residual stack.
struct IkGoal {
  const ir::Term* term = nullptr;
  GoalKind kind = GoalKind::kJoints;
  int row = 0;  // first row in the stack
  int rows = 0;
  double tolerance = 0.0;  // m (point) or rad (joints, orientation)
  Eigen::Matrix3d placement = Eigen::Matrix3d::Identity();  // orientation
};

// The rotation vector of r (axis times angle), robust near 0 and pi.
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

// Residuals of every goal at the body poses in `data` (q for joint goals);
// the largest error relative to its tolerance (<= 1: all met).
double residuals(const ArmData& data, const std::vector<IkGoal>& goals,
                 const Eigen::VectorXd& q, Eigen::VectorXd& r) {
  double worst = 0.0;
  for (const IkGoal& goal : goals) {
    const ir::TaskMap& map = goal.term->map;
    const ir::Potential& pot = goal.term->potential;
    double error = 0.0;
    switch (goal.kind) {
      case GoalKind::kJoints:
        for (int a = 0; a < goal.rows; ++a) {
          r[goal.row + a] = q[map.joints[a]] - pot.target[a];
        }
        error = joint_goal_error(*goal.term, q);
        break;
      case GoalKind::kPoint: {
        const Eigen::Vector3d p = map_point(map, data);
        r.segment<3>(goal.row) = p - pot.target.head<3>();
        error = point_goal_error(*goal.term, p);
        break;
      }
      case GoalKind::kOrientation: {
        const Eigen::Matrix3d rotation =
            map.body < 0 ? goal.placement
                         : Eigen::Matrix3d(data.body_pose[map.body].linear() *
                                           goal.placement);
        const Eigen::Matrix3d& target = pot.target_rotation;
        // log(R*^T R) is in the target frame; R* maps it to the base frame,
        // where the angular-velocity Jacobian acts.
        const Eigen::Vector3d log = rotation_log(target.transpose() * rotation);
        r.segment<3>(goal.row) = target * log;
        error = orientation_goal_error(*goal.term, rotation);
        break;
      }
    }
    worst = std::max(worst, error / goal.tolerance);
  }
  return worst;
}

void jacobian(const ArmModel& model, const ArmData& data,
              const std::vector<IkGoal>& goals, Eigen::MatrixXd& point_j,
              Eigen::MatrixXd& j) {
  const int n = model.dof();
  j.setZero();
  for (const IkGoal& goal : goals) {
    const ir::TaskMap& map = goal.term->map;
    switch (goal.kind) {
      case GoalKind::kJoints:
        for (int a = 0; a < goal.rows; ++a) j(goal.row + a, map.joints[a]) = 1;
        break;
      case GoalKind::kPoint:
        if (map.body < 0) break;
        point_jacobian(model, data, map.body, map.point, point_j);
        j.middleRows<3>(goal.row) = point_j;
        break;
      case GoalKind::kOrientation:
        // Angular velocity of the body: the revolute axes before it.
        for (int i = 0; i <= map.body && i < n; ++i) {
          if (model.joints[i].type == JointType::kRevolute) {
            j.block<3, 1>(goal.row, i) = data.body_pose[i].linear().col(2);
          }
        }
        break;
    }
  }
}

}  // namespace

IkResult solve_goal_region(const ArmModel& model, const ir::Task& task,
                           CollisionChecker& checker,
                           const Eigen::VectorXd& hint,
                           const IkOptions& options) {
  IkResult result;
  const int n = model.dof();

  // Tolerances: the options', or the task's expect-converged tolerance when
  // that is smaller (as GoalMonitor reads it, in each goal's own unit).
  auto tolerance = [&](GoalKind kind, double own) {
    const double expected = expected_goal_tolerance(task, kind);
    return expected > 0.0 ? std::min(own, expected) : own;
  };

  std::vector<IkGoal> goals;
  int rows = 0;
  for (const ir::Term& term : task.terms) {
    if (!is_goal_term(term)) continue;
    IkGoal goal;
    goal.term = &term;
    goal.row = rows;
    const ir::TaskMap& map = term.map;
    if (map.kind == ir::MapKind::kJoints) {
      goal.kind = GoalKind::kJoints;
      goal.rows = static_cast<int>(map.joints.size());
      goal.tolerance = tolerance(GoalKind::kJoints, options.angle_tolerance);
      for (int joint : map.joints) {
        if (joint < 0 || joint >= n) {
          result.message =
              fmt::format("goal '{}' names joint {}, but the arm has {} joints",
                          term.name, joint, n);
          return result;
        }
      }
      if (term.potential.target.size() != goal.rows) {
        result.message =
            fmt::format("goal '{}' has {} targets for {} joints", term.name,
                        term.potential.target.size(), goal.rows);
        return result;
      }
    } else if (map.kind == ir::MapKind::kPoint) {
      goal.kind = GoalKind::kPoint;
      goal.rows = 3;
      goal.tolerance = tolerance(GoalKind::kPoint, options.position_tolerance);
      if (term.potential.target.size() < 3) {
        result.message =
            fmt::format("point goal '{}' has no 3-d target", term.name);
        return result;
      }
    } else {
      goal.kind = GoalKind::kOrientation;
      goal.rows = 3;
      goal.tolerance =
          tolerance(GoalKind::kOrientation, options.angle_tolerance);
      if (map.frame_index < 0 ||
          map.frame_index >= static_cast<int>(model.frames.size())) {
        result.message = fmt::format(
            "orientation goal '{}' names frame {}, which the arm does not have",
            term.name, map.frame_index);
        return result;
      }
      goal.placement = model.frames[map.frame_index].placement.linear();
    }
    if (map.kind != ir::MapKind::kJoints && map.body >= n) {
      result.message =
          fmt::format("goal '{}' is on body {}, but the arm has {}", term.name,
                      map.body, n);
      return result;
    }
    rows += goal.rows;
    goals.push_back(goal);
  }
  if (goals.empty()) {
    result.message = fmt::format(
        "task '{}' has no goal or orient statement to solve for", task.name);
    return result;
  }

  // Sampling box: the limits; a joint without limits: [-pi, pi].
  Eigen::VectorXd lower(n), upper(n);
  for (int i = 0; i < n; ++i) {
    const Joint& joint = model.joints[i];
    lower[i] = joint.lower > -1e299 ? joint.lower : -M_PI;
    upper[i] = joint.upper < 1e299 ? joint.upper : M_PI;
  }
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  ArmData data(model);
  Eigen::VectorXd r(rows), q(n), dq(n);
  Eigen::MatrixXd j(rows, n), point_j(3, n), jjt(rows, rows);
  const double lambda2 = options.damping * options.damping;
  constexpr double kMaxStep = 0.5;  // rad (norm): keeps DLS steps local
  double closest = std::numeric_limits<double>::infinity();
  std::string first_invalid;

  const int seeds = std::max(0, options.seeds) + (hint.size() == n ? 1 : 0);
  for (int s = 0; s < seeds; ++s) {
    if (static_cast<int>(result.solutions.size()) >= options.max_solutions)
      break;
    if (s == 0 && hint.size() == n) {
      q = hint;
    } else {
      for (int i = 0; i < n; ++i)
        q[i] = lower[i] + (upper[i] - lower[i]) * unit(rng);
    }
    q = q.cwiseMax(lower).cwiseMin(upper);
    ++result.attempts;

    bool converged = false;
    double worst = 0.0;
    for (int it = 0; it <= options.max_iterations; ++it) {
      forward_kinematics(model, data, q);
      worst = residuals(data, goals, q, r);
      if (worst <= 1.0) {
        converged = true;
        break;
      }
      if (it == options.max_iterations) break;
      jacobian(model, data, goals, point_j, j);
      jjt.noalias() = j * j.transpose();
      jjt.diagonal().array() += lambda2;
      dq.noalias() = -j.transpose() * jjt.ldlt().solve(r);
      const double step = dq.norm();
      if (step > kMaxStep) dq *= kMaxStep / step;
      q = (q + dq).cwiseMax(lower).cwiseMin(upper);
    }
    closest = std::min(closest, worst);
    if (!converged) continue;
    ++result.converged;
    const Contact contact = checker.first_contact(q);
    if (contact.kind != Contact::Kind::kNone) {
      if (first_invalid.empty())
        first_invalid = contact.describe(model, &task.objects);
      continue;
    }
    const bool distinct =
        std::none_of(result.solutions.begin(), result.solutions.end(),
                     [&](const Eigen::VectorXd& other) {
                       return (other - q).norm() <= options.distinct;
                     });
    if (distinct) result.solutions.push_back(q);
  }

  if (result.solutions.empty()) {
    if (result.converged > 0) {
      result.message = fmt::format(
          "{} of {} inverse-kinematics seeds reached the goals of task '{}', but none is collision free (the first: {})",
          result.converged, result.attempts, task.name, first_invalid);
    } else {
      result.message = fmt::format(
          "none of {} inverse-kinematics seeds reached the goals of task '{}' (the closest stopped at {:.3g} times its tolerance): the goal may be out of reach",
          result.attempts, task.name, closest);
    }
  }
  return result;
}

}  // namespace natmo
