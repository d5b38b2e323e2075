// Stability analysis of lowered tasks (see analysis.hpp).
#include "natmo/compiler/analysis.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "natmo/compiler/lower.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/curve.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/motion_limits.hpp"
#include "natmo/model/payload.hpp"

namespace natmo::compiler {

namespace {

using Level = Finding::Severity;
using Id = ir::FindingId;

double min_eigenvalue(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return 0.0;
  const Eigen::MatrixXd sym = 0.5 * (m + m.transpose());
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sym)
      .eigenvalues()
      .minCoeff();
}

bool spd(const Eigen::MatrixXd& m) {
  return m.size() > 0 && m.isApprox(m.transpose(), 1e-9) &&
         min_eigenvalue(m) > 0.0;
}

std::string deg(double rad) {
  return fmt::format("{:.3g} deg", rad * 180.0 / M_PI);
}

// The terms of a task, by role.
struct Roles {
  std::vector<const ir::Term*> joint_goals, point_goals, orientations,
      obstacles, barriers, expressions, curves;
};

Roles classify(const ir::Task& task) {
  Roles r;
  for (const ir::Term& t : task.terms) {
    switch (t.potential.kind) {
      case ir::PotentialKind::kQuadratic:
        (t.map.kind == ir::MapKind::kJoints ? r.joint_goals : r.point_goals)
            .push_back(&t);
        break;
      case ir::PotentialKind::kOrientation:
        r.orientations.push_back(&t);
        break;
      case ir::PotentialKind::kFiras:
        // An avoid statement that selects no pair does nothing.
        if (!t.map.is_selection() || t.map.pair_count > 0) {
          r.obstacles.push_back(&t);
        }
        break;
      case ir::PotentialKind::kBarrier:
        r.barriers.push_back(&t);
        break;
      case ir::PotentialKind::kExpression:
        r.expressions.push_back(&t);
        break;
      case ir::PotentialKind::kCurve:
        r.curves.push_back(&t);
        break;
    }
  }
  return r;
}

// One task's analysis: what the analyses share (the task, the model, the
// terms by role, K1 and its goal) and the report they add findings to.
struct Analysis {
  Analysis(const ir::Task& task, const ArmModel* model,
           const AnalysisOptions& options);

  void add(Level severity, ir::FindingId id, std::string message,
           ir::SourceLoc loc = {}) {
    report.findings.push_back(
        {severity, id, std::move(message), std::move(loc)});
  }
  std::string joint(int j) const {
    return model ? fmt::format("joint {} ({})", j, model->joints[j].name)
                 : fmt::format("joint {}", j);
  }
  Eigen::VectorXd start_torque() const;

  // The analyses, in the order of kAnalyses.
  void result();
  void speed_profile();
  void singularities();
  void orientations();
  void curves();
  void obstacles();
  void gravity();
  void payload();
  void adaptation();
  void stops();
  void friction();
  void damping();
  void torque_limits();
  void speed_limits();
  void barriers();
  void expressions();
  void expectations();
  void lowering_notes();

