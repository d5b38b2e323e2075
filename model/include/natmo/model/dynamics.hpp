// Rigid-body dynamics of the chain: M(q) qdd + C(q, qd) qd + g(q) = tau, with
// the joint armature on the diagonal of M. Free functions over ArmModel and a
// preallocated ArmData; sizes are checked on entry (std::invalid_argument),
// nothing allocates. Friction is not part of these: it belongs to the plant.
#pragma once

#include "natmo/model/arm_data.hpp"

namespace natmo {

// Inverse dynamics (recursive Newton-Euler): tau = M qdd + C qd + g.
const Eigen::VectorXd& rnea(const ArmModel& model, ArmData& data,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qd,
                            const Eigen::Ref<const Eigen::VectorXd>& qdd);

// Gravity torque g(q): the torque that holds the arm still.
const Eigen::VectorXd& gravity(const ArmModel& model, ArmData& data,
                               const Eigen::Ref<const Eigen::VectorXd>& q);

// Coriolis and centrifugal torque C(q, qd) qd.
const Eigen::VectorXd& coriolis(const ArmModel& model, ArmData& data,
                                const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd);

// Joint-space mass matrix (composite rigid-body algorithm), full symmetric,
// armature included.
const Eigen::MatrixXd& mass_matrix(const ArmModel& model, ArmData& data,
                                   const Eigen::Ref<const Eigen::VectorXd>& q);

// Forward dynamics: qdd = M^-1 (tau - C qd - g).
const Eigen::VectorXd& forward_dynamics(
    const ArmModel& model, ArmData& data,
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& tau);

// The two ways to compute forward dynamics; forward_dynamics() is ABA, the
// one measured faster on 6-7 dof arms (docs/benchmarks.md).
// ABA: articulated-body algorithm in base coordinates, O(n).
// CRBA: nonlinear_effects + mass_matrix + Cholesky, O(n^3); it also leaves
// data.nonlinear, data.mass_matrix and data.mass_cholesky filled. Both throw
// std::domain_error if a joint moves nothing with inertia (singular M).
const Eigen::VectorXd& forward_dynamics_aba(
    const ArmModel& model, ArmData& data,
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& tau);
const Eigen::VectorXd& forward_dynamics_crba(
    const ArmModel& model, ArmData& data,
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& tau);

// C(q, qd) qd + g(q) = rnea(q, qd, 0), into data.nonlinear.
const Eigen::VectorXd& nonlinear_effects(
    const ArmModel& model, ArmData& data,
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd);

// Kinetic energy 1/2 qd^T M qd and gravitational potential energy of the
// bodies (zero at the base origin), for the energy watch.
double kinetic_energy(const ArmModel& model, ArmData& data,
                      const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd);
double gravity_potential(const ArmModel& model, ArmData& data,
                         const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace natmo
