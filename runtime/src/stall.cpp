// Goal errors, the stall window and the classification of stalls (see
// stall.hpp for the rules).
#include "natmo/runtime/stall.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/runtime/potentials.hpp"

namespace natmo {
namespace {

constexpr double kNoLimit = 1e299;
// Under `gravity none`, gravity is named as what holds the arm when g(q) and
// grad phi cancel to within this share of ||grad phi||.
constexpr double kGravityHoldShare = 0.05;

// Joint j's distance to the limit the goals push it towards and the size of
// that push (positive: into the limit), given the goals' gradient.
struct LimitProximity {
  double distance = 1e300;  // to the limit pushed towards
  double margin = 0.0;      // the zone that counts as "at the limit"
  double push = 0.0;
};

}  // namespace

// ---- GoalMonitor ----

GoalMonitor::GoalMonitor(const ArmModel& model, const ir::Task& task)
    : model_(model), task_(task) {
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    const ir::Term& term = task.terms[t];
    if (!is_goal_term(term)) continue;
    GoalError goal;
    goal.term = t;
    goal.name = term.name;
    switch (term.map.kind) {
      case ir::MapKind::kJoints:
        goal.kind = GoalKind::kJoints;
        break;
      case ir::MapKind::kPoint:
        goal.kind = GoalKind::kPoint;
        break;
      default:
        goal.kind = GoalKind::kOrientation;
        break;
    }
    const double tolerance = expected_goal_tolerance(task, goal.kind);
    goal.tolerance = tolerance > 0.0                 ? tolerance
                     : goal.kind == GoalKind::kPoint ? kDefaultPointTolerance
                                                     : kDefaultAngleTolerance;
    goal.error = std::numeric_limits<double>::infinity();
    errors_.push_back(goal);
  }
}

void GoalMonitor::update(const ArmData& data,
                         const Eigen::Ref<const Eigen::VectorXd>& q) {
  for (GoalError& goal : errors_) {
    const ir::Term& term = task_.terms[goal.term];
    switch (goal.kind) {
      case GoalKind::kJoints:
        goal.error = joint_goal_error(term, q);
        break;
      case GoalKind::kPoint:
        goal.error = point_goal_error(term, map_point(term.map, data));
        break;
      case GoalKind::kOrientation:
        goal.error =
            orientation_goal_error(term, map_rotation(model_, term.map, data));
        break;
    }
  }
}

bool GoalMonitor::all_met() const {
  if (errors_.empty()) return false;
  for (const GoalError& goal : errors_) {
    if (!goal.met()) return false;
  }
  return true;
}

// ---- StallDetector ----

StallDetector::StallDetector(const ir::StallSettings& settings,
                             double no_progress_window,
                             double slow_progress_window,
                             double slow_progress_fraction)
    : settings_(settings) {
  no_progress_.window = no_progress_window;
  no_progress_.fraction = settings.progress;
  slow_progress_.window = slow_progress_window;
  slow_progress_.fraction = std::max(slow_progress_fraction, settings.progress);
}

bool StallDetector::LowWatch::expired(double t, double potential,
                                      double floor) {
  if (window <= 0.0) return false;
  if (!tracking ||
      potential < low - fraction * std::max(std::abs(low), floor)) {
    tracking = true;
    low = potential;
    time = t;
    return false;
  }
  return t - time >= window;
}

bool StallDetector::update(double t, double speed, double potential,
                           bool goals_met) {
  peak_potential_ = std::max(peak_potential_, std::abs(potential));
  if (goals_met) {
    armed_ = false;
    no_progress_.tracking = false;
    slow_progress_.tracking = false;
    return false;
  }
  const double floor = std::max(1e-6 * peak_potential_, 1e-12);
  for (LowWatch* watch : {&no_progress_, &slow_progress_}) {
    if (watch->expired(t, potential, floor)) {
      start_time_ = watch->time;
      start_potential_ = watch->low;
      last_progress_ =
          (watch->low - potential) / std::max(std::abs(watch->low), floor);
      armed_ = false;
      no_progress_.tracking = false;
      slow_progress_.tracking = false;
      last_no_progress_ = true;
      return true;
    }
  }
  if (!(speed < settings_.velocity)) {
    armed_ = false;
    return false;
  }
  if (!armed_) {
    armed_ = true;
    start_time_ = t;
    start_potential_ = potential;
    return false;
  }
  // Half a control period of slack so that a window of 0.5 s at 1 kHz
  // closes on the 500th sample despite rounding of t.
  if (t - start_time_ < settings_.window * (1.0 - 1e-9) - 1e-12) return false;
  // A potential that has decayed below a millionth of its peak makes no
  // progress that matters, even if it still halves every window.
  const double scale =
      std::max({std::abs(start_potential_), 1e-6 * peak_potential_, 1e-12});
  last_progress_ = (start_potential_ - potential) / scale;
  if (last_progress_ < settings_.progress) {
    armed_ = false;
    no_progress_.tracking = false;
    slow_progress_.tracking = false;
    last_no_progress_ = false;
    return true;
  }
  start_time_ = t;  // still making progress: a new window starts here
  start_potential_ = potential;
  return false;
}

