#include "natmo/runtime/kinematics.hpp"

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
  constexpr double kTwoOverPi = 0.6366197723675814;
  constexpr double kPiOver2Part1 = 1.5707963267341256;
  constexpr double kPiOver2Part2 = 6.077100506303966e-11;
  constexpr double kPiOver2Part3 = 2.0222662487959506e-21;
  constexpr double kRoundShift = 6755399441055744.0;  // 1.5 * 2^52
  const Double4 shifted = x * kTwoOverPi + kRoundShift;
  const Double4 k = shifted - kRoundShift;
  const Double4 r =
      ((x - k * kPiOver2Part1) - k * kPiOver2Part2) - k * kPiOver2Part3;
  const Double4 r2 = r * r;
  const Double4 sin_r =
      r + r * r2 *
              (-1.0 / 6 +
               r2 * (1.0 / 120 +
                     r2 * (-1.0 / 5040 +
                           r2 * (1.0 / 362880 +
                                 r2 * (-1.0 / 39916800 +
                                       r2 * (1.0 / 6227020800 +
                                             r2 * (-1.0 / 1307674368000)))))));
  const Double4 cos_r =
      1.0 +
      r2 *
          (-0.5 +
           r2 *
               (1.0 / 24 +
                r2 *
                    (-1.0 / 720 +
                     r2 * (1.0 / 40320 +
                           r2 * (-1.0 / 3628800 +
                                 r2 * (1.0 / 479001600 +
                                       r2 * (-1.0 / 87178291200 +
                                             r2 * (1.0 / 20922789888000))))))));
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
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d placed;  // parent rotation times placement rotation
  for (int i = 0; i < data.dof; ++i) {
    position += rotation * data.joint_translation[i];
    if (i == 0) {
      placed = data.joint_rotation[0];
    } else if (data.placement_is_permutation[i]) {
      const std::array<int, 3>& index = data.placement_index[i];
      const Eigen::Vector3d& sign = data.placement_sign[i];
      placed.col(0) = sign.x() * rotation.col(index[0]);
      placed.col(1) = sign.y() * rotation.col(index[1]);
      placed.col(2) = sign.z() * rotation.col(index[2]);
    } else {
      placed.noalias() = rotation * data.joint_rotation[i];
    }
    if (data.is_prismatic[i]) {
      position += placed.col(2) * q[i];
      rotation = placed;
    } else {
      const double c = data.cos_q[i], s = data.sin_q[i];
      rotation.col(0) = c * placed.col(0) + s * placed.col(1);
      rotation.col(1) = c * placed.col(1) - s * placed.col(0);
      rotation.col(2) = placed.col(2);
    }
    Eigen::Isometry3d& pose = data.body_pose[i];
    pose.linear() = rotation;
    pose.translation() = position;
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
