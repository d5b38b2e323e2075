#include "natmo/model/joint_stops.hpp"

#include <algorithm>
#include <cmath>

#include "natmo/model/dynamics.hpp"

namespace natmo {

JointStops::JointStops(const ArmModel& model) {
  // Computed once so that its status is set: a copy reads it.
  mass_.compute(Eigen::MatrixXd::Identity(model.dof(), model.dof()));
  const int n = model.dof();
  for (const Joint& joint : model.joints) {
    lower_.push_back(joint.lower);
    upper_.push_back(joint.upper);
  }
  inverse_mass_.setZero(n, n);
  system_.setZero(n, n);
  reaction_.setZero(n);
  free_.setZero(n);
  zero_.setZero(n);
  candidates_.reserve(n);
  held_.reserve(n);
  sides_.assign(n, 0);
}

int JointStops::side(const Eigen::VectorXd& q, const Eigen::VectorXd& rate,
                     int j) const {
  if (q[j] <= lower_[j] && rate[j] <= 0.0) return -1;
  if (q[j] >= upper_[j] && rate[j] >= 0.0) return 1;
  return 0;
}

void JointStops::solve_held(Eigen::VectorXd& v) {
  // (M^-1)_HH r = -v_free,H: M^-1 restricted to the held joints is positive
  // definite; Cholesky in place on the top-left block.
  const int k = static_cast<int>(held_.size());
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) {
      system_(a, b) = inverse_mass_(held_[a], held_[b]);
    }
    reaction_[a] = -free_[held_[a]];
  }
  for (int a = 0; a < k; ++a) {
    double d = system_(a, a);
    for (int c = 0; c < a; ++c) d -= system_(a, c) * system_(a, c);
    d = std::sqrt(std::max(d, 1e-300));
    system_(a, a) = d;
    for (int b = a + 1; b < k; ++b) {
      double e = system_(b, a);
      for (int c = 0; c < a; ++c) e -= system_(b, c) * system_(a, c);
      system_(b, a) = e / d;
    }
  }
  for (int a = 0; a < k; ++a) {
    double e = reaction_[a];
    for (int c = 0; c < a; ++c) e -= system_(a, c) * reaction_[c];
    reaction_[a] = e / system_(a, a);
  }
  for (int a = k - 1; a >= 0; --a) {
    double e = reaction_[a];
    for (int c = a + 1; c < k; ++c) e -= system_(c, a) * reaction_[c];
    reaction_[a] = e / system_(a, a);
  }
  v = free_;
  for (int a = 0; a < k; ++a) v += inverse_mass_.col(held_[a]) * reaction_[a];
  for (int a = 0; a < k; ++a) v[held_[a]] = 0.0;
}

bool JointStops::project(const ArmModel& model, ArmData& data,
                         const Eigen::VectorXd& q, const Eigen::VectorXd& rate,
                         Eigen::VectorXd& v) {
  held_.clear();
  candidates_.clear();
  const int n = static_cast<int>(lower_.size());
  for (int j = 0; j < n; ++j) {
    sides_[j] = side(q, rate, j);
    if (sides_[j] != 0) candidates_.push_back(j);
  }
  auto into_stop = [&](int j, double value) {
    return sides_[j] < 0 ? value < 0.0 : value > 0.0;
  };
  for (int j : candidates_) {
    if (into_stop(j, v[j])) held_.push_back(j);
  }
  if (held_.empty()) return false;

  mass_.compute(mass_matrix(model, data, q));
  inverse_mass_.setIdentity();
  mass_.solveInPlace(inverse_mass_);
  free_ = v;
  for (int round = 0; round < 2 * n + 2; ++round) {
    solve_held(v);
    // A stop can only push: release the joint whose reaction pulls most.
    int worst = -1;
    double worst_pull = 0.0;
    for (int a = 0; a < static_cast<int>(held_.size()); ++a) {
      const double pull = sides_[held_[a]] < 0 ? -reaction_[a] : reaction_[a];
      if (pull > worst_pull) {
        worst_pull = pull;
        worst = a;
      }
    }
    if (worst >= 0) {
      held_.erase(held_.begin() + worst);
      continue;
    }
    // A joint left free must not now be carried into its stop.
    int added = -1;
    for (int j : candidates_) {
      if (std::find(held_.begin(), held_.end(), j) == held_.end() &&
          into_stop(j, v[j])) {
        added = j;
        break;
      }
    }
    if (added < 0) break;
    held_.push_back(added);
  }
  return !held_.empty();
}

bool JointStops::constrain_acceleration(const ArmModel& model, ArmData& data,
                                        const Eigen::VectorXd& q,
                                        const Eigen::VectorXd& qd,
                                        Eigen::VectorXd& qdd) {
  return project(model, data, q, qd, qdd);
}

bool JointStops::clamp_and_impact(const ArmModel& model, ArmData& data,
                                  Eigen::VectorXd& q, Eigen::VectorXd& qd) {
  bool on_stop = false;
  for (int j = 0; j < static_cast<int>(lower_.size()); ++j) {
    if (q[j] <= lower_[j]) {
      q[j] = lower_[j];
      on_stop = true;
    } else if (q[j] >= upper_[j]) {
      q[j] = upper_[j];
      on_stop = true;
    }
  }
  held_.clear();
  if (!on_stop) return false;
  // The arriving velocity is the free motion: every joint on a limit is a
  // candidate whichever way it moves, so the side is asked at zero rate.
  project(model, data, q, zero_, qd);
  return true;
}

}  // namespace natmo
