// ArmData: the preallocated workspace of the kinematics and dynamics
// algorithms for one ArmModel. Constructing it allocates; the algorithms that
// write into it never do.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <vector>

#include "natmo/model/arm_model.hpp"

namespace natmo {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// Rigid-body inertia in compact form, about the origin of the frame it is
// expressed in: 10 numbers instead of a 6 x 6 matrix.
struct BodyInertia {
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();  // mass * com
  Eigen::Matrix3d rotational = Eigen::Matrix3d::Zero();    // about the origin
};

struct ArmData {
  // Throws std::invalid_argument if the model is not a serial chain
  // (joints[i].parent != i - 1).
  explicit ArmData(const ArmModel& model);
  // Replaces the constants of body `body` taken from its inertial (a payload
  // whose estimate changes: the data is the model's with that inertial).
  // Throws std::out_of_range for a body outside the chain. Allocates
  // nothing.
  void set_body_inertial(int body, const Inertial& inertial);

  int dof = 0;

  // --- Constants taken from the model once (read-only for the algorithms).
  std::vector<Eigen::Matrix3d> joint_rotation;     // placement, rotation
  std::vector<Eigen::Vector3d> joint_translation;  // placement, translation
  std::vector<BodyInertia> body_inertia;           // in the body frame
  std::vector<Eigen::Vector3d> body_com;           // in the body frame
  std::vector<Eigen::Matrix3d> body_com_inertia;   // about the com
  std::vector<unsigned char> is_prismatic;         // 1: prismatic joint
  // Most arms place their joints at multiples of 90 degrees (DH alpha of
  // 0 or +-90 deg, URDF rpy of +-pi/2): the placement rotation is then a
  // signed permutation, column j = sign[j] * e_index[j], and forward
  // kinematics forms parent_R * P as a column shuffle. Entries within 1e-12
  // of 0 or +-1 count and are snapped to exact values in joint_rotation.
  std::vector<unsigned char> placement_is_permutation;
  std::vector<std::array<int, 3>> placement_index;
  std::vector<Eigen::Vector3d> placement_sign;
  Eigen::VectorXd armature;

  // --- Kinematic state.
  // cos/sin of each revolute joint angle, shared by the passes of one call.
  Eigen::VectorXd cos_q, sin_q;
  // Pose of each body (joint) frame in the base frame. Filled by
  // forward_kinematics(), and as a side effect by forward_dynamics(),
  // forward_dynamics_aba() and gravity_potential() (for their q).
  std::vector<Eigen::Isometry3d> body_pose;
  // Parent-to-body transform at the current q: parent_R_body and the body
  // origin in the parent frame. Filled by rnea(), gravity(), coriolis(),
  // nonlinear_effects(), mass_matrix(), kinetic_energy().
  std::vector<Eigen::Matrix3d> local_rotation;
  std::vector<Eigen::Vector3d> local_translation;

  // --- Spatial workspace, [linear; angular]. RNEA and CRBA work in body
  // coordinates; ABA in base coordinates about the base origin.
  std::vector<Vector6d> velocity, acceleration, force;
  std::vector<BodyInertia> composite_inertia;  // CRBA, body frames
  // ABA's per-body records (base frame): rigid inertia, bias force, motion
  // axis, bias acceleration, U_i, u_i and 1 / D_i as four-double groups;
  // 32-byte aligned inside the vector by dynamics.cpp. Opaque to callers.
  std::vector<double> aba_records;

