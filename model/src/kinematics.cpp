#include "natmo/model/kinematics.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "vec4.hpp"

namespace natmo {

namespace detail {

namespace {

// fast_sincos on four lanes. The quadrant comes from the low mantissa bits of
// x * 2/pi + 1.5 * 2^52 (an integer there), the signs by flipping sign bits:
// the same values as the scalar code's multiplication by +-1.
inline void sincos4(Double4 x, Double4& sine, Double4& cosine) {
  Double4 sin_r, cos_r;
  const Double4 shifted = sincos_reduced(x, sin_r, cos_r);
  Int4 quadrant;
  std::memcpy(&quadrant, &shifted, sizeof quadrant);
  const Int4 odd = (quadrant & 1) != 0;  // all ones where odd
  Int4 sin_bits, cos_bits, sin_r_bits, cos_r_bits;
  std::memcpy(&sin_r_bits, &sin_r, sizeof sin_r_bits);
  std::memcpy(&cos_r_bits, &cos_r, sizeof cos_r_bits);
  sin_bits = (cos_r_bits & odd) | (sin_r_bits & ~odd);
  cos_bits = (sin_r_bits & odd) | (cos_r_bits & ~odd);
  sin_bits ^= (quadrant & 2) << 62;
  cos_bits ^= ((quadrant + 1) & 2) << 62;
  std::memcpy(&sine, &sin_bits, sizeof sine);
  std::memcpy(&cosine, &cos_bits, sizeof cosine);
}

}  // namespace

void update_joint_trig(ArmData& data,
                       const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int n = data.dof;
  double* sine = data.sin_q.data();
  double* cosine = data.cos_q.data();
  for (int i = 0; i < n; i += 4) {
    const int lanes = n - i < 4 ? n - i : 4;
    Double4 x = {0.0, 0.0, 0.0, 0.0};
    if (lanes == 4) {
      std::memcpy(&x, q.data() + i, sizeof x);
    } else {
      for (int l = 0; l < lanes; ++l) x[l] = q[i + l];
    }
    Double4 s, c;
    sincos4(x, s, c);
    const Double4 magnitude = x < 0.0 ? -x : x;
    const Int4 in_range = magnitude < 1e5;
    if (lanes == 4 && in_range[0] & in_range[1] & in_range[2] & in_range[3]) {
      std::memcpy(sine + i, &s, sizeof s);
      std::memcpy(cosine + i, &c, sizeof c);
      continue;
    }
    for (int l = 0; l < lanes; ++l) {
      if (std::abs(x[l]) < 1e5) {
        sine[i + l] = s[l];
        cosine[i + l] = c[l];
      } else {  // huge or not finite: libm
        fast_sincos(x[l], sine[i + l], cosine[i + l]);
      }
    }
  }
}

void forward_kinematics_from_trig(ArmData& data,
                                  const Eigen::Ref<const Eigen::VectorXd>& q) {
  // The rotation's columns and the position as four-lane vectors, which are
  // the columns of body_pose's 4x4 matrix (lane 3: 0 for the rotation, 1 for
  // the position, as in the identity it was built from).
  Double4 r0 = {1.0, 0.0, 0.0, 0.0}, r1 = {0.0, 1.0, 0.0, 0.0},
          r2 = {0.0, 0.0, 1.0, 0.0}, position = {0.0, 0.0, 0.0, 1.0};
  const double* parent = nullptr;  // the parent's pose matrix, column-major
  for (int i = 0; i < data.dof; ++i) {
    const double* t = data.joint_translation[i].data();
    position += r0 * t[0] + r1 * t[1] + r2 * t[2];
    const double* placement = data.joint_rotation[i].data();
    Double4 p0, p1, p2;  // parent rotation times placement rotation
    if (i == 0) {
      load_columns(placement, p0, p1, p2);
    } else if (data.placement_is_permutation[i]) {
      const std::array<int, 3>& index = data.placement_index[i];
      const Eigen::Vector3d& sign = data.placement_sign[i];
      p0 = load4(parent + 4 * index[0]) * sign.x();
      p1 = load4(parent + 4 * index[1]) * sign.y();
      p2 = load4(parent + 4 * index[2]) * sign.z();
    } else {
      p0 = r0 * placement[0] + r1 * placement[1] + r2 * placement[2];
      p1 = r0 * placement[3] + r1 * placement[4] + r2 * placement[5];
      p2 = r0 * placement[6] + r1 * placement[7] + r2 * placement[8];
    }
    if (data.is_prismatic[i]) {
      position += p2 * q[i];
      r0 = p0;
      r1 = p1;
    } else {
      const double c = data.cos_q[i], s = data.sin_q[i];
      r0 = c * p0 + s * p1;
      r1 = c * p1 - s * p0;
    }
    r2 = p2;
    double* pose = data.body_pose[i].matrix().data();
    store4(pose, r0);
    store4(pose + 4, r1);
    store4(pose + 8, r2);
    store4(pose + 12, position);
    parent = pose;
  }
}

}  // namespace detail

namespace {

void check_frame(const ArmModel& model, int frame, const char* function) {
  if (frame < 0 || frame >= static_cast<int>(model.frames.size())) {
    throw std::invalid_argument(
        std::string(function) + ": frame index " + std::to_string(frame) +
        " is out of range; model '" + model.name + "' has " +
        std::to_string(model.frames.size()) +
        " frames (look the index up with ArmModel::find_frame)");
  }
}

void check_jacobian(const ArmData& data, Eigen::Index rows, Eigen::Index cols,
                    Eigen::Index expected_rows, const char* function) {
  if (rows != expected_rows || cols != data.dof) {
    throw std::invalid_argument(
        std::string(function) + ": the jacobian is " + std::to_string(rows) +
        " x " + std::to_string(cols) + ", expected " +
        std::to_string(expected_rows) + " x " + std::to_string(data.dof) +
        "; size it before the call so that nothing allocates");
  }
}

// Linear (and optionally angular) velocity columns of a point given in the
// base frame, moved by bodies 0..body.
template <bool kAngular>
void fill_point_columns(const ArmData& data, int body,
                        const Eigen::Vector3d& point,
                        Eigen::Ref<Eigen::MatrixXd>& jacobian) {
  for (int j = 0; j <= body; ++j) {
    const Eigen::Isometry3d& pose = data.body_pose[j];
    const auto axis = pose.linear().col(2);
    if (data.is_prismatic[j]) {
      jacobian.col(j).head<3>() = axis;
      if constexpr (kAngular) jacobian.col(j).tail<3>().setZero();
    } else {
      jacobian.col(j).head<3>() = axis.cross(point - pose.translation());
      if constexpr (kAngular) jacobian.col(j).tail<3>() = axis;
    }
  }
  for (int j = body + 1; j < data.dof; ++j) jacobian.col(j).setZero();
}

}  // namespace

void forward_kinematics(const ArmModel& model, ArmData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q) {
  detail::check_model(model, data, "forward_kinematics");
  detail::check_size(data, q.size(), "forward_kinematics", "q");
  detail::update_joint_trig(data, q);
  detail::forward_kinematics_from_trig(data, q);
}

Eigen::Isometry3d frame_pose(const ArmModel& model, const ArmData& data,
                             int frame) {
  detail::check_model(model, data, "frame_pose");
  check_frame(model, frame, "frame_pose");
  const Frame& f = model.frames[frame];
  if (f.body < 0) return f.placement;
  return data.body_pose[f.body] * f.placement;
}

void frame_jacobian(const ArmModel& model, const ArmData& data, int frame,
                    Eigen::Ref<Eigen::MatrixXd> jacobian) {
  detail::check_model(model, data, "frame_jacobian");
  check_frame(model, frame, "frame_jacobian");
  check_jacobian(data, jacobian.rows(), jacobian.cols(), 6, "frame_jacobian");
  const Frame& f = model.frames[frame];
  if (f.body < 0) {
    jacobian.setZero();
    return;
  }
  const Eigen::Isometry3d& pose = data.body_pose[f.body];
  const Eigen::Vector3d origin =
      pose.linear() * f.placement.translation() + pose.translation();
  fill_point_columns<true>(data, f.body, origin, jacobian);
}

void point_jacobian(const ArmModel& model, const ArmData& data, int body,
                    const Eigen::Vector3d& point_in_body,
                    Eigen::Ref<Eigen::MatrixXd> jacobian) {
  detail::check_model(model, data, "point_jacobian");
  if (body < -1 || body >= data.dof) {
    throw std::invalid_argument(
        "point_jacobian: body index " + std::to_string(body) +
        " is out of range; use -1 for the base or 0.." +
        std::to_string(data.dof - 1) + " for the moving bodies");
  }
  check_jacobian(data, jacobian.rows(), jacobian.cols(), 3, "point_jacobian");
  if (body < 0) {
    jacobian.setZero();
    return;
  }
  const Eigen::Isometry3d& pose = data.body_pose[body];
  const Eigen::Vector3d point =
      pose.linear() * point_in_body + pose.translation();
  fill_point_columns<false>(data, body, point, jacobian);
}

}  // namespace natmo
