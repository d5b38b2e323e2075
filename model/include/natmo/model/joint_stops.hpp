// Hard mechanical stops at the joints' position limits, as unilateral
// constraints of the plant. A joint on a stop that the motion would carry
// past it gets a reaction r >= 0 that pushes it back (complementarity: r > 0
// only where the joint's motion into the stop is zero). The reaction acts
// through the mass matrix, v += M^-1 E r, so the other joints feel the stop as
// on the real arm: a held joint makes the rest pivot about it, it does not
// hand its momentum over to them.
//  - constrain_acceleration: the acceleration of a joint resting on a stop
//    (q at the limit, qd not away from it) that the free dynamics push
//    further in becomes 0; the others follow from the constrained dynamics
//    M qdd + C qd + g = tau + E r.
//  - clamp_and_impact: after an integration step, a joint past a limit is
//    put back on it, and an inelastic impact takes its velocity into the stop
//    away: the impulse that leaves the least kinetic energy with qd_j = 0 on
//    the held joints (kinetic energy is only removed).
// The held set is found by an active-set loop: hold the joints driven into
// their stop, release one whose reaction would pull, hold one that the others
// now drive in, repeat (at most a few rounds for a 7-dof arm). Everything is
// sized in the constructor; the calls do not allocate.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo {

class JointStops {
 public:
  explicit JointStops(const ArmModel& model);

  // Applies the stops to `qdd`, the free acceleration at (q, qd) on entry.
  // Returns whether any joint is held. Uses `data` for the mass matrix.
  bool constrain_acceleration(const ArmModel& model, ArmData& data,
                              const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd, Eigen::VectorXd& qdd);

  // Puts joints past a limit back on it and applies the impact to `qd`.
  // Returns whether any joint is on a stop.
  bool clamp_and_impact(const ArmModel& model, ArmData& data,
                        Eigen::VectorXd& q, Eigen::VectorXd& qd);

  // The held joints of the last call and their reactions (a generalised
  // force for an acceleration, an impulse for an impact), in that order.
  const std::vector<int>& held() const { return held_; }
  double reaction(int k) const { return reaction_[k]; }

 private:
  // -1 on a lower stop, +1 on an upper one, 0 off the stops; a joint counts
  // as on a stop when `rate` does not move it away.
  int side(const Eigen::VectorXd& q, const Eigen::VectorXd& rate, int j) const;
  // Finds the held set for the motion `v` (free on entry) and constrains it.
  bool project(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
               const Eigen::VectorXd& rate, Eigen::VectorXd& v);
  void solve_held(Eigen::VectorXd& v);

  std::vector<double> lower_, upper_;
  Eigen::LLT<Eigen::MatrixXd> mass_;
  Eigen::MatrixXd inverse_mass_, system_;
  Eigen::VectorXd reaction_, free_, zero_;
  std::vector<int> candidates_, held_;
  std::vector<int> sides_;
};

}  // namespace natmo