  // --- Outputs.
  Eigen::VectorXd tau;            // rnea() output
  Eigen::VectorXd gravity;        // gravity() output
  Eigen::VectorXd coriolis;       // coriolis() output: C(q, qd) qd
  Eigen::VectorXd nonlinear;      // C(q, qd) qd + g(q)
  Eigen::MatrixXd mass_matrix;    // mass_matrix() output, armature included
  Eigen::MatrixXd mass_cholesky;  // lower Cholesky factor of mass_matrix
  Eigen::VectorXd qdd;            // forward_dynamics() output
  Matrix6Xd jacobian;       // frame_jacobian() scratch for callers, 6 x dof
  Eigen::VectorXd scratch;  // dof-sized scratch for callers
};

namespace detail {

// ArmData::aba_records: 16 four-double groups per body, plus room to align
// the first group at 32 bytes.
constexpr std::size_t kAbaRecordDoubles = 64;
inline std::size_t aba_records_size(std::size_t bodies) {
  return bodies * kAbaRecordDoubles + 4;
}

// Throws std::invalid_argument naming `function` and `argument` when a vector
// argument does not have dof entries or data belongs to another model.
void check_model(const ArmModel& model, const ArmData& data,
                 const char* function);
void check_size(const ArmData& data, Eigen::Index size, const char* function,
                const char* argument);

inline constexpr double kSinCosRoundShift = 6755399441055744.0;  // 1.5 * 2^52

// The argument reduction and the polynomials of fast_sincos, for a double or
// a vector of four (GCC/Clang vector extensions, kinematics.cpp), so that both
// compute the same values. x is reduced to r = x - k pi/2, k the nearest
// integer to x 2/pi, by a three-part pi/2 (exact products for the joint
// angles that occur); sin r and cos r are the Taylor series to r^15 / r^16,
// below half an ulp for |r| <= pi/4. Returns x 2/pi + 1.5 * 2^52, which holds
// k in its low mantissa bits (k itself is that minus 1.5 * 2^52).
template <typename T>
inline T sincos_reduced(T x, T& sin_r, T& cos_r) {
  constexpr double kTwoOverPi = 0.6366197723675814;
  constexpr double kPiOver2Part1 = 1.5707963267341256;
  constexpr double kPiOver2Part2 = 6.077100506303966e-11;
  constexpr double kPiOver2Part3 = 2.0222662487959506e-21;
  const T shifted = x * kTwoOverPi + kSinCosRoundShift;
  const T k = shifted - kSinCosRoundShift;
  const T r = ((x - k * kPiOver2Part1) - k * kPiOver2Part2) - k * kPiOver2Part3;
  const T r2 = r * r;
  // sin r = r (1 - r^2/3! + r^4/5! - ...), cos r = 1 - r^2/2! + r^4/4! - ...
  sin_r =
      r + r * r2 *
              (-1.0 / 6 +
               r2 * (1.0 / 120 +
                     r2 * (-1.0 / 5040 +
                           r2 * (1.0 / 362880 +
                                 r2 * (-1.0 / 39916800 +
                                       r2 * (1.0 / 6227020800 +
                                             r2 * (-1.0 / 1307674368000)))))));
  cos_r =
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
  return shifted;
}

// sin and cos of x, within about 1 ulp of std::sin/std::cos, several times
// faster than the two libm calls (the trig was half the cost of FK), with
// sincos_reduced. Huge or non-finite x go to libm.
inline void fast_sincos(double x, double& sine, double& cosine) {
  if (!(std::abs(x) < 1e5)) {
    sine = std::sin(x);
    cosine = std::cos(x);
    return;
  }
  double sin_r, cos_r;
  const double k = sincos_reduced(x, sin_r, cos_r) - kSinCosRoundShift;
  // Quadrant k mod 4 without branches: odd swaps sin and cos, and the signs
  // follow bit 1 of k (sine) and of k + 1 (cosine).
  const long long quadrant = static_cast<long long>(k);
  const bool odd = (quadrant & 1) != 0;
  const double sine_abs = odd ? cos_r : sin_r;
  const double cosine_abs = odd ? sin_r : cos_r;
  sine = static_cast<double>(1 - (quadrant & 2)) * sine_abs;
  cosine = static_cast<double>(1 - ((quadrant + 1) & 2)) * cosine_abs;
}

// Fills data.cos_q / data.sin_q (used by the revolute joints): fast_sincos
// four joints at a time in vector registers (kinematics.cpp), the same
// operations in the same order, so the values are those of fast_sincos.
void update_joint_trig(ArmData& data,
                       const Eigen::Ref<const Eigen::VectorXd>& q);

// parent_R_body and the body origin in the parent frame for joint i, using
// the trig values of update_joint_trig. placement * Rz(q) only mixes the first
// two columns of the placement rotation; Tz(q) only moves the origin.
inline void joint_transform(const ArmData& data, int i, double qi,
                            Eigen::Matrix3d& rotation,
                            Eigen::Vector3d& translation) {
  const Eigen::Matrix3d& placement = data.joint_rotation[i];
  if (data.is_prismatic[i]) {
    rotation = placement;
    translation = data.joint_translation[i] + placement.col(2) * qi;
  } else {
    const double c = data.cos_q[i], s = data.sin_q[i];
    rotation.col(0) = c * placement.col(0) + s * placement.col(1);
    rotation.col(1) = c * placement.col(1) - s * placement.col(0);
    rotation.col(2) = placement.col(2);
    translation = data.joint_translation[i];
  }
}

// World poses into data.body_pose from the trig values; no size checks.
void forward_kinematics_from_trig(ArmData& data,
                                  const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace detail

}  // namespace natmo
