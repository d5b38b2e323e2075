// The simulated plant and its monitors (see simulation.hpp).
#include "natmo/runtime/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <random>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/joint_stops.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/runtime/law.hpp"

namespace natmo {
namespace {

// How the arm left a path when the run ended on it.
ir::ReplanOutcome path_outcome(RunStatus status) {
  switch (status) {
    case RunStatus::kConverged:
      return ir::ReplanOutcome::kReached;
    case RunStatus::kStalled:
      return ir::ReplanOutcome::kStalled;
    case RunStatus::kCollided:
      return ir::ReplanOutcome::kCollided;
    case RunStatus::kTimeout:
      return ir::ReplanOutcome::kTimeout;
    case RunStatus::kDiverged:
      return ir::ReplanOutcome::kDiverged;
    case RunStatus::kInterrupted:
      return ir::ReplanOutcome::kInterrupted;
    case RunStatus::kFailed:
      return ir::ReplanOutcome::kFailed;
    case RunStatus::kPlannerTimeout:
      return ir::ReplanOutcome::kPlannerTimeout;
    case RunStatus::kNoIkSolution:
      return ir::ReplanOutcome::kNoIkSolution;
    case RunStatus::kStartInCollision:
      return ir::ReplanOutcome::kStartInCollision;
  }
  return ir::ReplanOutcome::kError;
}

// The outcome of a replan whose planning failed otherwise than by time-out,
// no IK solution or an invalid start.
ir::ReplanOutcome plan_failure_outcome(PlanStatus status) {
  switch (status) {
    case PlanStatus::kGoalInCollision:
      return ir::ReplanOutcome::kGoalInCollision;
    case PlanStatus::kUnknownPlanner:
      return ir::ReplanOutcome::kUnknownPlanner;
    case PlanStatus::kTimeout:
      return ir::ReplanOutcome::kPlannerTimeout;
    case PlanStatus::kNoIkSolution:
      return ir::ReplanOutcome::kNoIkSolution;
    case PlanStatus::kStartInCollision:
      return ir::ReplanOutcome::kStartInCollision;
    case PlanStatus::kSolved:
    case PlanStatus::kError:
      break;
  }
  return ir::ReplanOutcome::kError;
}

bool all_finite(const Eigen::VectorXd& v) { return v.allFinite(); }

std::string vector_text(const Eigen::VectorXd& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out += fmt::format("{}{:.6g}", i ? ", " : "", v[i]);
  }
  return out + "]";
}

}  // namespace

Payload task_payload(const ir::Task& task) {
  Payload payload;
  if (!task.plant_payload) return payload;
  payload.mass = task.plant_payload->mass;
  payload.com = task.plant_payload->com;
  payload.inertia = task.plant_payload->inertia;
  return payload;
}

void add_task_plant_features(const ir::Task& task, PlantOptions& plant) {
  if (task.plant_stops) plant.joint_stops = true;
  if (task.plant_friction) plant.friction = true;
}

// Everything the run loop needs, sized once.
struct Simulator::State {
  State(const ArmModel& model, const ir::Task& task, const ArmModel& plant,
        double no_progress_window, double slow_progress_window,
        double slow_progress_fraction)
      : law(model, task),
        goals(model, task),
        stall(task.stall, no_progress_window, slow_progress_window,
              slow_progress_fraction),
        plant_data(plant),
        stops(plant),
        rng(1) {}

  Law law;
  GoalMonitor goals;
  StallDetector stall;
  ArmData plant_data;
  JointStops stops;  // the plant's hard stops (PlantOptions::joint_stops)
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};

  // Continuous state and RK4 stages.
  Eigen::VectorXd q, qd, q_stage, qd_stage, qdd[4], dq[4];
  Eigen::VectorXd tau_hold, tau_total, friction, smoothing;
  Eigen::VectorXd q_sensed, qd_sensed, q_delayed, qd_delayed;
  bool have_delayed = false;
  Eigen::MatrixXd damping;

  // Penetration checks: the moving collision primitives grouped by body.
  struct Primitive {
    int index;
    Eigen::Vector3d center;  // in the body frame
    double bound;
  };
  struct Body {
    int body;
    Eigen::Vector3d center;  // in the body frame
    double bound;
    std::vector<Primitive> primitives;
  };
  std::vector<Body> bodies;
  std::vector<Solid> objects;
  std::vector<double> object_bound;
  std::vector<PreparedSolid> prepared;  // objects with their inverse poses
  std::vector<int>
      open_event;  // per (primitive, object): CollisionEvent index or -1
  std::vector<unsigned char> touched;  // scratch: pair penetrating this step
  int open_count = 0;                  // events still open

  // Replanning: the plan being followed (null: the task's own law drives)
  // and the term values it reports in the task's term order.
  std::unique_ptr<WaypointFollower> plan;
  Eigen::VectorXd term_values;
};