  const ir::Task& task;
  const ArmModel* model;  // null, or not this task's arm: no numbers
  const AnalysisOptions& options;
  StabilityReport report;
  int dof;
  Roles roles;
  // K1: the joint-space quadratics summed (weights applied) and their goal.
  Eigen::MatrixXd k1;
  Eigen::VectorXd k1_goal;
  bool k1_spd = false;
  bool damping_spd = false;
  bool damping_zero = false;
  bool compensated = false;
  bool adaptive = false;  // gravity adaptive
  bool task_space = false;
  bool has_goal = false;
  bool convex_only = false;
};

Analysis::Analysis(const ir::Task& task, const ArmModel* model,
                   const AnalysisOptions& options)
    : task(task),
      model(model),
      options(options),
      dof(static_cast<int>(task.start.size())),
      roles(classify(task)) {
  report.task = task.name;
  if (this->model && this->model->dof() != dof) this->model = nullptr;
  k1 = Eigen::MatrixXd::Zero(dof, dof);
  k1_goal = Eigen::VectorXd::Zero(dof);
  for (const ir::Term* t : roles.joint_goals) {
    const auto& j = t->map.joints;
    for (std::size_t a = 0; a < j.size(); ++a) {
      for (std::size_t b = 0; b < j.size(); ++b) {
        k1(j[a], j[b]) += t->weight * t->potential.stiffness(a, b);
      }
    }
  }
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(dof);
  for (const ir::Term* t : roles.joint_goals) {
    const auto& j = t->map.joints;
    const Eigen::VectorXd kq = t->potential.stiffness * t->potential.target;
    for (std::size_t a = 0; a < j.size(); ++a) rhs[j[a]] += t->weight * kq[a];
  }
  k1_spd = !roles.joint_goals.empty() && spd(k1);
  if (k1_spd) k1_goal = k1.llt().solve(rhs);

  damping_spd = spd(task.damping);
  damping_zero = task.damping.size() == 0 || task.damping.isZero(0.0);
  compensated = task.gravity != ir::GravityMode::kNone;
  adaptive = task.gravity == ir::GravityMode::kAdaptive;
  task_space = !roles.point_goals.empty() || !roles.orientations.empty() ||
               !roles.curves.empty();
  has_goal =
      !roles.joint_goals.empty() || task_space || !roles.expressions.empty();
  convex_only = k1_spd && !task_space && roles.obstacles.empty() &&
                roles.expressions.empty();
}

// The command at the start, g(q0) - grad phi(q0) (model and evaluator
// given).
Eigen::VectorXd Analysis::start_torque() const {
  Eigen::VectorXd grad(dof);
  options.task_potential(*model, task, task.start, grad);
  Eigen::VectorXd tau = -grad;
  ArmData data(*model);
  if (compensated) tau += natmo::gravity(*model, data, task.start);
  return tau;
}

// Which result applies: Theorem 1, Theorem 2 or none, and why.
void Analysis::result() {
  if (!has_goal) {
    report.result = StabilityResult::kNone;
    report.summary =
        "no goal term (goal, orient or potential): the arm settles wherever the remaining terms balance";
  } else if (!damping_spd || !compensated ||
             (task.plant_payload && !adaptive)) {
    // A payload the law does not model breaks exact compensation of the
    // plant's gravity as much as `gravity none` does.
    report.result = StabilityResult::kNone;
    report.summary =
        fmt::format("no theorem applies: {} ({} would apply otherwise)",
                    !damping_spd   ? "the damping K2 is not positive definite"
                    : !compensated ? "gravity is not compensated"
                                   : "the plant's payload is not compensated",
                    convex_only ? "Theorem 1" : "Theorem 2");
  } else if (convex_only) {
    report.result = StabilityResult::kTheorem1;
    report.summary =
        "Theorem 1 applies: the joint-space goal is globally asymptotically stable (K1, K2 positive definite, gravity compensated)";
    add(Level::kNote, Id::kTheorem1,
        fmt::format(
            "K1 (smallest eigenvalue {:.4g}) and K2 (smallest eigenvalue {:.4g}) are positive definite and gravity is compensated: every start converges to the goal",
            min_eigenvalue(k1), min_eigenvalue(task.damping)),
        roles.joint_goals.front()->loc);
  } else {
    report.result = StabilityResult::kTheorem2;
    report.summary =
        "Theorem 2 applies: the arm converges to a critical point of the total potential; the goal is a stable one, but not the only one";
  }
}

// A `speed` goal: what its shape keeps of the theorems, and the motion it
// plans (the straight-line move at the profile's rates).
void Analysis::speed_profile() {
  const ir::SpeedProfile& p = task.speed_profile;
  if (p.empty() || p.term >= static_cast<int>(task.terms.size())) return;
  const ir::Term& goal = task.terms[p.term];
  const Eigen::VectorXd& f = goal.potential.pull_limit;
  double slowest = 0.0;  // the joints share one profile: the slowest's time
  for (int j = 0; j < p.speed.size(); ++j) {
    slowest = std::max(
        slowest,
        trapezoid_time(std::abs(goal.potential.target[j] - task.start[j]),
                       p.speed[j], p.deceleration[j]));
  }
  add(Level::kNote, Id::kSpeedProfile,
      fmt::format(
          "`speed`: the goal's pull is limited on each joint (pseudo-Huber, at most {:.3g} .. {:.3g} N m), so phi stays proper, positive definite and radially unbounded{}; each joint cruises at most at its speed ({:.3g} .. {:.3g} rad/s) and brakes into the goal at its deceleration ({:.3g} .. {:.3g} rad/s^2), a brake that only takes energy out (qd_j tau_j <= 0); a straight move from the start at these rates takes {:.3g} s",
          f.minCoeff(), f.maxCoeff(),
          report.result == StabilityResult::kTheorem1
              ? ": Theorem 1 still holds"
              : "",
          p.speed.minCoeff(), p.speed.maxCoeff(), p.deceleration.minCoeff(),
          p.deceleration.maxCoeff(), slowest),
      goal.loc);
}

// Task-space goals: singularities.
void Analysis::singularities() {
  for (const ir::Term* t : roles.point_goals) {
    std::string message = fmt::format(
        "task-space goal on '{}': the attracting set includes kinematic singularities, where J^T K (y - y*) = 0 with y != y* (spurious equilibria, e.g. the arm stretched out or folded). Start away from them, or add a weak joint-space posture term (`goal q [...] stiffness ...`)",
        t->map.frame);
    if (dof > 3) {
      message += fmt::format(
          "; with {} joints for 3 coordinates the goal is a {}-dimensional set of configurations and the arm stops anywhere on it",
          dof, dof - 3);
    }
    add(Level::kAdvice, Id::kSingularities, message, t->loc);
  }
}

// Orientation goals: antipodal equilibria, or minima besides the goal.
void Analysis::orientations() {
  for (const ir::Term* t : roles.orientations) {
    const Eigen::Matrix3d& k = t->potential.rotation_stiffness;
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                   0.5 * (k + k.transpose()))
                                   .eigenvalues();
    if (ev[2] > ev[0] + ev[1]) {
      add(Level::kWarning, Id::kOrientationMinima,
          fmt::format(
              "orientation stiffness of '{}': its largest eigenvalue ({:.4g}) exceeds the sum of the other two ({:.4g}), so the potential has minima other than the goal; use more even stiffnesses",
              t->map.frame, ev[2], ev[0] + ev[1]),
          t->loc);
    } else {
      add(Level::kNote, Id::kOrientationAntipodes,
          fmt::format(
              "orientation of '{}': the rotations by 180 deg about the stiffness axes are unstable equilibria; the goal is the only minimum",
              t->map.frame),
          t->loc);
    }
  }
}

