// A rigid payload at the arm's tip: the simulated plant's (an unknown mass
// the law does not compensate) and the analysis's estimate of its effect.
#pragma once

#include <Eigen/Core>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo {

struct Payload {
  double mass = 0.0;                                  // kg; 0: no payload
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // in the tip frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM
};

// The model with `payload` rigidly added to the tip body. Throws ModelError
// for a mass that is not positive, a COM or inertia that is not finite, or a
// tip on the fixed base.
ArmModel with_payload(const ArmModel& model, const Payload& payload);

}  // namespace natmo

namespace natmo {

// A tip payload's gravity is linear in its inertial parameters
// theta = [m, m c_x, m c_y, m c_z] (c in the tip frame):
//   g_payload(q) = Y(q) theta,
//   Y[:, 0] = -Jv^T g0,  Y[:, 1 + k] = -Jw^T ((R e_k) x g0),
// with Jv, Jw the tip frame's Jacobian, R its rotation and g0 the model's
// gravity (the torque that holds the payload against gravity, as
// natmo::gravity gives the arm's own). The payload's inertia does not enter.
inline constexpr int kPayloadParameters = 4;
using PayloadParameters = Eigen::Matrix<double, kPayloadParameters, 1>;
PayloadParameters payload_parameters(const Payload& payload);

// Y(q) at the body poses of `data` (after forward_kinematics), into
// `regressor` (dof x 4); `jacobian` (6 x dof) is its workspace. Throws
// std::invalid_argument for wrong sizes or a tip on the fixed base. Does
// not allocate.
void payload_gravity_regressor(const ArmModel& model, const ArmData& data,
                               Eigen::Ref<Eigen::MatrixXd> jacobian,
                               Eigen::Ref<Eigen::MatrixXd> regressor);

// The Euclidean projection of theta onto the physical payloads of mass at
// most `mass_bound` with the centre within `com_bound` of the tip origin:
// 0 <= m <= mass_bound, |m c| <= com_bound m, a truncated cone (convex, so
// that a projected estimate is never farther from a payload inside it).
void project_onto_payloads(PayloadParameters& theta, double mass_bound,
                           double com_bound);

// The payload in the whole dynamics: W(q, qd, qdd) = d tau / d theta, how
// the inverse dynamics of the chain as `data` holds it change with a point
// payload theta at the tip, its second moment taken at the tip origin
// (exact for a payload centred there; W(q, 0, 0) = Y(q)). The dynamics are
// linear in a body's inertia, so the columns are differences of inverse
// dynamics: 1 kg at the tip origin, and 1 kg at +-s along each tip axis.
// `tip_inertial` is the tip body's inertial as `data` holds it; it is set
// back on return, and `torque` gets the inverse dynamics with it. Throws
// std::invalid_argument for wrong sizes or a tip on the fixed base. Does
// not allocate.
void payload_dynamics_regressor(const ArmModel& model, ArmData& data,
                                const Inertial& tip_inertial,
                                const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd,
                                const Eigen::Ref<const Eigen::VectorXd>& qdd,
                                Eigen::Ref<Eigen::VectorXd> torque,
                                Eigen::Ref<Eigen::MatrixXd> regressor);

}  // namespace natmo