Simulator::Simulator(const ArmModel& model, const ir::Task& task,
                     SimulationOptions options)
    : model_(model), task_(task), options_(std::move(options)) {
  const SimulationOptions& o = options_;
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(o.dt)) {
    throw SimulationError(
        fmt::format("simulation: dt = {} s must be positive", o.dt));
  }
  if (!(o.duration >= 0.0) || !std::isfinite(o.duration)) {
    throw SimulationError(fmt::format(
        "simulation: duration = {} s must be zero or positive", o.duration));
  }
  if (!o.continuous_control) {
    if (!positive(o.control_period)) {
      throw SimulationError(
          fmt::format("simulation: the control period {} s must be positive",
                      o.control_period));
    }
    const double ratio = o.control_period / o.dt;
    if (ratio < 1.0 - 1e-9 ||
        std::abs(ratio - std::round(ratio)) > 1e-6 * ratio) {
      throw SimulationError(
          fmt::format("simulation: the control period {} s must be a whole "
                      "multiple of dt = {} s; "
                      "choose dt = {} s or a period of {} s",
                      o.control_period, o.dt,
                      o.control_period / std::max(1.0, std::ceil(ratio)),
                      o.dt * std::max(1.0, std::round(ratio))));
    }
  } else if (o.plant.encoder_resolution != 0.0 ||
             o.plant.velocity_noise != 0.0 || o.plant.delay) {
    throw SimulationError(
        "simulation: continuous control evaluates the law at every integration "
        "stage, "
        "so it cannot model encoder quantisation, velocity noise or delay; "
        "turn those "
        "off or use sampled control");
  }
  if (o.plant.encoder_resolution < 0.0 || o.plant.velocity_noise < 0.0 ||
      !std::isfinite(o.plant.encoder_resolution) ||
      !std::isfinite(o.plant.velocity_noise)) {
    throw SimulationError(
        "simulation: encoder resolution and velocity noise must be >= 0");
  }
  if (o.plant.friction && !positive(o.plant.friction_smoothing)) {
    throw SimulationError(
        fmt::format("simulation: friction smoothing {} must be positive",
                    o.plant.friction_smoothing));
  }
  if (task.replan.enabled) {
    const PathFollowOptions& r = o.follow;
    if (!positive(r.funnel_distance) || !positive(r.funnel_speed) ||
        !positive(r.final_distance) || !positive(r.waypoint_timeout)) {
      throw SimulationError(
          "replan options: funnel distance and speed, final distance and "
          "waypoint timeout must be positive");
    }
    if (!o.replanner) {
      throw SimulationError(fmt::format(
          "task '{}' replans on stall (`on stall replan`) but the simulator "
          "has no planner: set SimulationOptions::replanner "
          "(natmo::make_replanner of natmo::planning)",
          task.name));
    }
    if (task.replan.attempts < 1 || !positive(task.replan.time)) {
      throw SimulationError(fmt::format(
          "task '{}': `on stall replan` needs attempts >= 1 and a positive "
          "planning time (got {} attempts, {} s)",
          task.name, task.replan.attempts, task.replan.time));
    }
  }
  if (o.log_every < 0) {
    throw SimulationError(
        fmt::format("simulation: log_every = {} must be >= 0", o.log_every));
  }
  if (task.start.size() == model.dof() && !task.start.allFinite()) {
    throw SimulationError(
        fmt::format("task '{}': the start configuration {} is not finite",
                    task.name, vector_text(task.start)));
  }
  try {
    plant_model_ = with_payload(model, o.plant.payload);
  } catch (const ModelError& e) {
    throw SimulationError(e.what());
  }
  // The no-progress and slow-progress watches serve replanning: without
  // `on stall replan` a stall ends the run, and it should be declared at
  // rest, where it is classified best.
  const bool replan = task.replan.enabled;
  state_ = std::make_unique<State>(
      model, task, plant_model_, replan ? o.no_progress_window : 0.0,
      replan ? o.slow_progress_window : 0.0, o.slow_progress_fraction);
  State& s = *state_;

  const int n = model.dof();
  for (auto* v :
       {&s.q, &s.qd, &s.q_stage, &s.qd_stage, &s.tau_hold, &s.tau_total,
        &s.friction, &s.q_sensed, &s.qd_sensed, &s.q_delayed, &s.qd_delayed}) {
    v->setZero(n);
  }
  for (int k = 0; k < 4; ++k) {
    s.qdd[k].setZero(n);
    s.dq[k].setZero(n);
  }
  s.damping =
      task.damping.size() == 0 ? Eigen::MatrixXd::Zero(n, n) : task.damping;

  // Robot primitives on moving bodies (the fixed base cannot move into
  // anything, so a base overlapping e.g. its table is not reported).
  for (int c = 0; c < static_cast<int>(model.collisions.size()); ++c) {
    const CollisionShape& shape = model.collisions[c];
    if (shape.body < 0) continue;
    auto body = std::find_if(
        s.bodies.begin(), s.bodies.end(),
        [&](const State::Body& b) { return b.body == shape.body; });
    if (body == s.bodies.end()) {
      s.bodies.push_back({shape.body, Eigen::Vector3d::Zero(), 0.0, {}});
      body = s.bodies.end() - 1;
    }
    const double bound =
        Solid::placed(shape, Eigen::Isometry3d::Identity()).bounding_radius();
    body->primitives.push_back({c, shape.origin.translation(), bound});
  }
  for (State::Body& body : s.bodies) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : body.primitives) mean += p.center;
    mean /= static_cast<double>(body.primitives.size());
    double bound = 0.0;
    for (const auto& p : body.primitives) {
      bound = std::max(bound, (p.center - mean).norm() + p.bound);
    }
    body.center = mean;
    body.bound = bound;
  }
  for (const ir::SceneObject& object : task.objects) {
    s.objects.push_back(scene_solid(object));
    s.object_bound.push_back(s.objects.back().bounding_radius());
    s.prepared.emplace_back(s.objects.back());
  }
  s.open_event.assign(model.collisions.size() * task.objects.size(), -1);
  s.touched.assign(s.open_event.size(), 0);
  s.term_values.setZero(static_cast<Eigen::Index>(task.terms.size()));
  s.law.set_scaled_saturation(o.scaled_saturation);
  if (o.goal_influence_cap > 0.0) {
    const Eigen::VectorXd goal = full_joint_goal(model, task);
    if (goal.size() == n) s.law.cap_influence_at(goal, o.goal_influence_cap);
    // And at the start: a barrier already pushing at t = 0 kicks the light
    // wrist links before the goal's pull has built up any motion.
    if (task.start.size() == n)
      s.law.cap_influence_at(task.start, o.goal_influence_cap);
  }
}

