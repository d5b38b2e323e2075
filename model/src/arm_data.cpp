#include "natmo/model/arm_data.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace natmo {

namespace {

// [v]x, so that skew(v) * w == v.cross(w).
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// Whether `rotation` is a signed permutation (up to 1e-12); if so it is
// snapped to exact 0/+-1 entries so that the fast and the general products
// agree.
void detect_signed_permutation(Eigen::Matrix3d& rotation,
                               unsigned char& is_permutation,
                               std::array<int, 3>& index,
                               Eigen::Vector3d& sign) {
  constexpr double kTolerance = 1e-12;
  is_permutation = 0;
  std::array<bool, 3> row_used{false, false, false};
  for (int col = 0; col < 3; ++col) {
    int found = -1;
    for (int row = 0; row < 3; ++row) {
      const double value = rotation(row, col);
      if (std::abs(std::abs(value) - 1.0) < kTolerance) {
        if (found >= 0) return;
        found = row;
      } else if (std::abs(value) > kTolerance) {
        return;
      }
    }
    if (found < 0 || row_used[found]) return;
    row_used[found] = true;
    index[col] = found;
    sign[col] = rotation(found, col) > 0.0 ? 1.0 : -1.0;
  }
  rotation.setZero();
  for (int col = 0; col < 3; ++col) rotation(index[col], col) = sign[col];
  is_permutation = 1;
}

}  // namespace

ArmData::ArmData(const ArmModel& model) : dof(model.dof()) {
  const auto n = static_cast<std::size_t>(dof);
  for (int i = 0; i < dof; ++i) {
    if (model.joints[i].parent != i - 1) {
      throw std::invalid_argument(
          "ArmData: model '" + model.name + "' is not a serial chain: joint '" +
          model.joints[i].name + "' (index " + std::to_string(i) +
          ") has parent " + std::to_string(model.joints[i].parent) +
          ", expected " + std::to_string(i - 1) +
          "; build the model with ArmModelBuilder");
    }
  }

  joint_rotation.resize(n);
  joint_translation.resize(n);
  body_inertia.resize(n);
  body_com.resize(n);
  body_com_inertia.resize(n);
  is_prismatic.resize(n);
  placement_is_permutation.resize(n);
  placement_index.resize(n);
  placement_sign.resize(n);
  armature.resize(dof);
  for (int i = 0; i < dof; ++i) {
    const Joint& joint = model.joints[i];
    joint_rotation[i] = joint.placement.linear();
    joint_translation[i] = joint.placement.translation();
    is_prismatic[i] = joint.type == JointType::kPrismatic ? 1 : 0;
    armature[i] = joint.armature;
    detect_signed_permutation(joint_rotation[i], placement_is_permutation[i],
                              placement_index[i], placement_sign[i]);
    set_body_inertial(i, joint.inertial);
  }

  cos_q = Eigen::VectorXd::Ones(dof);
  sin_q = Eigen::VectorXd::Zero(dof);
  body_pose.assign(n, Eigen::Isometry3d::Identity());
  local_rotation.assign(n, Eigen::Matrix3d::Identity());
  local_translation.assign(n, Eigen::Vector3d::Zero());

  velocity.assign(n, Vector6d::Zero());
  acceleration.assign(n, Vector6d::Zero());
  force.assign(n, Vector6d::Zero());
  composite_inertia.assign(n, BodyInertia{});
  aba_records.assign(detail::aba_records_size(n), 0.0);

  tau = Eigen::VectorXd::Zero(dof);
  gravity = Eigen::VectorXd::Zero(dof);
  coriolis = Eigen::VectorXd::Zero(dof);
  nonlinear = Eigen::VectorXd::Zero(dof);
  mass_matrix = Eigen::MatrixXd::Zero(dof, dof);
  mass_cholesky = Eigen::MatrixXd::Zero(dof, dof);
  qdd = Eigen::VectorXd::Zero(dof);
  jacobian = Matrix6Xd::Zero(6, dof);
  scratch = Eigen::VectorXd::Zero(dof);
}

namespace detail {

void check_model(const ArmModel& model, const ArmData& data,
                 const char* function) {
  if (model.dof() != data.dof ||
      static_cast<int>(data.body_inertia.size()) != data.dof) {
    throw std::invalid_argument(
        std::string(function) + ": ArmData was built for a " +
        std::to_string(data.dof) + "-dof model but model '" + model.name +
        "' has " + std::to_string(model.dof()) +
        " joints; construct ArmData from this model");
  }
}

void check_size(const ArmData& data, Eigen::Index size, const char* function,
                const char* argument) {
  if (size != data.dof) {
    throw std::invalid_argument(
        std::string(function) + ": '" + argument + "' has " +
        std::to_string(size) + " entries, the model has " +
        std::to_string(data.dof) + " joints; pass one value per joint");
  }
}

}  // namespace detail

void ArmData::set_body_inertial(int body, const Inertial& inertial) {
  if (body < 0 || body >= dof)
    throw std::out_of_range(fmt::format(
        "ArmData::set_body_inertial: body {} outside the chain of {}", body,
        dof));
  // Inertia about the body origin: I_o = I_c - m [c]x^2 (parallel axes).
  const Eigen::Matrix3d c_cross = skew(inertial.com);
  BodyInertia& b = body_inertia[body];
  b.mass = inertial.mass;
  b.first_moment = inertial.mass * inertial.com;
  b.rotational = inertial.inertia - inertial.mass * c_cross * c_cross;
  b.rotational = 0.5 * (b.rotational + b.rotational.transpose());
  body_com[body] = inertial.com;
  body_com_inertia[body] =
      0.5 * (inertial.inertia + inertial.inertia.transpose());
}

}  // namespace natmo
