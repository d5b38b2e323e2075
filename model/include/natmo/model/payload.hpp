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

}  // namespace natmo