Simulator::~Simulator() = default;

RunResult Simulator::run(const std::function<bool(const Sample&)>& on_sample) {
  struct Adapter : RunObserver {
    const std::function<bool(const Sample&)>& callback;
    bool stop = false;
    explicit Adapter(const std::function<bool(const Sample&)>& c)
        : callback(c) {}
    void on_sample(const Sample& sample) override {
      if (callback && !callback(sample)) stop = true;
    }
    bool interrupt_requested() override { return stop; }
  } adapter(on_sample);
  return run(&adapter);
}

RunResult Simulator::run(RunObserver* observer) {
  const auto wall_start = std::chrono::steady_clock::now();
  const SimulationOptions& o = options_;
  State& s = *state_;
  const ArmModel& plant = plant_model_;
  const int n = model_.dof();
  const double dt = o.dt;
  const bool rk4 = o.integrator == Integrator::kRk4;
  const bool continuous = o.continuous_control;
  const bool sensing_exact = o.plant.encoder_resolution == 0.0 &&
                             o.plant.velocity_noise == 0.0 && !o.plant.delay;
  const bool gravity_included = task_.gravity == ir::GravityMode::kNone;
  const long substeps =
      continuous ? 1 : std::max(1L, std::lround(o.control_period / o.dt));
  const long total_steps = std::lround(o.duration / dt);

  RunResult result;
  result.energy.gravity_included = gravity_included;
  s.q = task_.start;
  s.qd.setZero();
  s.have_delayed = false;
  s.rng.seed(o.seed);
  s.normal.reset();
  s.stall.reset();
  std::fill(s.open_event.begin(), s.open_event.end(), -1);
  std::fill(s.touched.begin(), s.touched.end(), 0);
  s.open_count = 0;
  s.plan.reset();
  // The law driving the arm: the task's, or the current waypoint's while a
  // replanned path is followed.
  Law* law = &s.law;
  bool law_switched = false;  // the potential jumped: skip one energy step

  // Friction smoothing per joint: v_s, raised where c / (v_s M_jj) would
  // make the step too stiff for the explicit integrator.
  if (o.plant.friction) {
    s.smoothing.setConstant(n, o.plant.friction_smoothing);
    const Eigen::MatrixXd& mass = mass_matrix(plant, s.plant_data, s.q);
    for (int j = 0; j < n; ++j) {
      const double stiff = plant.joints[j].coulomb_friction * dt / mass(j, j);
      s.smoothing[j] = std::max(s.smoothing[j], stiff);
    }
    result.friction_smoothing = s.smoothing;
  }

  auto friction_into = [&](const Eigen::VectorXd& qd, Eigen::VectorXd& out) {
    for (int j = 0; j < n; ++j) {
      const Joint& joint = plant.joints[j];
      out[j] = -joint.viscous_friction * qd[j] -
               joint.coulomb_friction * std::tanh(qd[j] / s.smoothing[j]);
    }
  };

  // qdd of the plant at (q, qd) under the command `tau`.
  auto acceleration = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                          const Eigen::VectorXd& tau, Eigen::VectorXd& qdd) {
    if (o.plant.friction) {
      friction_into(qd, s.friction);
      s.tau_total = tau + s.friction;
      qdd = forward_dynamics(plant, s.plant_data, q, qd, s.tau_total);
    } else {
      qdd = forward_dynamics(plant, s.plant_data, q, qd, tau);
    }
    if (o.plant.joint_stops) {
      s.stops.constrain_acceleration(plant, s.plant_data, q, qd, qdd);
    }
  };
  auto stage_torque = [&](const Eigen::VectorXd& q,
                          const Eigen::VectorXd& qd) -> const Eigen::VectorXd& {
    if (!continuous) return s.tau_hold;
    s.tau_total = law->torque(q, qd);
    if (law->saturated()) ++result.saturated_samples;
    s.tau_hold = s.tau_total;
    return s.tau_hold;
  };

  bool stop = false;
  double t = 0.0;
  std::exception_ptr observer_error;
  auto end_run = [&](RunStatus status) {
    result.status = status;
    stop = true;
  };
  auto diverge = [&](std::string reason) {
    Divergence d;
    d.t = t;
    d.reason = std::move(reason);
    d.q = s.q;
    d.qd = s.qd;
    result.divergence = std::move(d);
    end_run(RunStatus::kDiverged);
  };

  // One control sample at the current (t, q, qd): the command, the energy,
  // the goal errors. Leaves the law's data at the true q.
  double potential = 0.0, kinetic = 0.0, energy = 0.0, previous_energy = 0.0;
  bool first_sample = true;
  long since_log = 0;
  bool last_logged = false;
  auto control_sample = [&]() {
    if (sensing_exact) {
      s.tau_hold = law->torque(s.q, s.qd);
    } else {
      for (int j = 0; j < n; ++j) {
        const double r = o.plant.encoder_resolution;
        s.q_sensed[j] = r > 0.0 ? r * std::round(s.q[j] / r) : s.q[j];
        s.qd_sensed[j] =
            s.qd[j] +
            o.plant.velocity_noise *
                (o.plant.velocity_noise > 0.0 ? s.normal(s.rng) : 0.0);
      }
      if (o.plant.delay) {
        if (!s.have_delayed) {
          s.q_delayed = s.q_sensed;
          s.qd_delayed = s.qd_sensed;
          s.have_delayed = true;
        }
        s.q_delayed.swap(s.q_sensed);  // use the previous, keep this one
        s.qd_delayed.swap(s.qd_sensed);
      }
      s.tau_hold = law->torque(s.q_sensed, s.qd_sensed);
    }
    ++result.control_samples;
    if (law->saturated()) ++result.saturated_samples;
    potential = sensing_exact ? law->potential() : law->evaluate(s.q);
    kinetic = kinetic_energy(plant, s.plant_data, s.q, s.qd);
    energy = potential + kinetic;
    if (gravity_included) energy += gravity_potential(plant, s.plant_data, s.q);
    s.goals.update(law->data(), s.q);

    EnergyWatch& e = result.energy;
    if (first_sample) {
      e.initial = energy;
      e.max_increase = -std::numeric_limits<double>::infinity();
      first_sample = false;
    } else if (law_switched) {
      // A new waypoint law: its potential differs by a constant and more;
      // that jump is not the dynamics adding energy.
      law_switched = false;
    } else {
      const double increase = energy - previous_energy;
      if (increase > e.max_increase) {
        e.max_increase = increase;
        e.max_increase_time = t;
      }
    }
    e.max_deviation = std::max(e.max_deviation, std::abs(energy - e.initial));
    e.final = energy;
    previous_energy = energy;
  };

  auto log_sample = [&]() {
    if (!observer || o.log_every == 0) return;
    const Eigen::VectorXd* term_values = &s.law.term_values();
    std::string_view mode = "law";
    if (s.plan) {
      // The waypoint law's terms, back in the task's order (its goals are
      // not active while the plan drives: 0).
      const std::vector<int>& term_of = s.plan->term_of();
      const Eigen::VectorXd& values = law->term_values();
      s.term_values.setZero();
      for (size_t i = 0; i < term_of.size(); ++i) {
        if (term_of[i] >= 0) s.term_values[term_of[i]] = values[i];
      }
      term_values = &s.term_values;
      mode = s.plan->mode();
    }
    const Sample sample{
        t,       s.q,    s.qd, s.tau_hold,   potential,
        kinetic, energy, mode, *term_values, law->object_values()};
    try {
      observer->on_sample(sample);
    } catch (...) {
      // The observer's own failure (e.g. a full disk) is not numerical
      // trouble: end the loop and hand it back to the caller unchanged.
      observer_error = std::current_exception();
      stop = true;
    }
    ++result.logged_samples;
  };

  // Penetration of scene objects at the current q; `poses` hold the body
  // poses there. Returns true when a new penetration started.
  auto check_penetration = [&](const std::vector<Eigen::Isometry3d>& poses) {
    if (s.objects.empty()) return false;
    bool started = false;
    const int objects = static_cast<int>(s.objects.size());
    for (const State::Body& body : s.bodies) {
      const Eigen::Isometry3d& pose = poses[body.body];
      const Eigen::Vector3d body_center = pose * body.center;
      for (int k = 0; k < objects; ++k) {
        const Eigen::Vector3d object_center = s.objects[k].center();
        const double reach = body.bound + s.object_bound[k];
        if ((body_center - object_center).squaredNorm() >= reach * reach)
          continue;
        // Then the body's and each primitive's bounding ball against the
        // object itself, in the object's frame (no witness points): a ball
        // farther away than its radius holds nothing that penetrates.
        const PreparedSolid& prepared = s.prepared[k];
        if (prepared.outside_distance(prepared.to_local(body_center)) >
            body.bound) {
          continue;
        }
        const Eigen::Matrix3d rotation =
            prepared.rotation_to_local() * pose.linear();
        const Eigen::Vector3d offset = prepared.to_local(pose.translation());
        for (const State::Primitive& p : body.primitives) {
          if (prepared.outside_distance(rotation * p.center + offset) >
              p.bound) {
            continue;
          }
          const Solid solid = Solid::placed(model_.collisions[p.index], pose);
          const double distance = natmo::distance(solid, s.objects[k]).distance;
          if (!(distance < 0.0)) continue;
          const size_t pair = static_cast<size_t>(p.index) * objects + k;
          s.touched[pair] = 1;
          int& open = s.open_event[pair];
          if (open < 0) {
            ++s.open_count;
            CollisionEvent event;
            event.t = t;
            event.collision = p.index;
            event.link = model_.collisions[p.index].link;
            event.object = k;
            event.object_name = task_.objects[k].name;
            event.depth = -distance;
            open = static_cast<int>(result.collisions.size());
            result.collisions.push_back(std::move(event));
            started = true;
          } else {
            CollisionEvent& event = result.collisions[open];
            event.depth = std::max(event.depth, -distance);
          }
        }
      }
    }
    // Close the events of pairs that came apart (only when some are open).
    if (s.open_count > 0) {
      for (size_t pair = 0; pair < s.open_event.size(); ++pair) {
        if (s.open_event[pair] >= 0 && !s.touched[pair]) {
          result.collisions[s.open_event[pair]].end_time = t;
          s.open_event[pair] = -1;
          --s.open_count;
        }
        s.touched[pair] = 0;
      }
    }
    return started;
  };

  // Replanning (`on stall replan`). A stall of the task's law, or a plan
  // whose waypoint was not reached in time, plans again from the current q
  // while replans remain; a planning failure ends the run with its status.
  // Allocates (once per replan), never between replans.
  // A std::function: a planner time-out tries again by calling it anew.
  std::function<void(StallClass, const std::string&)> replan;
  replan = [&](StallClass cause, const std::string& why) {
    const int index = static_cast<int>(result.replans.size()) + 1;
    const ir::ReplanSettings& settings = task_.replan;
    if (index > settings.attempts) {
      result.failure = fmt::format(
          "{} after {} replan{} (the task allows {}); raise `attempts`, "
          "move the start or the obstacles",
          why, settings.attempts, settings.attempts == 1 ? "" : "s",
          settings.attempts);
      end_run(RunStatus::kFailed);
      return;
    }
    ReplanEvent event;
    event.index = index;
    event.t = t;
    event.cause = cause;
    event.planner = settings.planner;
    // Distinct, reproducible streams per replan.
    const std::uint64_t ik_seed = o.seed * 1000003u + 7919u * index;
    const std::uint64_t planner_seed = o.seed + static_cast<unsigned>(index);
    ReplanPlan plan =
        o.replanner->plan(model_, task_, s.q, ik_seed, planner_seed);
    event.status = plan.status;
    event.planning_time = plan.planning_time;
    event.ik_time = plan.ik_time;
    event.simplify_time = plan.simplify_time;
    event.ik_solutions = plan.ik_solutions;
    if (plan.status == PlanStatus::kSolved) {
      std::vector<Eigen::VectorXd> waypoints(plan.path.begin() + 1,
                                             plan.path.end());
      if (waypoints.empty()) waypoints.push_back(plan.path.back());
      event.path_length = plan.length;
      event.waypoints = static_cast<int>(waypoints.size());
      event.message = fmt::format(
          "{}: planned {} waypoint{} ({:.3f} rad, clearance {:.1f} mm) in "
          "{:.1f} ms",
          why, waypoints.size(), waypoints.size() == 1 ? "" : "s", plan.length,
          1e3 * plan.margin, 1e3 * plan.planning_time);
      event.start_offset = plan.start_offset;
      if (plan.start_offset > 0.0) {
        event.message += fmt::format(
            ", from a valid configuration {:.3f} rad away (the stalled one "
            "is not valid: {})",
            plan.start_offset, plan.start_contact);
      }
      s.plan = std::make_unique<WaypointFollower>(
          model_, task_, waypoints, waypoint_stiffness(model_, task_, s.q),
          index, o.follow, t, plan.guard);
      if (o.goal_influence_cap > 0.0)
        s.plan->cap_influence(s.q, o.goal_influence_cap);
      s.plan->set_scaled_saturation(o.scaled_saturation);
      law = &s.plan->law();
      law_switched = true;
      result.replans.push_back(std::move(event));
      return;
    }
    if (plan.status == PlanStatus::kTimeout && index < settings.attempts) {
      // Another attempt, with the next seed: a sampling planner that timed
      // out once may well succeed on a second draw.
      event.outcome = ir::ReplanOutcome::kPlannerTimeout;
      event.end_time = t;
      event.message = plan.message;
      result.replans.push_back(std::move(event));
      replan(cause, why);
      return;
    }
    RunStatus status = RunStatus::kFailed;
    switch (plan.status) {
      case PlanStatus::kTimeout:
        status = RunStatus::kPlannerTimeout;
        event.outcome = ir::ReplanOutcome::kPlannerTimeout;
        break;
      case PlanStatus::kNoIkSolution:
        status = RunStatus::kNoIkSolution;
        event.outcome = ir::ReplanOutcome::kNoIkSolution;
        break;
      case PlanStatus::kStartInCollision:
        status = RunStatus::kStartInCollision;
        event.outcome = ir::ReplanOutcome::kStartInCollision;
        break;
      default:
        event.outcome = plan_failure_outcome(plan.status);
        break;
    }
    event.end_time = t;
    event.message = plan.message;
    result.failure = fmt::format("replan {} at t = {:.3f} s ({}): {}", index, t,
                                 to_string(settings.planner), plan.message);
    if (plan.status == PlanStatus::kTimeout && index > 1)
      result.failure += fmt::format(" (all {} attempts timed out)", index);
    result.replans.push_back(std::move(event));
    end_run(status);
  };

  // One control sample on a plan: switch waypoints in their funnels, hand
  // back to the task's law after the last, replan when one times out.
  auto follow_plan = [&]() {
    WaypointFollower& plan = *s.plan;
    switch (plan.update(t, s.q, s.qd)) {
      case WaypointFollower::Step::kFollowing:
        return;
      case WaypointFollower::Step::kSwitched:
        law = &plan.law();
        law_switched = true;
        return;
      case WaypointFollower::Step::kArrived: {
        ReplanEvent& event = result.replans.back();
        event.outcome = ir::ReplanOutcome::kReached;
        event.end_time = t;
        law = &s.law;
        law_switched = true;
        s.stall.reset();
        s.plan.reset();
        return;
      }
      case WaypointFollower::Step::kTimedOut: {
        ReplanEvent& event = result.replans.back();
        const int k = plan.current();
        const std::string why = fmt::format(
            "plan {} stalled: waypoint {} of {} not reached within {} s "
            "(||q - q_{}|| = {:.3g} rad)",
            event.index, k + 1, plan.size(), o.follow.waypoint_timeout, k + 1,
            (s.q - plan.waypoint(k)).norm());
        event.outcome = ir::ReplanOutcome::kStalled;
        event.end_time = t;
        event.message += "; " + why;
        law = &s.law;
        law_switched = true;
        s.stall.reset();
        s.plan.reset();
        replan(StallClass::kUnclassified, why);
        return;
      }
    }
  };

  // Decisions after a control sample: collision, convergence, stall, log.
  // control_sample() left the law's body poses at the true q: the
  // penetration check reuses them.
  auto after_sample = [&]() {
    if (check_penetration(law->data().body_pose) && o.stop_on_collision) {
      end_run(RunStatus::kCollided);
    }
    const double speed = s.qd.norm();
    const bool goals_met = s.goals.all_met();
    if (!stop && goals_met && speed < o.convergence_speed) {
      if (!result.time_to_converge) result.time_to_converge = t;
      if (o.stop_at_convergence) end_run(RunStatus::kConverged);
    }
    // PathFollowOptions::plan_at_start (natmo bench mbm --mode plan): plan once
    // before the first move, then follow the path as after a stall.
    if (!stop && o.follow.plan_at_start && task_.replan.enabled &&
        result.replans.empty() && !s.plan) {
      replan(StallClass::kUnclassified, "planned from the start");
    }
    if (!stop && s.plan) {
      follow_plan();
    } else if (!stop && s.stall.update(t, speed, potential, goals_met)) {
      if (s.goals.empty()) {
        // Nothing to reach: at rest with no progress is the end state.
        if (!result.time_to_converge) result.time_to_converge = t;
        if (o.stop_at_convergence) end_run(RunStatus::kConverged);
      } else {
        StallEvent event;
        event.t = t;
        event.window_start = s.stall.window_start();
        event.speed = speed;
        event.progress = s.stall.last_progress();
        event.q = s.q;
        event.diagnosis = classify_stall(s.law, s.goals, s.q, o.classifier);
        result.stalls.push_back(std::move(event));
        if (task_.replan.enabled) {
          replan(
              result.stalls.back().diagnosis.kind,
              fmt::format("stalled ({}) at t = {:.3f} s",
                          to_string(result.stalls.back().diagnosis.kind), t));
        } else if (o.stop_on_stall) {
          end_run(RunStatus::kStalled);
        }
      }
    }
    last_logged = false;
    if (o.log_every > 0 && (since_log++ % o.log_every == 0 || stop)) {
      log_sample();
      last_logged = true;
    }
    if (!stop && observer && observer->interrupt_requested()) {
      end_run(RunStatus::kInterrupted);
    }
  };

  auto state_trouble = [&]() -> bool {
    if (!all_finite(s.q) || !all_finite(s.qd)) {
      diverge("the state became non-finite (NaN or infinity)");
      return true;
    }
    const double top = s.qd.cwiseAbs().maxCoeff();
    if (top > o.max_joint_speed) {
      int j = 0;
      s.qd.cwiseAbs().maxCoeff(&j);
      diverge(fmt::format(
          "joint '{}' reached {:.3g} rad/s, beyond the blow-up bound {:.3g} "
          "rad/s; reduce dt or the gains",
          model_.joints[j].name, top, o.max_joint_speed));
      return true;
    }
    return false;
  };

  long step = 0;
  try {
    // t = 0.
    control_sample();
    if (!all_finite(s.tau_hold)) {
      diverge(fmt::format("the law's torque is not finite at the start {}",
                          vector_text(s.q)));
    } else {
      after_sample();
    }
    for (; !stop && step < total_steps; ++step) {
      const double h = dt;
      if (rk4) {
        // Stage 1 at (q, qd): with continuous control the sample's torque.
        acceleration(s.q, s.qd, s.tau_hold, s.qdd[0]);
        s.dq[0] = s.qd;
        s.q_stage = s.q + (0.5 * h) * s.dq[0];
        s.qd_stage = s.qd + (0.5 * h) * s.qdd[0];
        s.dq[1] = s.qd_stage;
        acceleration(s.q_stage, s.qd_stage, stage_torque(s.q_stage, s.qd_stage),
                     s.qdd[1]);
        s.q_stage = s.q + (0.5 * h) * s.dq[1];
        s.qd_stage = s.qd + (0.5 * h) * s.qdd[1];
        s.dq[2] = s.qd_stage;
        acceleration(s.q_stage, s.qd_stage, stage_torque(s.q_stage, s.qd_stage),
                     s.qdd[2]);
        s.q_stage = s.q + h * s.dq[2];
        s.qd_stage = s.qd + h * s.qdd[2];
        s.dq[3] = s.qd_stage;
        acceleration(s.q_stage, s.qd_stage, stage_torque(s.q_stage, s.qd_stage),
                     s.qdd[3]);
        s.q += (h / 6.0) * (s.dq[0] + 2.0 * s.dq[1] + 2.0 * s.dq[2] + s.dq[3]);
        s.qd +=
            (h / 6.0) * (s.qdd[0] + 2.0 * s.qdd[1] + 2.0 * s.qdd[2] + s.qdd[3]);
      } else {
        // Semi-implicit (symplectic) Euler: velocity first, then position.
        acceleration(s.q, s.qd, s.tau_hold, s.qdd[0]);
        s.qd += h * s.qdd[0];
        s.q += h * s.qd;
      }
      t = static_cast<double>(step + 1) * dt;
      ++result.steps;
      if (state_trouble()) break;
      if (o.plant.joint_stops &&
          s.stops.clamp_and_impact(plant, s.plant_data, s.q, s.qd)) {
        ++result.stop_hits;
      }

      const bool sample_due =
          continuous || (step + 1) % substeps == 0 || step + 1 == total_steps;
      if (sample_due) {
        control_sample();
        if (!all_finite(s.tau_hold)) {
          diverge(fmt::format("the law's torque became non-finite at q = {}",
                              vector_text(s.q)));
          break;
        }
        after_sample();
      } else {
        forward_kinematics(plant, s.plant_data, s.q);
        if (check_penetration(s.plant_data.body_pose) && o.stop_on_collision) {
          end_run(RunStatus::kCollided);
          control_sample();  // so that the last logged line is this state
          last_logged = false;
        }
      }
    }
  } catch (const std::domain_error& error) {
    diverge(fmt::format("the dynamics failed: {}", error.what()));
  } catch (const std::runtime_error& error) {
    diverge(fmt::format("numerical failure: {}", error.what()));
  }

  if (!stop) {
    // The duration elapsed.
    result.status = result.time_to_converge && s.goals.all_met()
                        ? RunStatus::kConverged
                        : RunStatus::kTimeout;
  }
  // The last state ends the trajectory, unless it is the diverged one (the
  // trajectory never holds a non-finite or blown-up line).
  if (result.status != RunStatus::kDiverged && !last_logged && !observer_error)
    log_sample();
  if (observer_error) std::rethrow_exception(observer_error);

  if (s.plan && !result.replans.empty()) {
    // The run ended while following a plan.
    ReplanEvent& event = result.replans.back();
    event.outcome = path_outcome(result.status);
    if (result.status == RunStatus::kConverged) event.end_time = t;
  }
  result.end_time = t;
  result.final_q = s.q;
  result.final_qd = s.qd;
  result.final_speed = s.qd.norm();
  result.final_errors = s.goals.errors();

  EnergyWatch& e = result.energy;
  if (result.control_samples <= 1) e.max_increase = 0.0;
  const double scale = std::max(std::abs(e.initial), EnergyWatch::kEnergyFloor);
  e.max_increase_relative = e.max_increase / scale;
  e.max_deviation_relative = e.max_deviation / scale;
  std::vector<std::string> why;
  if (o.plant.payload.mass != 0.0)
    why.push_back("the plant carries a payload the law does not know");
  if (o.plant.friction) why.push_back("the plant has friction");
  if (!sensing_exact)
    why.push_back("the controller senses a quantised, noisy or delayed state");
  if (!continuous) {
    why.push_back(
        "the command is held between control samples (zero-order hold), so E "
        "may rise by "
        "O(dt) per sample");
  }
  if (result.saturated_samples > 0)
    why.push_back("the command saturated at effort limits");
  if (result.stop_hits > 0)
    why.push_back("a joint was held at a hard stop (its limit)");
  if (!result.replans.empty())
    why.push_back(
        "replanning switched the potential between waypoint laws (the jumps "
        "are not counted)");
  e.exact = why.empty();
  for (size_t i = 0; i < why.size(); ++i) e.note += (i ? "; " : "") + why[i];

  result.wall_seconds = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - wall_start)
                            .count();
  return result;
}

}  // namespace natmo