// Curves (`follow`): the energy bound on the tube, the equilibria.
void Analysis::curves() {
  for (const ir::Term* t : roles.curves) {
    const ir::Potential& p = t->potential;
    const double length = p.curve_arc[p.curve_arc.size() - 1];
    std::string message = fmt::format(
        "`follow {}`: a curve of {} points, {:.4g} m long, smallest radius of curvature R = {}; phi = 1/2 k d^2 + F^2/k (sqrt(1 + (k r / F)^2) - 1) with k = {:.4g} N/m towards the curve and a pull of at most F = {:.4g} N along it (r: the length left). grad phi = 0 needs d = 0 and r = 0, so within the tube d < R, where the closest point is unique, the curve's end is the only task-space equilibrium (in joint space Theorem 2's singularities add some, other terms stall points)",
        t->map.frame, p.curve_points.rows(), length,
        p.curve_radius >= natmo::kStraightRadius
            ? std::string("infinite (straight)")
            : fmt::format("{:.3g} m", p.curve_radius),
        p.tube_stiffness, p.pull);
    if (model && options.task_potential && compensated && damping_spd &&
        roles.expressions.empty()) {
      ArmData data(*model);
      forward_kinematics(*model, data, task.start);
      const Eigen::Vector3d y = natmo::map_point(t->map, data);
      const natmo::CurveProjection c =
          natmo::project_on_curve(p.curve, p.curve_arc, y);
      Eigen::VectorXd grad(dof);
      const double energy =
          options.task_potential(*model, task, task.start, grad);
      // E = 1/2 qd^T M qd + phi never rises and every term is >= 0, so
      // 1/2 k d^2 <= phi(q0) from rest.
      const double bound = std::sqrt(2.0 * std::max(0.0, energy) /
                                     (t->weight * p.tube_stiffness));
      message += fmt::format(
          "; from rest at the start ({:.3g} mm from the curve, {:.4g} m of it left) E = 1/2 qd^T M qd + phi never rises from phi(q0) = {:.4g} J, so the distance from the curve stays below sqrt(2 phi(q0) / k) = {:.3g} mm{}",
          1e3 * c.distance, std::max(0.0, length - c.s), energy, 1e3 * bound,
          bound < p.curve_radius
              ? ", inside R"
              : ": not inside R, so the closest point may jump (start nearer the curve, or raise k)");
    }
    add(Level::kNote, Id::kCurve, message, t->loc);
  }
}

// Obstacles: stall points.
void Analysis::obstacles() {
  if (!roles.obstacles.empty()) {
    const ir::Term& first = *roles.obstacles.front();
    long pairs = 0;
    for (const ir::Term* t : roles.obstacles) {
      pairs += t->map.is_selection() ? t->map.pair_count : 1;
    }
    const std::string what = fmt::format(
        "{} obstacle pair(s) (FIRAS, influence {:.3g} m): attraction and repulsion can balance away from the goal, so stall points (local minima) are possible",
        pairs, first.potential.rho0);
    if (task.replan.enabled) {
      add(Level::kNote, Id::kStall,
          what + fmt::format("; `on stall replan` ({}) handles them",
                             to_string(task.replan.planner)),
          first.loc);
    } else {
      add(Level::kAdvice, Id::kStall,
          what + "; add `on stall replan with rrtconnect within 2 s`",
          first.loc);
    }
  }
}

// Without gravity compensation: the sag at the goal.
void Analysis::gravity() {
  if (!compensated) {
    std::string message =
        "gravity is not compensated: the equilibrium is shifted from the goal by gravity (sag), and stability needs the goal stiffness to dominate the gravity torque";
    if (model && k1_spd) {
      ArmData data(*model);
      const Eigen::VectorXd g = natmo::gravity(*model, data, k1_goal);
      const Eigen::VectorXd sag = k1.llt().solve(g);
      message += fmt::format(
          "; at the goal the sag is about {} (largest joint offset, K1^-1 g(q*))",
          deg(sag.cwiseAbs().maxCoeff()));
    }
    add(Level::kWarning, Id::kSag, message + "; write `gravity compensate`");
  }
}

