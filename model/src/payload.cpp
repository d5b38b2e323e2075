#include "natmo/model/payload.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "natmo/model/dynamics.hpp"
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

namespace {

void check_moving_tip(const ArmModel& model, const char* caller) {
  if (model.tip_frame < 0 ||
      model.tip_frame >= static_cast<int>(model.frames.size()) ||
      model.frames[model.tip_frame].body < 0) {
    throw std::invalid_argument(fmt::format(
        "{}: the tip of '{}' is on the fixed base", caller, model.name));
  }
}

}  // namespace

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
  check_moving_tip(model, "payload_gravity_regressor");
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

void project_onto_payloads(PayloadParameters& theta, double mass_bound,
                           double com_bound) {
  // By the cone's symmetry about the mass axis the projection keeps the
  // first moment's direction: a problem in (m, r = |m c|) over the triangle
  // r <= b m, m <= M, whose nearest point lies on its slanted side or on its
  // cap m = M.
  const double m = theta[0], b = com_bound, big = mass_bound;
  const double r = theta.tail<3>().norm();
  if (r <= b * m && m <= big) return;
  const double t = std::clamp((m + b * r) / (1.0 + b * b), 0.0, big);
  const double cap = std::clamp(r, 0.0, b * big);
  const double to_side = std::hypot(m - t, r - b * t);
  const double to_cap = std::hypot(m - big, r - cap);
  const double m_new = to_side <= to_cap ? t : big;
  const double r_new = to_side <= to_cap ? b * t : cap;
  theta[0] = m_new;
  if (r > 0.0) {
    theta.tail<3>() *= r_new / r;
  } else {
    theta.tail<3>().setZero();
  }
}

void payload_dynamics_regressor(const ArmModel& model, ArmData& data,
                                const Inertial& tip_inertial,
                                const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd,
                                const Eigen::Ref<const Eigen::VectorXd>& qdd,
                                Eigen::Ref<Eigen::VectorXd> torque,
                                Eigen::Ref<Eigen::MatrixXd> regressor) {
  const int n = model.dof();
  if (torque.size() != n || regressor.rows() != n ||
      regressor.cols() != kPayloadParameters) {
    throw std::invalid_argument(fmt::format(
        "payload_dynamics_regressor: the torque has {} values and the regressor is {}x{}, expected {} and {}x{}",
        torque.size(), regressor.rows(), regressor.cols(), n, n,
        kPayloadParameters));
  }
  check_moving_tip(model, "payload_dynamics_regressor");
  const Frame& tip = model.frames[model.tip_frame];
  // The inverse dynamics with `added` (tip frame) on the tip body.
  auto with_added = [&](const Inertial& added) -> const Eigen::VectorXd& {
    data.set_body_inertial(tip.body,
                           tip_inertial + added.transformed(tip.placement));
    return rnea(model, data, q, qd, qdd);
  };
  data.set_body_inertial(tip.body, tip_inertial);
  torque = rnea(model, data, q, qd, qdd);
  Inertial unit;
  unit.mass = 1.0;
  regressor.col(0) = with_added(unit) - torque;
  // A unit mass at +-s: the differences keep the first moment alone (the
  // second moment's terms in s^2 cancel).
  constexpr double s = 0.1;  // m
  for (int k = 0; k < 3; ++k) {
    unit.com.setZero();
    unit.com[k] = s;
    regressor.col(1 + k) = with_added(unit);
    unit.com[k] = -s;
    regressor.col(1 + k) -= with_added(unit);
    regressor.col(1 + k) /= 2.0 * s;
  }
  data.set_body_inertial(tip.body, tip_inertial);
}

}  // namespace natmo
