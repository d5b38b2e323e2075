#include "natmo/model/payload.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "natmo/model/kinematics.hpp"

namespace natmo {

ArmModel with_payload(const ArmModel& model, const Payload& payload) {
  ArmModel plant = model;
  if (payload.mass == 0.0) return plant;
  if (!(payload.mass > 0.0) || !payload.com.allFinite() ||
      !payload.inertia.allFinite()) {
    throw ModelError(fmt::format(
        "payload: mass {} kg must be positive and its COM and inertia finite",
        payload.mass));
  }
  if (model.tip_frame < 0 ||
      model.tip_frame >= static_cast<int>(model.frames.size()) ||
      model.frames[model.tip_frame].body < 0) {
    throw ModelError(fmt::format(
        "payload: the tip of '{}' is on the fixed base, so a payload there cannot move; choose a tip on a moving link",
        model.name));
  }
  const Frame& tip = model.frames[model.tip_frame];
  Inertial added;
  added.mass = payload.mass;
  added.com = payload.com;
  added.inertia = payload.inertia;
  Joint& joint = plant.joints[tip.body];
  joint.inertial = joint.inertial + added.transformed(tip.placement);
  return plant;
}

}  // namespace natmo

namespace natmo {

PayloadParameters payload_parameters(const Payload& payload) {
  PayloadParameters theta;
  theta[0] = payload.mass;
  theta.tail<3>() = payload.mass * payload.com;
  return theta;
}

void payload_gravity_regressor(const ArmModel& model, const ArmData& data,
                               Eigen::Ref<Eigen::MatrixXd> jacobian,
                               Eigen::Ref<Eigen::MatrixXd> regressor) {
  const int n = model.dof();
  if (jacobian.rows() != 6 || jacobian.cols() != n || regressor.rows() != n ||
      regressor.cols() != kPayloadParameters) {
    throw std::invalid_argument(fmt::format(
        "payload_gravity_regressor: the Jacobian is {}x{} and the regressor {}x{}, expected 6x{} and {}x{}",
        jacobian.rows(), jacobian.cols(), regressor.rows(), regressor.cols(), n,
        n, kPayloadParameters));
  }
  if (model.tip_frame < 0 ||
      model.tip_frame >= static_cast<int>(model.frames.size()) ||
      model.frames[model.tip_frame].body < 0) {
    throw std::invalid_argument(fmt::format(
        "payload_gravity_regressor: the tip of '{}' is on the fixed base",
        model.name));
  }
  frame_jacobian(model, data, model.tip_frame, jacobian);
  const Eigen::Matrix3d rotation =
      frame_pose(model, data, model.tip_frame).linear();
  const Eigen::Vector3d& g0 = model.gravity;
  regressor.col(0).noalias() = -jacobian.topRows<3>().transpose() * g0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d moment = rotation.col(k).cross(g0);
    regressor.col(1 + k).noalias() =
        -jacobian.bottomRows<3>().transpose() * moment;
  }
}

}  // namespace natmo