// The plant's payload: the steady-state error it leaves.
void Analysis::payload() {
  if (task.plant_payload && !adaptive) {
    const ir::PlantPayload& payload = *task.plant_payload;
    const double weight = payload.mass * (model ? model->gravity.norm() : 9.81);
    std::string message = fmt::format(
        "`plant payload`: the simulated arm carries {:.4g} kg at the tip that the law does not model, so gravity compensation misses its weight ({:.3g} N) and the arm settles where the goal's pull holds it: a steady-state error under gravity (a stall classified plant_mismatch), not the goal",
        payload.mass, weight);
    if (model && k1_spd && roles.point_goals.empty() &&
        roles.orientations.empty()) {
      try {
        // The rest configuration solves K1 (q - q*) = -g_payload(q),
        // g_payload = g_plant - g: fixed-point iteration from q*, whose first
        // step is the first-order estimate, kept if the iteration does not
        // settle.
        Payload plant_payload;
        plant_payload.mass = payload.mass;
        plant_payload.com = payload.com;
        plant_payload.inertia = payload.inertia;
        const ArmModel plant = with_payload(*model, plant_payload);
        ArmData data(*model), plant_data(plant);
        const Eigen::LLT<Eigen::MatrixXd> k1_llt(k1);
        auto rest_step = [&](const Eigen::VectorXd& q) -> Eigen::VectorXd {
          return k1_goal - k1_llt.solve(natmo::gravity(plant, plant_data, q) -
                                        natmo::gravity(*model, data, q));
        };
        const Eigen::VectorXd first_order = rest_step(k1_goal);
        Eigen::VectorXd q = first_order;
        bool settled = false;
        for (int step = 0; step < 200 && !settled; ++step) {
          const Eigen::VectorXd next = rest_step(q);
          settled = (next - q).cwiseAbs().maxCoeff() < 1e-10;
          q = next;
        }
        if (settled && q.allFinite()) {
          message += fmt::format(
              "; it rests where K1 (q - q*) = -g_payload(q), {} from the goal (largest joint offset)",
              deg((q - k1_goal).cwiseAbs().maxCoeff()));
        } else {
          message += fmt::format(
              "; at the goal the offset is about {} (largest joint offset, to first order: K1^-1 g_payload(q*))",
              deg((first_order - k1_goal).cwiseAbs().maxCoeff()));
        }
      } catch (const ModelError&) {
        // A tip on the fixed base: sema reports it.
      }
    } else if (!roles.point_goals.empty()) {
      const ir::Term& goal = *roles.point_goals.front();
      const Eigen::Vector3d g =
          model ? model->gravity : Eigen::Vector3d(0.0, 0.0, -9.81);
      const Eigen::Vector3d offset =
          goal.potential.stiffness.llt().solve(payload.mass * g);
      message += fmt::format(
          "; the goal on '{}' alone would hold it about {:.3g} m off (K^-1 m g)",
          goal.map.frame, offset.norm() / goal.weight);
    }
    add(Level::kWarning, Id::kPayload,
        message +
            "; the law cannot remove it (integral action or a model that includes the payload would)",
        payload.loc);
  }
}

// `gravity adaptive`: what the estimate's gradient law guarantees
// (docs/adaptive_gravity.md). With theta~ = theta_hat - theta,
//   V = 1/2 qd^T M qd + phi + lambda grad phi^T M qd + 1/2 theta~^T G^-1 theta~
// and theta_hat' = -G Y^T (qd + lambda grad phi), the theta~ terms of dV/dt
// cancel; near rest (Coriolis terms of third order dropped)
//   dV/dt <= -qd^T (K2 - lambda (H + K2^2 / 2)) qd - lambda/2 |grad phi|^2,
// negative when lambda < lambda_1 = min eig(K2, H + K2^2/2), and V is
// positive definite when lambda < lambda_2 = 1 / sqrt(max eig(H M)); H is
// phi's Hessian at the goal (K1 for joint goals).
void Analysis::adaptation() {
  if (!adaptive) return;
  const ir::GravityAdaptation& a = task.adaptation;
  std::string message = fmt::format(
      "`gravity adaptive`: the law compensates the arm's gravity and estimates a tip payload's, theta = [m, m c], by theta' = -G Y(q)^T (qd + lambda grad phi) with G = {:.4g}, lambda = {:.4g} rad/(N m s), projected onto the payloads of 0 <= m <= {:.4g} kg with the centre within |c| <= {:.4g} m of the tip. With the estimate's error as a state, V = E + lambda grad phi^T M qd + 1/2 theta~^T G^-1 theta~ does not rise near rest when lambda is small enough; then qd -> 0, grad phi -> 0 and Y(q*) theta~ -> 0: the goal is reached with the payload's gravity torque there matched (theta itself only along the directions Y(q*) sees)",
      a.rate, a.position_gain, a.mass_bound, a.com_bound);
  if (a.identification_rate > 0.0) {
    // The prediction-error term only adds -rho theta~^T G^-1 (W^T W +
    // eps)^-1 W^T W theta~ <= 0 to dV/dt where e = W theta~.
    message += fmt::format(
        "; besides, the model's inverse dynamics against the plant's measured motion show the error e = W theta~ (W the payload's dynamics regressor: its weight, inertia and Coriolis terms, so motion shows the COM's height along gravity that the weight at one pose hides), which the estimate fits at rho = {:.4g} /s in every direction W sees: that term only adds -rho theta~^T G^-1 (W^T W + eps I)^-1 W^T W theta~ <= 0 to dV/dt, {:.3g} per control period",
        a.identification_rate, a.identification_rate * options.control_period);
    if (a.identification_rate * options.control_period >= 1.0) {
      message += " (NOT below 1: the sampled fit overshoots)";
    }
  }
  Level level = Level::kNote;
  if (a.identification_rate * options.control_period >= 1.0)
    level = Level::kWarning;
  if (model && convex_only && damping_spd) {
    ArmData data(*model);
    const Eigen::MatrixXd m = natmo::mass_matrix(*model, data, k1_goal);
    const Eigen::MatrixXd& k2 = task.damping;
    const Eigen::MatrixXd b = k1 + 0.5 * k2 * k2;
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> decay(k2, b);
    const double lambda_decay = decay.eigenvalues().minCoeff();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> m_sqrt(m);
    const Eigen::MatrixXd root = m_sqrt.operatorSqrt();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> hm(root * k1 * root);
    const double lambda_definite = 1.0 / std::sqrt(hm.eigenvalues().maxCoeff());
    const double lambda_max = std::min(lambda_decay, lambda_definite);
    message += fmt::format(
        "; at the goal: lambda < {:.4g} (min eig(K2, K1 + K2^2/2) = {:.4g}, 1/sqrt(max eig(K1 M)) = {:.4g})",
        lambda_max, lambda_decay, lambda_definite);
    if (a.position_gain >= lambda_max) {
      level = Level::kWarning;
      message += fmt::format(
          " does NOT hold (lambda = {:.4g}): the decrease of V is not shown; raise the damping or lower the goal stiffness",
          a.position_gain);
    } else {
      message += " holds";
    }
    try {
      forward_kinematics(*model, data, k1_goal);
      Eigen::MatrixXd jacobian(6, dof), y(dof, kPayloadParameters);
      payload_gravity_regressor(*model, data, jacobian, y);
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> yy(y.transpose() * y);
      const double fast = yy.eigenvalues().maxCoeff();
      const double step =
          options.control_period * a.rate * a.position_gain * fast;
      message += fmt::format(
          "; the estimate's fastest quasi-static rate at the goal is G lambda max eig(Y^T Y) = {:.3g} /s (time constant {:.3g} s), {:.3g} per control period of {:.3g} s ({})",
          a.rate * a.position_gain * fast,
          1.0 / std::max(a.rate * a.position_gain * fast, 1e-300), step,
          options.control_period,
          step < 1.0
              ? "below 1: the sampled update does not overshoot"
              : "NOT below 1: the sampled update overshoots; lower the rate");
      if (step >= 1.0) level = Level::kWarning;
    } catch (const std::invalid_argument&) {
      // A tip on the fixed base: the law refuses the task.
    }
  } else {
    message +=
        "; the bound on lambda is computed for a joint-space goal with positive definite damping only: here it is not checked";
  }
  if (task.replan.enabled) {
    message +=
        "; while a replanned path is followed the estimate is held (the path's tracking law does not adapt)";
  }
  add(level, Id::kAdaptiveGravity, message, a.loc);
}

