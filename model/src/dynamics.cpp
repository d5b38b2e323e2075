// Rigid-body dynamics of a serial chain whose joints move about/along +z of
// their joint frames, so the motion subspace of joint i is a unit vector in
// body coordinates and S^T f is one element of f. RNEA, gravity and CRBA run
// in body coordinates (inertias stay constant there, composite inertias move
// in compact form); ABA runs in base coordinates about the base origin, where
// articulated inertias add up without 6x6 transforms.
#include "natmo/model/dynamics.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "natmo/model/kinematics.hpp"
#include "vec4.hpp"

namespace natmo {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using ConstVectorRef = Eigen::Ref<const Eigen::VectorXd>;

// Body i's rotation parent_R_body (columns r0, r1, r2, lane 3 zero) and
// origin, as joint_transform() gives them, also stored in local_rotation
// and local_translation.
struct LocalTransform {
  detail::Double4 r0, r1, r2, origin;
};
inline LocalTransform local_transform(ArmData& data, int i, double qi) {
  using detail::load3;
  const double* placement = data.joint_rotation[i].data();
  detail::Double4 p0, p1, p2;
  detail::load_columns(placement, p0, p1, p2);
  LocalTransform x;
  x.origin = load3(data.joint_translation[i].data());
  if (data.is_prismatic[i]) {
    x.r0 = p0;
    x.r1 = p1;
    x.origin += p2 * qi;
  } else {
    const double c = data.cos_q[i], s = data.sin_q[i];
    x.r0 = c * p0 + s * p1;
    x.r1 = c * p1 - s * p0;
  }
  x.r2 = p2;
  double* rotation = data.local_rotation[i].data();
  detail::store4(rotation, x.r0);  // spills into column 1, written next
  detail::store4(rotation + 3, x.r1);
  detail::store3(rotation + 6, x.r2);
  detail::store3(data.local_translation[i].data(), x.origin);
  return x;
}

// Tip to base: each body's wrench about its origin (data.force, [force;
// torque]) plus its children's, moved to the parent with the local
// transforms; the joint's component into `out`, plus the armature term if
// kArmature. data.force ends with the totals.
template <bool kArmature>
void backward_pass(ArmData& data, const ConstVectorRef& qdd,
                   Eigen::VectorXd& out) {
  using detail::Double4;
  using detail::load3;
  Double4 child_lin = detail::broadcast(0.0), child_ang = child_lin;
  for (int i = data.dof - 1; i >= 0; --i) {
    double* f = data.force[i].data();
    const Double4 lin = detail::clear_lane3(detail::load4(f)) + child_lin;
    const Double4 ang = detail::load_upper3(f) + child_ang;
    detail::store3(f, lin);
    detail::store3(f + 3, ang);
    double value = data.is_prismatic[i] ? lin[2] : ang[2];
    if constexpr (kArmature) value += data.armature[i] * qdd[i];
    out[i] = value;
    if (i > 0) {
      const double* rotation = data.local_rotation[i].data();
      Double4 r0, r1, r2;
      detail::load_columns(rotation, r0, r1, r2);
      child_lin = r0 * lin[0] + r1 * lin[1] + r2 * lin[2];
      child_ang =
          r0 * ang[0] + r1 * ang[1] + r2 * ang[2] +
          detail::cross(load3(data.local_translation[i].data()), child_lin);
    }
  }
}

// Inverse dynamics in body coordinates into `out`, in the classical
// (Luh-Walker-Paul) form: angular velocity and acceleration, the linear
// acceleration of each body origin, and the Newton and Euler equations at the
// centre of mass. It needs no linear velocities and about a fifth fewer
// operations than the spatial form. Velocity, acceleration and gravity terms
// are compiled in or out, so that rnea, coriolis and the bias of forward
// dynamics share one code path. Three-vectors in four-lane registers
// (vec4.hpp). Needs update_joint_trig().
template <bool kVelocity, bool kAcceleration, bool kGravity>
void rnea_pass(const ArmModel& model, ArmData& data, const ConstVectorRef& q,
               const ConstVectorRef& qd, const ConstVectorRef& qdd,
               Eigen::VectorXd& out) {
  using detail::cross;
  using detail::Double4;
  using detail::load3;
  const int n = data.dof;
  // Parent quantities in parent coordinates; gravity enters as an upward
  // acceleration of the base.
  const Double4 zero = detail::broadcast(0.0);
  Double4 omega = zero, omega_dot = zero;
  Double4 origin_acc = kGravity
                           ? Double4{-model.gravity.x(), -model.gravity.y(),
                                     -model.gravity.z(), 0.0}
                           : zero;
  for (int i = 0; i < n; ++i) {
    const LocalTransform x = local_transform(data, i, q[i]);
    const bool prismatic = data.is_prismatic[i];

    // Acceleration of this body's origin from the parent's motion.
    // The motion terms are summed first, so that origin_acc's own chain
    // from body to body is one addition and the rotation.
    Double4 parent_acc = origin_acc;
    if constexpr (kAcceleration || kVelocity) {
      Double4 motion = cross(omega_dot, x.origin);
      if constexpr (kVelocity) motion += cross(omega, cross(omega, x.origin));
      parent_acc += motion;
    }
    origin_acc = detail::transpose_times(x.r0, x.r1, x.r2, parent_acc);
    if constexpr (kAcceleration || kVelocity) {
      omega_dot = detail::transpose_times(x.r0, x.r1, x.r2, omega_dot);
    }
    if constexpr (kVelocity) {
      omega = detail::transpose_times(x.r0, x.r1, x.r2, omega);
      const double rate = qd[i];
      // omega x (e_z rate) = rate * (omega.y, -omega.x, 0)
      const Double4 swapped = __builtin_shufflevector(omega, omega, 1, 0, 3, 3);
      const Double4 omega_x_z = swapped * Double4{rate, -rate, 0.0, 0.0};
      if (prismatic) {
        origin_acc += 2.0 * omega_x_z;
      } else {
        omega_dot += omega_x_z;
        omega += rate * Double4{0.0, 0.0, 1.0, 0.0};  // no lane insert
      }
    }
    if constexpr (kAcceleration) {
      const Double4 joint_acc = qdd[i] * Double4{0.0, 0.0, 1.0, 0.0};
      if (prismatic) {
        origin_acc += joint_acc;
      } else {
        omega_dot += joint_acc;
      }
    }

    // Newton-Euler at the centre of mass, torque taken about the com.
    const Double4 com = load3(data.body_com[i].data());
    const double* inertia = data.body_com_inertia[i].data();
    Double4 com_acc = origin_acc;
    Double4 torque = zero;
    if constexpr (kAcceleration || kVelocity) {
      Double4 i0, i1, i2;
      detail::load_columns(inertia, i0, i1, i2);
      com_acc += cross(omega_dot, com);
      torque = i0 * omega_dot[0] + i1 * omega_dot[1] + i2 * omega_dot[2];
      if constexpr (kVelocity) {
        com_acc += cross(omega, cross(omega, com));
        torque += cross(omega, i0 * omega[0] + i1 * omega[1] + i2 * omega[2]);
      }
    }
    const Double4 force = data.body_inertia[i].mass * com_acc;
    // Stored as the wrench about the body origin: [force; torque + c x f].
    double* f = data.force[i].data();
    detail::store4(f, force);  // spills into f[3], written next
    detail::store3(f + 3, torque + cross(com, force));
  }
  backward_pass<kAcceleration>(data, qdd, out);
}

// CRBA in body coordinates into data.mass_matrix: composite inertias are
// moved tip to base in compact form, and the column of joint i, I^C_i e_z,
// is moved up the chain; joint j's entry is one element of it. Three-vectors
// in four-lane registers (vec4.hpp); the composite inertia being moved stays
// in registers. Needs update_joint_trig(); fills local_rotation and
// local_translation.
void crba_body_pass(ArmData& data, const ConstVectorRef& q) {
  using detail::cross;
  using detail::Double4;
  using detail::load3;
  using detail::store3;
  using detail::store4;
  const int n = data.dof;
  for (int i = 0; i < n; ++i) local_transform(data, i, q[i]);
  // The composite inertia of body i: mass, first moment h and the columns
  // of the rotational inertia about the origin, in body i coordinates.
  auto store_composite = [&](int i, double m, Double4 h, Double4 c0, Double4 c1,
                             Double4 c2) {
    BodyInertia& composite = data.composite_inertia[i];
    composite.mass = m;
    store3(composite.first_moment.data(), h);
    double* rotational = composite.rotational.data();
    store4(rotational, c0);  // spills into column 1, written next
    store4(rotational + 3, c1);
    store3(rotational + 6, c2);
  };
  {
    const BodyInertia& body = data.body_inertia[n - 1];
    const double* r = body.rotational.data();
    double m = body.mass;
    Double4 h = load3(body.first_moment.data());
    Double4 c0, c1, c2;
    detail::load_columns(r, c0, c1, c2);
    store_composite(n - 1, m, h, c0, c1, c2);
    for (int i = n - 1; i > 0; --i) {
      // Move body i's composite to body i - 1 and add body i - 1:
      // I_parent = R I R^T - (p h^T + h p^T) + (2 p.h + m |p|^2) 1 - m p p^T
      // with h = R h_child, p the origin of body i in the parent.
      const double* rotation = data.local_rotation[i].data();
      Double4 r0, r1, r2;
      detail::load_columns(rotation, r0, r1, r2);
      const Double4 p = load3(data.local_translation[i].data());
      const Double4 moved_h = r0 * h[0] + r1 * h[1] + r2 * h[2];
      const Double4 w0 = r0 * c0[0] + r1 * c0[1] + r2 * c0[2];  // R I
      const Double4 w1 = r0 * c1[0] + r1 * c1[1] + r2 * c1[2];
      const Double4 w2 = r0 * c2[0] + r1 * c2[1] + r2 * c2[2];
      const Double4 mass_p = m * p;
      const double diagonal =
          2.0 * detail::dot3(p, moved_h) + detail::dot3(mass_p, p);
      const Double4 sum = moved_h + mass_p;  // h + m p
      const BodyInertia& body = data.body_inertia[i - 1];
      Double4 b0, b1, b2;
      detail::load_columns(body.rotational.data(), b0, b1, b2);
      // Column b of R I R^T is w0 R(b,0) + w1 R(b,1) + w2 R(b,2).
      c0 = b0 + w0 * rotation[0] + w1 * rotation[3] + w2 * rotation[6] -
           p * moved_h[0] - sum * p[0];
      c1 = b1 + w0 * rotation[1] + w1 * rotation[4] + w2 * rotation[7] -
           p * moved_h[1] - sum * p[1];
      c2 = b2 + w0 * rotation[2] + w1 * rotation[5] + w2 * rotation[8] -
           p * moved_h[2] - sum * p[2];
      c0 += diagonal * Double4{1.0, 0.0, 0.0, 0.0};
      c1 += diagonal * Double4{0.0, 1.0, 0.0, 0.0};
      c2 += diagonal * Double4{0.0, 0.0, 1.0, 0.0};
      h = load3(body.first_moment.data()) + sum;
      m += body.mass;
      store_composite(i - 1, m, h, c0, c1, c2);
    }
  }
  Eigen::MatrixXd& mass = data.mass_matrix;
  for (int i = 0; i < n; ++i) {
    const BodyInertia& composite = data.composite_inertia[i];
    // (h.y, h.x) in lanes 0-1, zeros above (products with constant vectors,
    // not initializer lists: see load3).
    const Double4 h = load3(composite.first_moment.data());
    const Double4 h_yx = __builtin_shufflevector(h, h, 1, 0, 3, 3);
    Double4 f_lin, f_ang;  // I^C_i S_i in body i coordinates
    if (data.is_prismatic[i]) {
      f_lin = composite.mass * Double4{0.0, 0.0, 1.0, 0.0};
      f_ang = h_yx * Double4{1.0, -1.0, 0.0, 0.0};
      mass(i, i) = composite.mass + data.armature[i];
    } else {
      f_lin = h_yx * Double4{-1.0, 1.0, 0.0, 0.0};
      f_ang = detail::load_upper3(composite.rotational.data() + 3);
      mass(i, i) = composite.rotational(2, 2) + data.armature[i];
    }
    for (int j = i - 1; j >= 0; --j) {
      const double* rotation = data.local_rotation[j + 1].data();
      Double4 r0, r1, r2;
      detail::load_columns(rotation, r0, r1, r2);
      f_lin = r0 * f_lin[0] + r1 * f_lin[1] + r2 * f_lin[2];
      f_ang = r0 * f_ang[0] + r1 * f_ang[1] + r2 * f_ang[2] +
              cross(load3(data.local_translation[j + 1].data()), f_lin);
      const double value = data.is_prismatic[j] ? f_lin[2] : f_ang[2];
      mass(i, j) = value;
      mass(j, i) = value;
    }
  }
}

[[noreturn]] void throw_singular(const ArmModel& model, int joint,
                                 const char* function) {
  throw std::domain_error(
      std::string(function) + ": the mass matrix of '" + model.name +
      "' is singular at joint '" + model.joints[joint].name +
      "': the bodies it moves have no inertia about its axis; give them mass and inertia or give the joint an armature");
}

// Solves M x = rhs in place through the lower Cholesky factor of M; M is 6-7
// wide here, where a plain loop beats Eigen's blocked dynamic LLT.
void cholesky_solve_in_place(const ArmModel& model, ArmData& data,
                             Eigen::VectorXd& rhs) {
  const int n = data.dof;
  const Eigen::MatrixXd& mass = data.mass_matrix;
  Eigen::MatrixXd& factor = data.mass_cholesky;
  for (int j = 0; j < n; ++j) {
    double diagonal = mass(j, j);
    for (int k = 0; k < j; ++k) diagonal -= factor(j, k) * factor(j, k);
    if (!(diagonal > 0.0)) throw_singular(model, j, "forward_dynamics_crba");
    const double pivot = std::sqrt(diagonal);
    factor(j, j) = pivot;
    const double inverse_pivot = 1.0 / pivot;
    for (int i = j + 1; i < n; ++i) {
      double value = mass(i, j);
      for (int k = 0; k < j; ++k) value -= factor(i, k) * factor(j, k);
      factor(i, j) = value * inverse_pivot;
    }
  }
  for (int i = 0; i < n; ++i) {  // L y = rhs
    double value = rhs[i];
    for (int k = 0; k < i; ++k) value -= factor(i, k) * rhs[k];
    rhs[i] = value / factor(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    double value = rhs[i];
    for (int k = i + 1; k < n; ++k) value -= factor(k, i) * rhs[k];
    rhs[i] = value / factor(i, i);
  }
}

// ArmData::aba_records as 16 four-double groups per body at a 32-byte
// boundary (aligned four-lane loads and stores never straddle a cache line).
// Groups: m (lanes 0-2), the coupling block [h]x and I_0 by diagonals (2
// each), the rigid bias force (2), S (2), the bias acceleration (2), u and
// 1/D, U (2).
enum : int {
  kRecordMass = 0,
  kRecordCoupling = 1,
  kRecordRotational = 3,
  kRecordBiasForce = 5,
  kRecordAxis = 7,
  kRecordBiasAcc = 9,
  kRecordScalars = 11,
  kRecordU = 12,
};

// A 3x3 matrix M by diagonals, three-vectors in lanes 0-2: diagonal
// (M00, M11, M22), upper (M01, M12, M20), lower (M02, M10, M21); a
// symmetric M needs only the first two. Products and rank-one updates are
// then lane-by-lane with rotated vectors: no broadcasts and no horizontal
// sums, and a symmetric block takes two registers instead of three.
using detail::Double4;
inline Double4 yzx(Double4 v) {
  return __builtin_shufflevector(v, v, 1, 2, 0, 3);
}
inline Double4 zxy(Double4 v) {
  return __builtin_shufflevector(v, v, 2, 0, 1, 3);
}
// M v
inline Double4 block_times(Double4 diagonal, Double4 upper, Double4 lower,
                           Double4 v) {
  return diagonal * v + (upper * yzx(v) + lower * zxy(v));
}
// M^T v: the diagonals of M^T are M's, rotated and swapped.
inline Double4 block_transpose_times(Double4 diagonal, Double4 upper,
                                     Double4 lower, Double4 v) {
  return diagonal * v + (yzx(lower) * yzx(v) + zxy(upper) * zxy(v));
}
// M v for a symmetric M (lower = zxy(upper)).
inline Double4 symmetric_block_times(Double4 diagonal, Double4 upper,
                                     Double4 v) {
  return diagonal * v + (upper * yzx(v) + zxy(upper) * zxy(v));
}

class AbaRecords {
 public:
  explicit AbaRecords(ArmData& data) {
    const auto address =
        reinterpret_cast<std::uintptr_t>(data.aba_records.data());
    base_ =
        data.aba_records.data() + ((32 - address % 32) % 32) / sizeof(double);
  }
  double* body(int i) const {
    return base_ + static_cast<std::size_t>(i) * detail::kAbaRecordDoubles;
  }

 private:
  double* base_;
};

void check_state(const ArmModel& model, const ArmData& data,
                 const char* function, const ConstVectorRef& q) {
  detail::check_model(model, data, function);
  detail::check_size(data, q.size(), function, "q");
}

}  // namespace

const Eigen::VectorXd& rnea(const ArmModel& model, ArmData& data,
                            const ConstVectorRef& q, const ConstVectorRef& qd,
                            const ConstVectorRef& qdd) {
  check_state(model, data, "rnea", q);
  detail::check_size(data, qd.size(), "rnea", "qd");
  detail::check_size(data, qdd.size(), "rnea", "qdd");
  detail::update_joint_trig(data, q);
  rnea_pass<true, true, true>(model, data, q, qd, qdd, data.tau);
  return data.tau;
}

const Eigen::VectorXd& gravity(const ArmModel& model, ArmData& data,
                               const ConstVectorRef& q) {
  check_state(model, data, "gravity", q);
  detail::update_joint_trig(data, q);
  // Without velocities only the linear acceleration (gravity) propagates and
  // each body's force is m a and h x a.
  const int n = data.dof;
  detail::Double4 acceleration = {-model.gravity.x(), -model.gravity.y(),
                                  -model.gravity.z(), 0.0};
  for (int i = 0; i < n; ++i) {
    const LocalTransform x = local_transform(data, i, q[i]);
    acceleration = detail::transpose_times(x.r0, x.r1, x.r2, acceleration);
    const BodyInertia& inertia = data.body_inertia[i];
    double* f = data.force[i].data();
    detail::store4(f, inertia.mass * acceleration);  // f[3] written next
    detail::store3(f + 3,
                   detail::cross(detail::load3(inertia.first_moment.data()),
                                 acceleration));
  }
  backward_pass<false>(data, q, data.gravity);
  return data.gravity;
}

const Eigen::VectorXd& coriolis(const ArmModel& model, ArmData& data,
                                const ConstVectorRef& q,
                                const ConstVectorRef& qd) {
  check_state(model, data, "coriolis", q);
  detail::check_size(data, qd.size(), "coriolis", "qd");
  detail::update_joint_trig(data, q);
  rnea_pass<true, false, false>(model, data, q, qd, qd, data.coriolis);
  return data.coriolis;
}

const Eigen::VectorXd& nonlinear_effects(const ArmModel& model, ArmData& data,
                                         const ConstVectorRef& q,
                                         const ConstVectorRef& qd) {
  check_state(model, data, "nonlinear_effects", q);
  detail::check_size(data, qd.size(), "nonlinear_effects", "qd");
  detail::update_joint_trig(data, q);
  rnea_pass<true, false, true>(model, data, q, qd, qd, data.nonlinear);
  return data.nonlinear;
}

const Eigen::MatrixXd& mass_matrix(const ArmModel& model, ArmData& data,
                                   const ConstVectorRef& q) {
  check_state(model, data, "mass_matrix", q);
  detail::update_joint_trig(data, q);
  crba_body_pass(data, q);
  return data.mass_matrix;
}

const Eigen::VectorXd& forward_dynamics_crba(const ArmModel& model,
                                             ArmData& data,
                                             const ConstVectorRef& q,
                                             const ConstVectorRef& qd,
                                             const ConstVectorRef& tau) {
  check_state(model, data, "forward_dynamics_crba", q);
  detail::check_size(data, qd.size(), "forward_dynamics_crba", "qd");
  detail::check_size(data, tau.size(), "forward_dynamics_crba", "tau");
  detail::update_joint_trig(data, q);
  rnea_pass<true, false, true>(model, data, q, qd, qd, data.nonlinear);
  crba_body_pass(data, q);
  data.qdd = tau - data.nonlinear;
  cholesky_solve_in_place(model, data, data.qdd);
  return data.qdd;
}

const Eigen::VectorXd& forward_dynamics_aba(const ArmModel& model,
                                            ArmData& data,
                                            const ConstVectorRef& q,
                                            const ConstVectorRef& qd,
                                            const ConstVectorRef& tau) {
  check_state(model, data, "forward_dynamics_aba", q);
  detail::check_size(data, qd.size(), "forward_dynamics_aba", "qd");
  detail::check_size(data, tau.size(), "forward_dynamics_aba", "tau");
  detail::update_joint_trig(data, q);
  detail::forward_kinematics_from_trig(data, q);
  const int n = data.dof;
  using detail::broadcast;
  using detail::cross;
  using detail::Double4;
  using detail::load4;
  using detail::store4;
  using detail::sum4;
  AbaRecords records(data);
  const Double4 ones = Double4{1.0, 1.0, 1.0, 0.0};

  // Pass 1: velocities, bias accelerations, rigid inertias and bias forces,
  // base to tip. The pose columns are four doubles each in body_pose's 4x4
  // matrix; every vector kept has lane 3 zero (sum4 relies on it). 3x3
  // blocks are kept by diagonals (see block_times).
  Double4 v_lin = broadcast(0.0), v_ang = broadcast(0.0);
  for (int i = 0; i < n; ++i) {
    const double* pose = data.body_pose[i].matrix().data();
    const Double4 r0 = load4(pose), r1 = load4(pose + 4), r2 = load4(pose + 8),
                  p = detail::clear_lane3(load4(pose + 12));
    const double m = data.body_inertia[i].mass;
    // From the com: I_0 = R I_c R^T + m (|c|^2 1 - c c^T), c the com in the
    // base frame.
    const double* c_local = data.body_com[i].data();
    const Double4 com = r0 * c_local[0] + r1 * c_local[1] + r2 * c_local[2] + p;
    const double* ic = data.body_com_inertia[i].data();       // column-major
    const Double4 w0 = r0 * ic[0] + r1 * ic[1] + r2 * ic[2];  // R I_c
    const Double4 w1 = r0 * ic[3] + r1 * ic[4] + r2 * ic[5];
    const Double4 w2 = r0 * ic[6] + r1 * ic[7] + r2 * ic[8];
    const Double4 h = m * com;
    const double h_dot_c = detail::dot3(h, com);
    // Entry (j, k) of R I_c R^T is sum_a w_a(j) R(k, a): its diagonal is
    // sum_a w_a r_a lane by lane, its (j, j + 1) entries the same with r_a
    // rotated.
    const Double4 inertia_diagonal =
        w0 * r0 + w1 * r1 + w2 * r2 - h * com + h_dot_c * ones;
    const Double4 inertia_upper =
        w0 * yzx(r0) + w1 * yzx(r1) + w2 * yzx(r2) - h * yzx(com);

    // S_i: the axis z and, for a revolute joint, the velocity of the base
    // origin point, p x z.
    const bool prismatic = data.is_prismatic[i];
    const Double4 axis_lin = prismatic ? r2 : cross(p, r2);
    const Double4 axis_ang = prismatic ? broadcast(0.0) : r2;
    const double rate = qd[i];
    const Double4 jv_lin = axis_lin * rate, jv_ang = axis_ang * rate;
    v_lin += jv_lin;
    v_ang += jv_ang;
    // I v, then v x* (I v)
    const Double4 f_lin = m * v_lin + cross(v_ang, h);
    const Double4 f_ang =
        symmetric_block_times(inertia_diagonal, inertia_upper, v_ang) +
        cross(h, v_lin);

    double* record = records.body(i);
    store4(record + 4 * kRecordMass, m * ones);
    // The coupling block [h]x: diagonal 0, (j, j + 1) entries -h_zxy,
    // (j, j + 2) entries h_yzx.
    store4(record + 4 * kRecordCoupling, -zxy(h));
    store4(record + 4 * (kRecordCoupling + 1), yzx(h));
    store4(record + 4 * kRecordRotational, inertia_diagonal);
    store4(record + 4 * (kRecordRotational + 1), inertia_upper);
    store4(record + 4 * kRecordBiasForce, cross(v_ang, f_lin));
    store4(record + 4 * (kRecordBiasForce + 1),
           cross(v_ang, f_ang) + cross(v_lin, f_lin));
    store4(record + 4 * kRecordAxis, axis_lin);
    store4(record + 4 * (kRecordAxis + 1), axis_ang);
    // v x (S qd)
    store4(record + 4 * kRecordBiasAcc,
           cross(v_ang, jv_lin) + cross(v_lin, jv_ang));
    store4(record + 4 * (kRecordBiasAcc + 1), cross(v_ang, jv_ang));
  }

  // Pass 2: articulated inertias and bias forces, tip to base. In base
  // coordinates the child's I^A - U U^T / D adds to the parent without a
  // transform, so the running sum stays in registers as the 3x3 blocks
  // [A, B^T; B, C] (A, C symmetric) by diagonals, seven registers, and the
  // bias force. The child's rank-one term is kept apart from the sum
  // Q = I^A_child + I_i: with beta = U_child . S_i,
  // U_i = Q S_i - U_child beta / D_child and
  // D_i = S_i . Q S_i - beta^2 / D_child, so the chain from one division to
  // the next is a multiply and a multiply-add, and the rank-one update of
  // the blocks runs beside it.
  Double4 a_diagonal = broadcast(0.0), a_upper = a_diagonal,
          b_diagonal = a_diagonal, b_upper = a_diagonal, b_lower = a_diagonal,
          c_diagonal = a_diagonal, c_upper = a_diagonal, p_lin = a_diagonal,
          p_ang = a_diagonal;
  Double4 child_u_lin = a_diagonal, child_u_ang = a_diagonal;
  double child_inverse_d = 0.0;
  for (int i = n - 1; i >= 0; --i) {
    double* record = records.body(i);
    a_diagonal += load4(record + 4 * kRecordMass);
    b_upper += load4(record + 4 * kRecordCoupling);
    b_lower += load4(record + 4 * (kRecordCoupling + 1));
    c_diagonal += load4(record + 4 * kRecordRotational);
    c_upper += load4(record + 4 * (kRecordRotational + 1));
    const Double4 s_lin = load4(record + 4 * kRecordAxis);
    const Double4 s_ang = load4(record + 4 * (kRecordAxis + 1));
    // Q S, summed as trees (the left-to-right sum is one long chain).
    const Double4 x_lin =
        symmetric_block_times(a_diagonal, a_upper, s_lin) +
        block_transpose_times(b_diagonal, b_upper, b_lower, s_ang);
    const Double4 x_ang = block_times(b_diagonal, b_upper, b_lower, s_lin) +
                          symmetric_block_times(c_diagonal, c_upper, s_ang);
    const double beta = sum4(child_u_lin * s_lin + child_u_ang * s_ang);
    const double s_x = sum4(s_lin * x_lin + s_ang * x_ang) + data.armature[i];
    const double t = beta * child_inverse_d;
    const double d = s_x - beta * t;
    if (!(d > 0.0)) throw_singular(model, i, "forward_dynamics_aba");
    const double inverse_d = 1.0 / d;
    const Double4 u_lin = x_lin - child_u_lin * t;
    const Double4 u_ang = x_ang - child_u_ang * t;
    p_lin += load4(record + 4 * kRecordBiasForce);
    p_ang += load4(record + 4 * (kRecordBiasForce + 1));
    const double u = tau[i] - sum4(s_lin * p_lin + s_ang * p_ang);
    store4(record + 4 * kRecordU, u_lin);
    store4(record + 4 * (kRecordU + 1), u_ang);
    record[4 * kRecordScalars] = u;
    record[4 * kRecordScalars + 1] = inverse_d;  // pass 3 multiplies
    if (i == 0) break;
    // I^A_i = Q - U_child U_child^T / D_child: (j, k) -= x(j) w(k) is a
    // lane-by-lane product per diagonal.
    const Double4 w_lin = child_u_lin * child_inverse_d;
    const Double4 w_ang = child_u_ang * child_inverse_d;
    const Double4 w_lin_yzx = yzx(w_lin);
    a_diagonal -= child_u_lin * w_lin;
    a_upper -= child_u_lin * w_lin_yzx;
    b_diagonal -= child_u_ang * w_lin;
    b_upper -= child_u_ang * w_lin_yzx;
    b_lower -= child_u_ang * zxy(w_lin);
    c_diagonal -= child_u_ang * w_ang;
    c_upper -= child_u_ang * yzx(w_ang);
    // The parent's bias force: p^A + I^A c + U (u - U . c) / D.
    const Double4 bias_lin = load4(record + 4 * kRecordBiasAcc);
    const Double4 bias_ang = load4(record + 4 * (kRecordBiasAcc + 1));
    const double gain =
        (u - sum4(u_lin * bias_lin + u_ang * bias_ang)) * inverse_d;
    p_lin += (symmetric_block_times(a_diagonal, a_upper, bias_lin) +
              block_transpose_times(b_diagonal, b_upper, b_lower, bias_ang)) +
             u_lin * gain;
    p_ang += (block_times(b_diagonal, b_upper, b_lower, bias_lin) +
              symmetric_block_times(c_diagonal, c_upper, bias_ang)) +
             u_ang * gain;
    child_u_lin = u_lin;
    child_u_ang = u_ang;
    child_inverse_d = inverse_d;
  }

  // Pass 3: accelerations, base to tip; gravity enters as an upward
  // acceleration of the base. The parent's joint term S_{i-1} qdd_{i-1}
  // is added to the running acceleration a step late: U_i . a_{i-1} is
  // taken as U_i . (a_{i-1} - S_{i-1} qdd_{i-1}) plus (U_i . S_{i-1})
  // qdd_{i-1}, so one joint's qdd reaches the next through a multiply-add
  // and a multiply instead of a vector update and a dot product.
  Double4 acc_lin = Double4{-model.gravity.x(), -model.gravity.y(),
                            -model.gravity.z(), 0.0},
          acc_ang = broadcast(0.0);
  Double4 parent_s_lin = acc_ang, parent_s_ang = acc_ang;
  double parent_qdd = 0.0;
  for (int i = 0; i < n; ++i) {
    const double* record = records.body(i);
    acc_lin += load4(record + 4 * kRecordBiasAcc);
    acc_ang += load4(record + 4 * (kRecordBiasAcc + 1));
    const Double4 u_lin = load4(record + 4 * kRecordU);
    const Double4 u_ang = load4(record + 4 * (kRecordU + 1));
    const double coupling = sum4(u_lin * parent_s_lin + u_ang * parent_s_ang);
    const double known =
        record[4 * kRecordScalars] - sum4(u_lin * acc_lin + u_ang * acc_ang);
    const double qdd =
        (known - coupling * parent_qdd) * record[4 * kRecordScalars + 1];
    data.qdd[i] = qdd;
    acc_lin += parent_s_lin * parent_qdd;
    acc_ang += parent_s_ang * parent_qdd;
    parent_s_lin = load4(record + 4 * kRecordAxis);
    parent_s_ang = load4(record + 4 * (kRecordAxis + 1));
    parent_qdd = qdd;
  }
  return data.qdd;
}

const Eigen::VectorXd& forward_dynamics(const ArmModel& model, ArmData& data,
                                        const ConstVectorRef& q,
                                        const ConstVectorRef& qd,
                                        const ConstVectorRef& tau) {
  return forward_dynamics_aba(model, data, q, qd, tau);
}

double kinetic_energy(const ArmModel& model, ArmData& data,
                      const ConstVectorRef& q, const ConstVectorRef& qd) {
  check_state(model, data, "kinetic_energy", q);
  detail::check_size(data, qd.size(), "kinetic_energy", "qd");
  detail::update_joint_trig(data, q);
  Vector3d v_lin = Vector3d::Zero(), v_ang = Vector3d::Zero();
  double twice_energy = 0.0;
  for (int i = 0; i < data.dof; ++i) {
    Matrix3d& rotation = data.local_rotation[i];
    Vector3d& origin = data.local_translation[i];
    detail::joint_transform(data, i, q[i], rotation, origin);
    const Vector3d body_v_lin =
        rotation.transpose() * (v_lin + v_ang.cross(origin));
    v_ang = rotation.transpose() * v_ang;
    v_lin = body_v_lin;
    (data.is_prismatic[i] ? v_lin.z() : v_ang.z()) += qd[i];
    const BodyInertia& inertia = data.body_inertia[i];
    // v^T I v = m |v|^2 + 2 v . (w x h) + w^T I_o w
    twice_energy += inertia.mass * v_lin.squaredNorm() +
                    2.0 * v_lin.dot(v_ang.cross(inertia.first_moment)) +
                    v_ang.dot(inertia.rotational * v_ang) +
                    data.armature[i] * qd[i] * qd[i];
  }
  return 0.5 * twice_energy;
}

double gravity_potential(const ArmModel& model, ArmData& data,
                         const ConstVectorRef& q) {
  check_state(model, data, "gravity_potential", q);
  detail::update_joint_trig(data, q);
  detail::forward_kinematics_from_trig(data, q);
  double potential = 0.0;
  for (int i = 0; i < data.dof; ++i) {
    const Eigen::Isometry3d& pose = data.body_pose[i];
    const BodyInertia& inertia = data.body_inertia[i];
    // -g . (m * com) with the com in the base frame.
    potential -= model.gravity.dot(inertia.mass * pose.translation() +
                                   pose.linear() * inertia.first_moment);
  }
  return potential;
}

}  // namespace natmo
