// Following a replanned path with a moving attractor (path_following.hpp).
#include "natmo/runtime/path_following.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/runtime/potentials.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {
namespace {

TimedPath time_path(const ArmModel& model,
                    const std::vector<Eigen::VectorXd>& path,
                    const PathFollowOptions& options) {
  if (path.empty()) {
    throw SimulationError("replan: a plan needs at least one configuration");
  }
  Eigen::VectorXd velocity, acceleration;
  motion_limits(model, path.front(), options.limit_fraction, velocity,
                acceleration);
  PathTimingOptions timing;
  timing.max_deviation = options.max_deviation;
  timing.corner_deviations = options.corner_deviations;
  return TimedPath(path, velocity, acceleration, timing);
}

}  // namespace

ir::Task attractor_task(const ir::Task& task, const Eigen::VectorXd& target,
                        const Eigen::MatrixXd& stiffness,
                        const Eigen::MatrixXd& damping,
                        std::vector<int>* term_of, double guard) {
  ir::Task copy = task;
  copy.terms.clear();
  copy.damping = damping;
  copy.speed_profile = {};  // its goal is replaced
  if (term_of) term_of->clear();
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    if (is_goal_term(task.terms[t])) continue;
    copy.terms.push_back(task.terms[t]);
    ir::Potential& potential = copy.terms.back().potential;
    if (guard > 0.0 && potential.kind == ir::PotentialKind::kFiras &&
        potential.rho0 > guard) {
      // The barrier keeps its shape: with the full eta a narrow one would
      // be far stiffer and kick an arm that grazes the margin at speed.
      potential.eta = narrowed_firas_eta(potential.eta, potential.rho0, guard);
      potential.rho0 = guard;
    }
    if (term_of) term_of->push_back(t);
  }
  ir::Term goal;
  goal.name = "attractor";
  goal.statement = "replan";
  goal.map.kind = ir::MapKind::kJoints;
  for (int j = 0; j < target.size(); ++j) goal.map.joints.push_back(j);
  goal.potential.kind = ir::PotentialKind::kQuadratic;
  goal.potential.target = target;
  goal.potential.stiffness = stiffness;
  goal.loc = task.replan.loc;
  copy.terms.push_back(std::move(goal));
  if (term_of) term_of->push_back(-1);
  return copy;
}

PathFollower::PathFollower(const ArmModel& model, const ir::Task& task,
                           const std::vector<Eigen::VectorXd>& path, int plan,
                           const PathFollowOptions& options, double t_start,
                           double period, double guard)
    : model_(model),
      options_(options),
      timing_(time_path(model, path, options)),
      state_(timing_.make_state()),
      data_(model),
      start_(path.front()),
      end_(path.back()),
      mode_(fmt::format("plan {}", plan)),
      period_(period),
      last_t_(t_start) {
  const int n = model.dof();
  // The whole mass matrix, not its diagonal: M^-1 K = w^2 I and M^-1 D =
  // 2 w I, so that a correction on one joint does not accelerate the others
  // through the inertial coupling.
  const Eigen::MatrixXd mass = mass_matrix(model, data_, start_);
  const double w = options.tracking_frequency;
  const Eigen::MatrixXd stiffness = (w * w) * mass;
  const Eigen::MatrixXd damping = (2.0 * w) * mass;
  task_ = std::make_unique<ir::Task>(
      attractor_task(task, start_, stiffness, damping, &term_of_, guard));
  law_ = std::make_unique<Law>(model, *task_);
  law_->set_tracking_frequency(w);
  feedforward_ = Eigen::VectorXd::Zero(n);
  reference_velocity_ = Eigen::VectorXd::Zero(n);
  reference_acceleration_ = Eigen::VectorXd::Zero(n);
  stall_reason_.reserve(160);
  timing_.sample(0.0, state_);
  law_->set_reference(state_.q, reference_velocity_, feedforward_);
}

void PathFollower::cap_influence(double fraction) {
  law_->cap_influence_at(end_, fraction);
  law_->cap_influence_at(start_, fraction);
}

PathFollower::Step PathFollower::update(
    double t, const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const double dt = std::max(0.0, t - last_t_);
  last_t_ = t;
  const double duration = timing_.duration();
  const double lag = (q - state_.q).norm();
  const double span = std::max(1e-9, options_.lag_stop - options_.lag_slow);
  const double rate = std::clamp((options_.lag_stop - lag) / span, 0.0, 1.0);
  if (clock_ < duration) {
    held_ = rate < 0.5 ? held_ + dt : 0.0;
    if (held_ > options_.hold_timeout) {
      stall_reason_ = fmt::format(
          "held {:.3g} rad off its path at {:.2f} of {:.2f} s for {} s", lag,
          clock_, duration, options_.hold_timeout);
      return Step::kStalled;
    }
    clock_ = std::min(duration, clock_ + rate * dt);
  } else {
    if (ended_at_ < 0.0) ended_at_ = t;
    if ((q - end_).norm() < options_.final_distance &&
        qd.norm() < options_.final_speed) {
      return Step::kArrived;
    }
    if (t - ended_at_ > options_.settle_timeout) {
      stall_reason_ =
          fmt::format("{:.3g} rad from its end {} s after the path ended",
                      (q - end_).norm(), options_.settle_timeout);
      return Step::kStalled;
    }
  }
  // The reference for the next control sample.
  const double next = std::min(duration, clock_ + rate * period_);
  timing_.sample(next, state_);
  const double moving = next < duration ? rate : 0.0;
  reference_velocity_ = moving * state_.qd;
  reference_acceleration_ = (moving * moving) * state_.qdd;
  // M(q) rdd + C(q, qd) qd + g(q), the inverse dynamics of the reference:
  // without g when the law adds it itself (a task that compensates
  // gravity). The tracking needs it either way.
  feedforward_ = rnea(model_, data_, q, qd, reference_acceleration_);
  if (task_->gravity == ir::GravityMode::kCompensate)
    feedforward_ -= gravity(model_, data_, q);
  law_->set_reference(state_.q, reference_velocity_, feedforward_);
  return Step::kFollowing;
}

}  // namespace natmo