// The plant's hard stops.
void Analysis::stops() {
  if (task.plant_stops) {
    add(Level::kNote, Id::kStops,
        "`plant stops`: the simulated arm has hard stops at its joint limits; an impact or a held joint only removes energy, so the energy bound still holds, and a goal that pulls a joint past its limit ends held at the stop (a joint_limit stall)",
        *task.plant_stops);
  }
}

// The plant's friction: where the arm may stick.
void Analysis::friction() {
  if (task.plant_friction) {
    Eigen::VectorXd coulomb = Eigen::VectorXd::Zero(dof);
    if (model) {
      for (int j = 0; j < dof; ++j) {
        coulomb[j] = model->joints[j].coulomb_friction;
      }
    }
    if (model && (dof == 0 || coulomb.maxCoeff() <= 0.0)) {
      add(Level::kNote, Id::kFriction,
          "`plant friction`: the model's joints have viscous friction only, which adds to the damping: the energy falls faster and the theorems still hold",
          *task.plant_friction);
    } else {
      // The plant's Coulomb friction is smoothed (tanh below
      // PlantOptions::friction_smoothing), so it only dissipates: the
      // theorems hold for the simulated arm, but slowly near the goal.
      std::string message =
          "`plant friction`: the simulated arm has its model's viscous and Coulomb friction, which the law does not cancel; where the goal's pull is below the Coulomb friction a real arm sticks, short of the goal";
      if (model && k1_spd && roles.point_goals.empty() &&
          roles.orientations.empty()) {
        // At rest |(K1 (q - q*))_i| <= Fc_i for every joint i: a box in
        // K1 (q - q*), whose widest extent along joint j is
        // sum_i |K1^-1|_ji Fc_i.
        const Eigen::VectorXd reach = k1.inverse().cwiseAbs() * coulomb;
        int widest = 0;
        reach.maxCoeff(&widest);
        message += fmt::format(
            " (where |K1 (q - q*)| <= Fc: up to {} from the goal on {})",
            deg(reach[widest]), joint(widest));
      }
      add(Level::kWarning, Id::kFriction,
          message +
              "; the simulated friction is smoothed below 1e-3 rad/s, so there the arm creeps on to the goal, slowly, instead of sticking; a stiffer goal narrows that band",
          *task.plant_friction);
    }
  }
}