// ---- classify_stall ----

namespace {

// The goals' gradient (returned; its norm in d) and, for each task-space
// goal, its pull f in task space and through its Jacobian: the pull scale,
// and the unmet goal whose pull J^T f vanishes most.
Eigen::VectorXd measure_goal_pulls(const ArmModel& model, const ir::Task& task,
                                   const GoalMonitor& goals,
                                   const Eigen::VectorXd& q,
                                   StallDiagnosis& d) {
  const int n = model.dof();
  ArmData data(model);
  forward_kinematics(model, data, q);
  natmo::TermWorkspace work(n);
  Eigen::VectorXd goal_gradient = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd jacobian(6, n), task_jacobian;
  Eigen::VectorXd f;
  double best_ratio = std::numeric_limits<double>::infinity();
  for (const GoalError& goal : goals.errors()) {
    const ir::Term& term = task.terms[goal.term];
    Eigen::VectorXd term_gradient = Eigen::VectorXd::Zero(n);
    natmo::term_potential(model, data, term, task.objects, q, term.weight,
                          term_gradient, work);
    goal_gradient += term_gradient;
    if (goal.kind == GoalKind::kJoints) {
      // J is a selection (sigma = 1): the pull is K (q - q*) itself.
      const double pull = term_gradient.norm();
      d.pull_scale = std::max(d.pull_scale, pull);
      continue;
    }
    if (goal.kind == GoalKind::kPoint) {
      task_jacobian.resize(3, n);
      point_jacobian(model, data, term.map.body, term.map.point, task_jacobian);
      f = term.weight * term.potential.stiffness *
          (map_point(term.map, data) - term.potential.target.head<3>());
    } else {
      frame_jacobian(model, data, term.map.frame_index, jacobian);
      task_jacobian = jacobian.bottomRows(3);
      Eigen::Vector3d g;
      natmo::orientation_potential(map_rotation(model, term.map, data),
                                   term.potential.target_rotation,
                                   term.potential.rotation_stiffness, &g);
      f = term.weight * g;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(task_jacobian);
    const Eigen::VectorXd& sigma = svd.singularValues();
    const double sigma_max = sigma.size() > 0 ? sigma[0] : 0.0;
    const double sigma_min = sigma.size() > 0 ? sigma[sigma.size() - 1] : 0.0;
    const double pull = sigma_max * f.norm();
    d.pull_scale = std::max(d.pull_scale, pull);
    const double ratio =
        pull > 0.0 ? (task_jacobian.transpose() * f).norm() / pull : 1.0;
    if (!goal.met() && ratio < best_ratio) {
      best_ratio = ratio;
      d.goal = goal.name;
      d.jacobian_min_singular_value = sigma_min;
      d.jacobian_max_singular_value = sigma_max;
      d.task_gradient_norm = f.norm();
      d.pull_ratio = ratio;
    }
  }
  d.goal_gradient_norm = goal_gradient.norm();
  return goal_gradient;
}

// The extreme eigenvalues of the Hessian of phi at q; leaves the law at q.
void measure_curvature(Law& law, const Eigen::VectorXd& q,
                       const StallClassifierSettings& settings,
                       StallDiagnosis& d) {
  const int n = law.dof();
  // Hessian of phi by central differences of the analytic gradient.
  Eigen::MatrixXd hessian(n, n);
  Eigen::VectorXd qh = q;
  for (int j = 0; j < n; ++j) {
    qh[j] = q[j] + settings.hessian_step;
    law.evaluate(qh);
    hessian.col(j) = law.gradient();
    qh[j] = q[j] - settings.hessian_step;
    law.evaluate(qh);
    hessian.col(j) -= law.gradient();
    hessian.col(j) /= 2.0 * settings.hessian_step;
    qh[j] = q[j];
  }
  law.evaluate(q);  // leave the law at q
  const Eigen::MatrixXd symmetric = 0.5 * (hessian + hessian.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(
      symmetric, Eigen::EigenvaluesOnly);
  d.hessian_min_eigenvalue = eigen.eigenvalues()[0];
  d.hessian_max_eigenvalue = eigen.eigenvalues()[n - 1];
}

// Test 2: not at a critical point of phi, something outside the potential
// holds the arm. A joint on its hard limit that phi drives further in is the
// plant's stop doing so (a plant with hard stops), reported as a joint limit;
// else a plant mismatch.
void held_off_critical_point(const ArmModel& model, const ir::Task& task,
                             const Eigen::VectorXd& q,
                             const Eigen::VectorXd& total_gradient,
                             const Eigen::VectorXd& goal_gradient, double scale,
                             const StallClassifierSettings& settings,
                             StallDiagnosis& d) {
  const int n = model.dof();
  double best_force = 0.0;
  for (int j = 0; j < n; ++j) {
    const double force = -total_gradient[j];
    const double hard =
        force > 0.0 ? model.joints[j].upper : model.joints[j].lower;
    if (!(std::abs(hard) < kNoLimit)) continue;
    const double distance = force > 0.0 ? hard - q[j] : q[j] - hard;
    if (distance < settings.hard_limit_margin &&
        std::abs(force) >= settings.balance * scale &&
        std::abs(force) >= settings.limit_push_share * d.total_gradient_norm &&
        std::abs(force) > best_force) {
      best_force = std::abs(force);
      d.joint = j;
      d.joint_name = model.joints[j].name;
      d.limit_distance = distance;
      d.goal_push = std::abs(-goal_gradient[j]);
    }
  }
  if (d.joint >= 0) {
    d.kind = StallClass::kJointLimit;
    d.reason = fmt::format(
        "joint '{}' rests on its {} limit ({:.3g} from it): the potential drives it further with {:.3g} ({:.0f}% of ||grad phi|| = {:.3g}) and the stop holds it",
        d.joint_name, total_gradient[d.joint] < 0.0 ? "upper" : "lower",
        d.limit_distance, best_force,
        100.0 * best_force / std::max(d.total_gradient_norm, 1e-300),
        d.total_gradient_norm);
    return;
  }
  d.kind = StallClass::kPlantMismatch;
  const std::string unbalanced = fmt::format(
      "the arm is at rest but ||grad phi|| = {:.3g} is {:.3g} of the goals' pull {:.3g}",
      d.total_gradient_norm, d.total_gradient_norm / scale, d.pull_scale);
  if (task.gravity == ir::GravityMode::kNone) {
    // At rest without compensation the plant's g(q) meets the command
    // -grad phi: when the two cancel, gravity alone holds the arm.
    ArmData data(model);
    const Eigen::VectorXd weight = gravity(model, data, q);
    const double imbalance = (weight + total_gradient).norm();
    if (imbalance <= kGravityHoldShare * d.total_gradient_norm) {
      d.reason = fmt::format(
          "{}: gravity holds it (||g(q)|| = {:.3g}), which the task does not compensate (`gravity none`): the arm rests where the potential carries its weight; write `gravity compensate` or stiffen the goal",
          unbalanced, weight.norm());
      return;
    }
    d.reason = fmt::format(
        "{}: forces the law does not model (gravity, which the task does not compensate, friction, an unknown payload, torque saturation) hold it",
        unbalanced);
    return;
  }
  d.reason = fmt::format(
      "{}: forces the law does not model (friction, an unknown payload, torque saturation) hold it",
      unbalanced);
}

// Test 3: a joint held at a limit (hard, or a barrier's zone) against the
// goals' push. True when classified.
bool held_at_limit(const ArmModel& model, const ir::Task& task,
                   const Eigen::VectorXd& q,
                   const Eigen::VectorXd& goal_gradient, double scale,
                   const StallClassifierSettings& settings, StallDiagnosis& d) {
  const int n = model.dof();
  double best_push = 0.0;
  for (int j = 0; j < n; ++j) {
    // The goals' generalised force on joint j is -goal_gradient[j].
    const double force = -goal_gradient[j];
    if (force == 0.0) continue;
    const bool up = force > 0.0;
    LimitProximity proximity;
    proximity.push = std::abs(force);
    const double hard = up ? model.joints[j].upper : model.joints[j].lower;
    if (std::abs(hard) < kNoLimit) {
      proximity.distance = up ? hard - q[j] : q[j] - hard;
      proximity.margin = settings.hard_limit_margin;
    }
    for (const ir::Term& term : task.terms) {
      if (term.map.kind != ir::MapKind::kJoints ||
          term.potential.kind != ir::PotentialKind::kBarrier) {
        continue;
      }
      for (size_t a = 0; a < term.map.joints.size(); ++a) {
        if (term.map.joints[a] != j) continue;
        const double limit =
            up ? term.potential.upper[a] : term.potential.lower[a];
        if (!(std::abs(limit) < kNoLimit)) continue;
        const double distance = up ? limit - q[j] : q[j] - limit;
        if (distance - term.potential.margin <
            proximity.distance - proximity.margin) {
          proximity.distance = distance;
          proximity.margin = term.potential.margin;
        }
      }
    }
    const bool inside = proximity.distance < proximity.margin;
    if (inside &&
        proximity.push >= settings.limit_push_share * d.goal_gradient_norm &&
        proximity.push >= settings.balance * scale &&
        proximity.push > best_push) {
      best_push = proximity.push;
      d.joint = j;
      d.joint_name = model.joints[j].name;
      d.limit_distance = proximity.distance;
      d.goal_push = proximity.push;
    }
  }
  if (d.joint >= 0) {
    d.kind = StallClass::kJointLimit;
    d.reason = fmt::format(
        "joint '{}' is {:.3g} from its {} limit (inside the limit zone) while the goals push it further with {:.3g} ({:.0f}% of their pull {:.3g})",
        d.joint_name, d.limit_distance,
        goal_gradient[d.joint] < 0.0 ? "upper" : "lower", d.goal_push,
        100.0 * d.goal_push / std::max(d.goal_gradient_norm, 1e-300),
        d.goal_gradient_norm);
    return true;
  }
  return false;
}

}  // namespace

StallDiagnosis classify_stall(Law& law, const GoalMonitor& goals,
                              const Eigen::Ref<const Eigen::VectorXd>& q_in,
                              const StallClassifierSettings& settings) {
  const ArmModel& model = law.model();
  const ir::Task& task = law.task();
  const Eigen::VectorXd q = q_in;
  StallDiagnosis d;

  d.potential = law.evaluate(q);
  const Eigen::VectorXd total_gradient = law.gradient();
  d.total_gradient_norm = total_gradient.norm();

  const Eigen::VectorXd goal_gradient =
      measure_goal_pulls(model, task, goals, q, d);

  measure_curvature(law, q, settings, d);
  const double curvature_scale = std::max(std::abs(d.hessian_min_eigenvalue),
                                          std::abs(d.hessian_max_eigenvalue));

  // 1. Goal reached.
  if (goals.all_met()) {
    d.kind = StallClass::kGoalReached;
    d.reason = "every goal is within its tolerance";
    return d;
  }
  const double scale = std::max(d.pull_scale, 1e-12);

  // 2. Not at a critical point of phi: something outside the potential holds
  // it. A joint on its hard limit that phi drives further in is the plant's
  // stop doing so (a plant with hard stops), reported as a joint limit.
  if (d.total_gradient_norm > settings.balance * scale) {
    held_off_critical_point(model, task, q, total_gradient, goal_gradient,
                            scale, settings, d);
    return d;
  }

  // 3. A joint held at a limit against the goals' push.
  if (held_at_limit(model, task, q, goal_gradient, scale, settings, d))
    return d;

  // 4. An unstable critical point.
  if (d.hessian_min_eigenvalue <
      -settings.negative_curvature * curvature_scale) {
    d.kind = StallClass::kSaddle;
    d.reason = fmt::format(
        "grad phi ~ 0 ({:.3g}) and the Hessian of phi is not positive semidefinite (eigenvalues {:.3g} .. {:.3g}): an unstable critical point, a perturbation would leave it",
        d.total_gradient_norm, d.hessian_min_eigenvalue,
        d.hessian_max_eigenvalue);
    return d;
  }

  // 5. A goal whose pull vanishes in joint space.
  if (!d.goal.empty() && d.pull_ratio <= settings.singular_ratio) {
    d.kind = StallClass::kSingularity;
    d.reason = fmt::format(
        "goal '{}' pulls with ||f|| = {:.3g} in task space but ||J^T f|| is only {:.3g} of sigma_max ||f||: its Jacobian is singular along the pull (singular values {:.3g} .. {:.3g})",
        d.goal, d.task_gradient_norm, d.pull_ratio,
        d.jacobian_min_singular_value, d.jacobian_max_singular_value);
    return d;
  }

  // 6. The goals pull, other terms balance them, phi curves up.
  if (d.goal_gradient_norm > settings.balance * scale) {
    d.kind = StallClass::kLocalMinimum;
    d.reason = fmt::format(
        "the goals pull with {:.3g} but the other terms balance them (||grad phi|| = {:.3g}) and the Hessian of phi is positive semidefinite (eigenvalues {:.3g} .. {:.3g}): a spurious local minimum",
        d.goal_gradient_norm, d.total_gradient_norm, d.hessian_min_eigenvalue,
        d.hessian_max_eigenvalue);
    return d;
  }

  d.kind = StallClass::kUnclassified;
  d.reason = fmt::format(
      "no class fits: goal gradient {:.3g}, ||grad phi|| {:.3g}, Hessian eigenvalues {:.3g} .. {:.3g}",
      d.goal_gradient_norm, d.total_gradient_norm, d.hessian_min_eigenvalue,
      d.hessian_max_eigenvalue);
  return d;
}

}  // namespace natmo
