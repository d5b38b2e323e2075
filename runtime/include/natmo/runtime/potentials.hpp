// The potentials of the IR: value and gradient of each kind in task space,
// the signed distance to scene objects, the sphere cover of the robot's
// collision primitives, and the composition with the task maps that gives a
// term's (and a task's) potential and its gradient in joint space.
//
// Choices (the analysis and docs refer to them):
//  - Joint-limit barrier: for each limit of each joint, with s the distance
//    from q to that limit (q - lower, upper - q),
//      phi = 1/2 gain (1/s - 1/margin)^2 for s < margin, 0 otherwise,
//    summed over both limits (a joint without limits has none).
//    Its gradient is continuous (zero at s = margin) and grows without bound
//    towards the limit. Below s_min = margin / 1000 (and past the limit) the
//    barrier is continued linearly, so it stays finite and C1 everywhere.
//  - FIRAS (Khatib 1986): phi = 1/2 eta (1/rho - 1/rho0)^2 for rho < rho0,
//    continued linearly below rho_min = rho0 / 1000 like the barrier.
//  - Orientation: phi = tr(G (I - R*^T R)) with G = tr(K)/2 I - K, K the
//    SPD stiffness on the rotation error theta (R = R* exp([theta]x)), so
//    that phi ~ 1/2 theta^T K theta near the goal. For K = k I it is
//    k (1 - cos angle(R*^T R)). Smooth on all of SO(3); its gradient with
//    respect to a rotation dR = [w]x R (w in the base frame) is
//    vex(A - A^T), A = R G R*^T (for K = k I: k sin(angle) times the axis).
//    G is positive semidefinite, so R* the only minimum, when the largest
//    eigenvalue of K is at most the sum of the other two (the analysis
//    warns otherwise).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/curve.hpp"
#include "natmo/model/scene_geometry.hpp"

namespace natmo {

// ---- Task-space potentials ----

// 1/2 (y - y*)^T K (y - y*); writes K (y - y*) into grad.
double quadratic_potential(const Eigen::Ref<const Eigen::VectorXd>& y,
                           const Eigen::Ref<const Eigen::VectorXd>& target,
                           const Eigen::Ref<const Eigen::MatrixXd>& stiffness,
                           Eigen::Ref<Eigen::VectorXd> grad);

// The pull-limited (pseudo-Huber) quadratic of one coordinate, error e,
// stiffness k, pull limit f (ir::Potential::pull_limit):
//   phi = f^2 / k (sqrt(1 + (k e / f)^2) - 1),  dphi/de = k e / sqrt(...),
// 1/2 k e^2 near 0 and |dphi/de| < f everywhere; writes dphi/de.
double pull_limited_potential(double e, double k, double f, double* dphi);

// The gain of a FIRAS barrier whose influence distance is narrowed from rho0
// to `narrowed`: eta (narrowed / rho0)^2 keeps eta / rho0^2, the barrier's
// shape, so that a narrow barrier is not also a far stiffer one.
inline double narrowed_firas_eta(double eta, double rho0, double narrowed) {
  const double scale = narrowed / rho0;
  return eta * scale * scale;
}

// FIRAS at distance rho; writes d phi / d rho.
double firas_potential(double rho, double eta, double rho0, double* dphi);

// Joint-limit barrier of one joint; writes d phi / d q.
double barrier_potential(double q, double lower, double upper, double margin,
                         double gain, double* dphi);

// tr(G (I - R*^T R)); writes the base-frame gradient (see above).
double orientation_potential(const Eigen::Matrix3d& rotation,
                             const Eigen::Matrix3d& target,
                             const Eigen::Matrix3d& stiffness,
                             Eigen::Vector3d* grad);

// The curve potential of a point p (ir::Potential kCurve, `follow`):
//   phi = 1/2 k d^2 + F^2 / k (sqrt(1 + (k r / F)^2) - 1),
// d = |p - c|, c the closest point of the sampled curve (natmo::
// project_on_curve), r = L - s(c) the arc length left; writes
//   grad phi = k (p - c) - dphi/dr ds/dp,
// ds/dp the unit tangent where c is inside a segment (zero at a sample,
// where s(p) is constant), and the projection when asked. |dphi/dr| < F:
// the pull along the curve is at most F, 1/2 k |p - end|^2 near the end.
double curve_potential(const ir::Potential& pot, const Eigen::Vector3d& p,
                       Eigen::Vector3d* grad,
                       CurveProjection* projection = nullptr);

// ---- Joint space ----

// Scratch for term evaluation, sized for one model; reused across calls.
struct TermWorkspace {
  explicit TermWorkspace(int dof);
  Eigen::MatrixXd jacobian6;   // 6 x dof
  Eigen::MatrixXd jacobian3;   // 3 x dof
  Eigen::VectorXd task_grad;   // task-space gradient
  Eigen::VectorXd y;           // task-space value
  Eigen::MatrixXd input_rows;  // expression inputs: one Jacobian row per var
  Eigen::VectorXd x, dx;       // expression variables and their gradient
  std::vector<double> values;  // expression node values
};

// Output y and Jacobian dy/dq (rows = dim) of a non-orientation map (a
// distance map: one pair), after forward_kinematics at q. Used for
// expression inputs and by the runtime's monitors.
void evaluate_map(const ArmModel& model, const ArmData& data,
                  const ir::TaskMap& map,
                  const std::vector<ir::SceneObject>& objects,
                  const Eigen::Ref<const Eigen::VectorXd>& q,
                  Eigen::Ref<Eigen::VectorXd> y,
                  Eigen::Ref<Eigen::MatrixXd> jacobian, TermWorkspace& work);

// phi_i(y_i(q)) of one term (weight not applied), after forward_kinematics
// at q; adds scale * d phi_i / dq into grad. A distance selection is
// expanded here, pair by pair (the reference for the runtime's law).
double term_potential(const ArmModel& model, const ArmData& data,
                      const ir::Term& term,
                      const std::vector<ir::SceneObject>& objects,
                      const Eigen::Ref<const Eigen::VectorXd>& q, double scale,
                      Eigen::Ref<Eigen::VectorXd> grad, TermWorkspace& work);

// sum_i w_i phi_i(q); runs forward_kinematics; writes the gradient.
double task_potential(const ArmModel& model, ArmData& data,
                      const ir::Task& task,
                      const Eigen::Ref<const Eigen::VectorXd>& q,
                      Eigen::Ref<Eigen::VectorXd> grad, TermWorkspace& work);

// task_potential with its own data and workspace (allocates): the
// evaluator the compiler's analysis is given (compiler::AnalysisOptions).
double evaluate_task_potential(const ArmModel& model, const ir::Task& task,
                               const Eigen::VectorXd& q, Eigen::VectorXd& grad);

}  // namespace natmo