// Damping: zero, not positive definite, or too high or too low for
// the control period.
void Analysis::damping() {
  if (damping_zero) {
    add(Level::kWarning, Id::kZeroDamping,
        "zero damping: the energy is conserved and the arm never settles; give `damping` positive values",
        task.damping_loc);
  } else if (!damping_spd) {
    const double lambda = min_eigenvalue(task.damping);
    add(Level::kWarning, Id::kDampingNotSpd,
        fmt::format(
            "the damping K2 is not positive definite (smallest eigenvalue {:.4g}): {}",
            lambda,
            lambda < 0 ? "it injects energy, the motion can grow"
                       : "some motions are undamped and may oscillate forever"),
        task.damping_loc);
  } else if (model && dof > 0) {
    // The controller holds its torque over a control period T: a damping
    // torque -K2 qd_k held for T changes qd by -T M^-1 K2 qd_k, which
    // overshoots (the sign of qd flips and grows) where an eigenvalue of
    // T M^-1 K2 exceeds 2. The light wrist joints meet this first.
    const double period = options.control_period;
    ArmData data(*model);
    const Eigen::MatrixXd mass = natmo::mass_matrix(*model, data, task.start);
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> modes(
        task.damping, mass);
    if (modes.info() == Eigen::Success) {
      const double rate = modes.eigenvalues()[dof - 1];  // K2 / M, 1/s
      if (rate * period > 2.0) {
        int worst = 0;
        modes.eigenvectors().col(dof - 1).cwiseAbs().maxCoeff(&worst);
        add(Level::kWarning, Id::kSampledDamping,
            fmt::format(
                "the damping is too high for a {} ms control period: its fastest motion, mostly {}, decays at K2/M = {:.3g} 1/s, and a damping torque held for T overshoots where T K2/M > 2 (here {:.3g}): that joint chatters, the torque saturates and the energy rises; lower its damping below about 2 M_jj / T = {:.3g} {} (M_jj at the start), or run with a shorter --control-period",
                period * 1e3, joint(worst), rate, rate * period,
                2.0 * mass(worst, worst) / period,
                model->joints[worst].type == JointType::kPrismatic
                    ? "N s/m"
                    : "N m s/rad"),
            task.damping_loc);
      }
    }
    // A spring torque held for T feeds energy in each sample, which the
    // damping must take out: per mode the sampled loop is stable only while
    // K T / 2 < K2 (with the mass left out: it scales both sides).
    if (k1_spd) {
      int worst = -1;
      double excess = 1.0;
      for (int j = 0; j < dof; ++j) {
        const double ratio =
            k1(j, j) * period / 2.0 / std::max(task.damping(j, j), 1e-300);
        if (ratio >= excess) {
          excess = ratio;
          worst = j;
        }
      }
      if (worst >= 0) {
        add(Level::kWarning, Id::kSampledStiffness,
            fmt::format(
                "the goal stiffness is too high for its damping at a {} ms control period: on {}, K1 T / 2 = {:.3g} is above its damping {:.3g}, so the spring torque held for T feeds in more energy each sample than the damping takes out and the motion grows; raise that joint's damping above K1 T / 2, lower the stiffness, or run with a shorter --control-period",
                period * 1e3, joint(worst), k1(worst, worst) * period / 2.0,
                task.damping(worst, worst)),
            roles.joint_goals.front()->loc);
      }
    }
  }
}

// Torque limits: saturation, at the start when it can be evaluated.
void Analysis::torque_limits() {
  const bool limited = task.effort_limits.size() == dof &&
                       (task.effort_limits.array() < 1e299).any();
  if (limited) {
    std::string message =
        "the arm has torque limits: where the commanded torque saturates the theorems do not hold (the potential no longer decreases as designed)";
    if (model && options.task_potential) {
      const Eigen::VectorXd tau = start_torque();
      int worst = 0;
      double ratio = 0.0;
      for (int j = 0; j < dof; ++j) {
        const double r = std::abs(tau[j]) / task.effort_limits[j];
        if (r > ratio) {
          ratio = r;
          worst = j;
        }
      }
      if (ratio > 1.0) {
        message += fmt::format(
            "; at the start {} needs {:.4g} N m against a limit of {:.4g}: lower the stiffness or start closer to the goal",
            joint(worst), tau[worst], task.effort_limits[worst]);
        add(Level::kWarning, Id::kSaturation, message);
      } else {
        message += fmt::format(
            "; at the start the torques are within the limits (at most {:.0f}% on {}), the damping torque adds while moving",
            100.0 * ratio, joint(worst));
        add(Level::kNote, Id::kSaturation, message);
      }
    } else {
      add(Level::kNote, Id::kSaturation, message);
    }
  }
}

// The peak joint speed against the velocity limits (estimate_joint_speeds):
// a warning when the damped estimate exceeds a limit, a note otherwise.
void Analysis::speed_limits() {
  if (!model || !options.task_potential || model->dof() != dof) return;
  bool limited = false;
  for (const Joint& j : model->joints) limited |= j.velocity_limit < 1e299;
  if (!limited) return;
  const JointSpeedEstimate e =
      estimate_joint_speeds(task, *model, options.task_potential);
  if (e.damped.size() != dof) return;
  const bool energy = e.energy.size() == dof;
  std::string rows;
  int over = -1, may = -1;
  for (int j = 0; j < dof; ++j) {
    const double limit = model->joints[j].velocity_limit;
    if (!(limit < 1e299)) continue;
    rows += fmt::format("{}{} {}{:.3g} of {:.4g}", rows.empty() ? "" : ", ",
                        model->joints[j].name,
                        energy ? fmt::format("{:.3g} / ", e.energy[j]) : "",
                        e.damped[j], limit);
    if (e.damped[j] > limit && over < 0) over = j;
    if (energy && e.energy[j] > limit && may < 0) may = j;
  }
  const std::string what =
      energy
          ? "peak joint speed from the start, energy bound / damped estimate, against the velocity limit"
          : "peak joint speed from the start, damped estimate (no energy bound: gravity is not compensated or the plant carries a payload), against the velocity limit";
  std::string message = fmt::format("{} (rad/s or m/s): {}", what, rows);
  if (task.on_limit == ir::LimitAction::kGovern) {
    // The governor bends the command only where a limit binds, and its bend
    // adds no energy unless braking at the acceleration limits is too little
    // (a fast approach to a barrier): Theorem 1's argument holds elsewhere.
    message +=
        "; `on limit govern` keeps every joint within 99% of its velocity, acceleration and position limits by bending the command where one binds, and the bend adds no energy except where braking at the acceleration limits cannot take it all out (a fast approach to a barrier): elsewhere (and at rest near the goal, where nothing binds) Theorem 1's argument is unchanged";
    add(Level::kNote, Id::kSpeedLimit, message);
    return;
  }
  if (over >= 0) {
    message += fmt::format(
        "; {} would exceed its limit, and a run ends limit_exceeded (`on limit stop`): raise its damping, lower the stiffness, or write `on limit govern`",
        joint(over));
    add(Level::kWarning, Id::kSpeedLimit, message, task.damping_loc);
  } else if (may >= 0) {
    message += fmt::format(
        "; the energy bound allows {} past its limit, the damping should keep it below (`expect within limits` checks a run)",
        joint(may));
    add(Level::kNote, Id::kSpeedLimit, message);
  } else {
    message += "; within every limit";
    add(Level::kNote, Id::kSpeedLimit, message);
  }
}

// Joint-limit barriers, and a goal inside their margin.
void Analysis::barriers() {
  for (const ir::Term* t : roles.barriers) {
    std::string message = fmt::format(
        "joint-limit barrier (margin {}, gain {:.3g}): convex and zero away from the limits, it keeps the arm inside them",
        deg(t->potential.margin), t->potential.gain);
    if (k1_spd) {
      for (std::size_t i = 0; i < t->map.joints.size(); ++i) {
        const int j = t->map.joints[i];
        const double q = k1_goal[j];
        if (q - t->potential.lower[i] < t->potential.margin ||
            t->potential.upper[i] - q < t->potential.margin) {
          message += fmt::format(
              "; the goal of {} lies inside the margin, so the equilibrium moves off it",
              joint(j));
          break;
        }
      }
    }
    add(Level::kNote, Id::kBarrier, message, t->loc);
  }
}

// Expression potentials: smoothness, and the equilibrium they move.
void Analysis::expressions() {
  for (const ir::Term* t : roles.expressions) {
    if (t->map.expr.uses_non_smooth()) {
      add(Level::kWarning, Id::kNonSmooth,
          fmt::format(
              "potential '{}' uses abs, min or max: its gradient jumps where their arguments cross, which the theorems exclude (they need a smooth potential)",
              t->name),
          t->loc);
    }
    add(Level::kNote, Id::kExpression,
        fmt::format(
            "potential '{}' is added to the total: the goal stays an equilibrium only where its gradient vanishes",
            t->name),
        t->loc);
  }
}

// Expectations: what the theory says about them.
void Analysis::expectations() {
  for (const ir::Expectation& e : task.expectations) {
    const bool theorem1 = report.result == StabilityResult::kTheorem1;
    if (e.kind == ir::ExpectKind::kConverged && e.random_starts > 0) {
      if (theorem1) {
        add(Level::kNote, Id::kExpectSampled,
            fmt::format(
                "`{}`: Theorem 1 predicts that every one of the {} starts converges",
                e.text, e.random_starts),
            e.loc);
      } else {
        add(Level::kAdvice, Id::kExpectSampled,
            fmt::format(
                "`{}`: no theorem promises convergence from every start here (singular configurations, stall points, limits); some of the {} starts may stall",
                e.text, e.random_starts),
            e.loc);
      }
    } else if (e.kind == ir::ExpectKind::kConverged && task.plant_payload &&
               !adaptive) {
      add(Level::kWarning, Id::kExpectConvergedPayload,
          fmt::format(
              "`{}`: the plant's payload leaves a steady-state error, so the arm settles off the goal unless the tolerance is above that error",
              e.text),
          e.loc);
    } else if (e.kind == ir::ExpectKind::kStalled && theorem1 &&
               !task.replan.enabled) {
      add(Level::kWarning, Id::kExpectStalled,
          fmt::format(
              "`{}`: Theorem 1 says this task converges from every start, so it should not stall",
              e.text),
          e.loc);
    } else if (e.kind == ir::ExpectKind::kEnergyNonincreasing) {
      std::string message = fmt::format(
          "`{}`: the total energy (kinetic + potential) has the rate -qdot^T K2 qdot under continuous control; natmo test checks the largest rise per control sample, which the sampled-and-held torque and the integrator may cause",
          e.text);
      // Uncompensated gravity is part of the mechanical system: the run's
      // energy then includes its potential (EnergyWatch::gravity_included),
      // and that total has the same rate.
      if (!compensated) {
        message +=
            "; gravity is not compensated, so the energy checked includes gravity's potential, and that total has the same rate";
      }
      if (!damping_spd) {
        message += "; the damping is not positive definite, so it can rise";
        add(Level::kWarning, Id::kExpectEnergy, message, e.loc);
      } else {
        add(Level::kNote, Id::kExpectEnergy, message, e.loc);
      }
    } else if (e.kind == ir::ExpectKind::kMaxTorque && model &&
               options.task_potential) {
      const Eigen::VectorXd tau = start_torque();
      Eigen::Index worst = 0;
      const double peak = tau.size() ? tau.cwiseAbs().maxCoeff(&worst) : 0.0;
      if (peak > e.max_torque) {
        add(Level::kWarning, Id::kExpectTorque,
            fmt::format(
                "`{}`: already at the start {} needs {:.4g} N m; lower the stiffness or start closer to the goal",
                e.text, joint(static_cast<int>(worst)), peak),
            e.loc);
      }
    }
  }
}

// What the lowering noted (an avoid without pairs).
void Analysis::lowering_notes() {
  for (const std::string& note : task.notes) {
    add(Level::kNote, Id::kLowering, note);
  }
}

struct NamedAnalysis {
  const char* name;
  void (Analysis::*run)();
};

// The analyses, in the order their findings print.
constexpr NamedAnalysis kAnalyses[] = {
    {"result", &Analysis::result},
    {"speed_profile", &Analysis::speed_profile},
    {"singularities", &Analysis::singularities},
    {"orientations", &Analysis::orientations},
    {"curves", &Analysis::curves},
    {"obstacles", &Analysis::obstacles},
    {"gravity", &Analysis::gravity},
    {"payload", &Analysis::payload},
    {"adaptation", &Analysis::adaptation},
    {"stops", &Analysis::stops},
    {"friction", &Analysis::friction},
    {"damping", &Analysis::damping},
    {"torque_limits", &Analysis::torque_limits},
    {"speed_limits", &Analysis::speed_limits},
    {"barriers", &Analysis::barriers},
    {"expressions", &Analysis::expressions},
    {"expectations", &Analysis::expectations},
    {"lowering_notes", &Analysis::lowering_notes},
};

}  // namespace

JointSpeedEstimate estimate_joint_speeds(const ir::Task& task,
                                         const ArmModel& model,
                                         const TaskPotential& task_potential) {
  JointSpeedEstimate e;
  const int n = model.dof();
  if (!task_potential || task.start.size() != n || task.damping.rows() != n ||
      task.damping.cols() != n)
    return e;
  Eigen::VectorXd grad(n);
  e.potential = task_potential(model, task, task.start, grad);
  const Eigen::LDLT<Eigen::MatrixXd> damping(task.damping);
  if (damping.info() != Eigen::Success ||
      !(damping.vectorD().array() > 0).all())
    return e;
  e.damped = damping.solve(grad).cwiseAbs();
  // Round-off of a zero gradient entry reads as 0.
  const double floor = 1e-12 * std::max(1.0, e.damped.maxCoeff());
  for (Eigen::Index j = 0; j < n; ++j)
    if (e.damped[j] < floor) e.damped[j] = 0.0;
  if (task.gravity != ir::GravityMode::kCompensate || task.plant_payload)
    return e;
  ArmData data(model);
  const Eigen::MatrixXd inverse =
      natmo::mass_matrix(model, data, task.start).inverse();
  const double phi = std::max(e.potential, 0.0);
  e.energy = (2.0 * phi * inverse.diagonal().array()).sqrt().matrix();
  return e;
}

std::string_view to_string(StabilityResult result) {
  switch (result) {
    case StabilityResult::kTheorem1:
      return "Theorem 1";
    case StabilityResult::kTheorem2:
      return "Theorem 2";
    case StabilityResult::kNone:
      return "no theorem";
  }
  return "?";
}

bool StabilityReport::has(ir::FindingId id) const {
  for (const Finding& f : findings) {
    if (f.id == id) return true;
  }
  return false;
}

StabilityReport analyze(const ir::Task& task, const ArmModel* model,
                        const AnalysisOptions& options) {
  Analysis analysis(task, model, options);
  for (const NamedAnalysis& named : kAnalyses) (analysis.*named.run)();
  return std::move(analysis.report);
}

std::string to_text(const StabilityReport& report) {
  std::string out = fmt::format("task {}: {}\n", report.task, report.summary);
  for (const Finding& f : report.findings) {
    const char* label = f.severity == Level::kWarning  ? "warning"
                        : f.severity == Level::kAdvice ? "advice"
                                                       : "note";
    out += fmt::format("  {}: {}", label, f.message);
    if (f.loc.valid()) out += fmt::format(" [{}]", f.loc.str());
    out += "\n";
  }
  return out;
}

std::string explain(const ir::Task& task, const ArmModel* model,
                    const AnalysisOptions& options) {
  return to_text(analyze(task, model, options));
}

std::string explain(const ir::Program& program, const ArmModel* model,
                    const AnalysisOptions& options) {
  std::string out;
  for (const ir::Task& task : program.tasks)
    out += explain(task, model, options);
  return out;
}

std::string explain(const Compilation& compilation,
                    const AnalysisOptions& options) {
  try {
    return explain(lower(compilation), compilation.arm.get(), options);
  } catch (const LowerError& e) {
    return std::string(e.what()) + "\n";
  }
}

}  // namespace natmo::compiler
