// The simulated plant and its monitors (see simulation.hpp).
#include "natmo/runtime/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <random>

#include "natmo/model/broad_phase.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/model/joint_stops.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/scene_geometry.hpp"
#include "natmo/runtime/law.hpp"

namespace natmo {
namespace {

// The run's `on limit`: the options' when set, else the task's.
ir::LimitAction limit_action(const SimulationOptions& o, const ir::Task& task) {
  return o.on_limit.value_or(task.on_limit);
}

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
    case RunStatus::kLimitExceeded:
      return ir::ReplanOutcome::kLimitExceeded;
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
    case PlanStatus::kInterrupted:
      return ir::ReplanOutcome::kInterrupted;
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

std::string control_period_problem(double control_period, double dt) {
  const double ratio = control_period / dt;
  if (ratio < 1.0 - 1e-9 ||
      std::abs(ratio - std::round(ratio)) > 1e-6 * ratio) {
    return fmt::format(
        "the control period {} s must be a whole multiple of dt = {} s; choose dt = {} s or a period of {} s",
        control_period, dt, control_period / std::max(1.0, std::ceil(ratio)),
        dt * std::max(1.0, std::round(ratio)));
  }
  return "";
}

namespace {

// Throws SimulationError for options the run cannot honour.
void check_options(const ArmModel& model, const ir::Task& task,
                   const SimulationOptions& o) {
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
    const std::string problem = control_period_problem(o.control_period, o.dt);
    if (!problem.empty()) throw SimulationError("simulation: " + problem);
  } else if (o.plant.encoder_resolution != 0.0 ||
             o.plant.velocity_noise != 0.0 || o.plant.delay) {
    throw SimulationError(
        "simulation: continuous control evaluates the law at every integration stage, so it cannot model encoder quantisation, velocity noise or delay; turn those off or use sampled control");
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
    if (!positive(r.limit_fraction) || r.limit_fraction > 1.0 ||
        !positive(r.tracking_frequency) || !positive(r.lag_slow) ||
        !(r.lag_stop > r.lag_slow) || !positive(r.hold_timeout) ||
        !positive(r.final_distance) || !positive(r.final_speed) ||
        !positive(r.settle_timeout) || !positive(r.max_deviation)) {
      throw SimulationError(
          "path following options: the limit fraction must be in (0, 1]; the tracking frequency, the lags (stop above slow), the hold and settle timeouts, the final distance and speed and the corner deviation must be positive");
    }
    if (!o.replanner) {
      throw SimulationError(fmt::format(
          "task '{}' replans on stall (`on stall replan`) but the simulator has no planner: set SimulationOptions::replanner (natmo::make_replanner of natmo::planning)",
          task.name));
    }
    if (task.replan.attempts < 1 || !positive(task.replan.time)) {
      throw SimulationError(fmt::format(
          "task '{}': `on stall replan` needs attempts >= 1 and a positive planning time (got {} attempts, {} s)",
          task.name, task.replan.attempts, task.replan.time));
    }
  }
  if (o.initial_velocity.size() != 0 &&
      (o.initial_velocity.size() != model.dof() ||
       !o.initial_velocity.allFinite())) {
    throw SimulationError(fmt::format(
        "simulation: the initial velocity has {} entries but {} has {} joints; give one finite value per joint (or none: at rest)",
        o.initial_velocity.size(), model.name, model.dof()));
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
}

// ---- The plant ----

// The simulated arm: the plant model's rigid-body dynamics under a command,
// with the model's friction and the hard stops when the options ask for
// them. The controller never sees this data.
class Plant {
 public:
  Plant(const ArmModel& model, const PlantOptions& options)
      : model_(model),
        options_(options),
        data_(model),
        stops_(model),
        friction_(Eigen::VectorXd::Zero(model.dof())),
        tau_total_(Eigen::VectorXd::Zero(model.dof())) {}

  const ArmModel& model() const { return model_; }
  ArmData& data() { return data_; }

  // Friction smoothing per joint at the start q: v_s, raised where
  // c / (v_s M_jj) would make the step too stiff for the explicit
  // integrator. Empty without friction.
  Eigen::VectorXd start_friction(const Eigen::VectorXd& q, double dt) {
    if (!options_.friction) return {};
    const int n = model_.dof();
    smoothing_.setConstant(n, options_.friction_smoothing);
    const Eigen::MatrixXd& mass = mass_matrix(model_, data_, q);
    for (int j = 0; j < n; ++j) {
      const double stiff = model_.joints[j].coulomb_friction * dt / mass(j, j);
      smoothing_[j] = std::max(smoothing_[j], stiff);
    }
    return smoothing_;
  }

  // qdd at (q, qd) under the command `tau`.
  void acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                    const Eigen::VectorXd& tau, Eigen::VectorXd& qdd) {
    if (options_.friction) {
      for (int j = 0; j < model_.dof(); ++j) {
        const Joint& joint = model_.joints[j];
        friction_[j] =
            -joint.viscous_friction * qd[j] -
            joint.coulomb_friction * std::tanh(qd[j] / smoothing_[j]);
      }
      tau_total_ = tau + friction_;
      qdd = forward_dynamics(model_, data_, q, qd, tau_total_);
    } else {
      qdd = forward_dynamics(model_, data_, q, qd, tau);
    }
    if (options_.joint_stops) {
      stops_.constrain_acceleration(model_, data_, q, qd, qdd);
    }
  }

  // After a step: a joint past a limit is put back on it (inelastic
  // impact). True when a stop held a joint.
  bool apply_stops(Eigen::VectorXd& q, Eigen::VectorXd& qd) {
    return options_.joint_stops &&
           stops_.clamp_and_impact(model_, data_, q, qd);
  }

 private:
  const ArmModel& model_;
  const PlantOptions& options_;
  ArmData data_;
  JointStops stops_;
  Eigen::VectorXd friction_, tau_total_, smoothing_;
};

// ---- The integrator steps ----

// One step of the state (q, qd) of `plant`, with the stage buffers sized
// once. `stage_torque(q, qd)` is the command at an RK4 stage after the
// first: the held one, or the law's with continuous control.
class Stepper {
 public:
  explicit Stepper(int n) : q_stage_(n), qd_stage_(n) {
    for (int k = 0; k < 4; ++k) {
      qdd_[k].setZero(n);
      dq_[k].setZero(n);
    }
  }

  template <class StageTorque>
  void rk4(Plant& plant, double h, const Eigen::VectorXd& tau,
           StageTorque&& stage_torque, Eigen::VectorXd& q,
           Eigen::VectorXd& qd) {
    // Stage 1 at (q, qd): with continuous control the sample's torque.
    plant.acceleration(q, qd, tau, qdd_[0]);
    dq_[0] = qd;
    q_stage_ = q + (0.5 * h) * dq_[0];
    qd_stage_ = qd + (0.5 * h) * qdd_[0];
    dq_[1] = qd_stage_;
    plant.acceleration(q_stage_, qd_stage_, stage_torque(q_stage_, qd_stage_),
                       qdd_[1]);
    q_stage_ = q + (0.5 * h) * dq_[1];
    qd_stage_ = qd + (0.5 * h) * qdd_[1];
    dq_[2] = qd_stage_;
    plant.acceleration(q_stage_, qd_stage_, stage_torque(q_stage_, qd_stage_),
                       qdd_[2]);
    q_stage_ = q + h * dq_[2];
    qd_stage_ = qd + h * qdd_[2];
    dq_[3] = qd_stage_;
    plant.acceleration(q_stage_, qd_stage_, stage_torque(q_stage_, qd_stage_),
                       qdd_[3]);
    q += (h / 6.0) * (dq_[0] + 2.0 * dq_[1] + 2.0 * dq_[2] + dq_[3]);
    qd += (h / 6.0) * (qdd_[0] + 2.0 * qdd_[1] + 2.0 * qdd_[2] + qdd_[3]);
  }

  // The plant's acceleration at the start of the last step, under the
  // applied torque (RK4's first stage, or the Euler step's): what the limit
  // watch reads.
  const Eigen::VectorXd& start_acceleration() const { return qdd_[0]; }

  // Semi-implicit (symplectic) Euler: velocity first, then position.
  void semi_implicit_euler(Plant& plant, double h, const Eigen::VectorXd& tau,
                           Eigen::VectorXd& q, Eigen::VectorXd& qd) {
    plant.acceleration(q, qd, tau, qdd_[0]);
    qd += h * qdd_[0];
    q += h * qd;
  }

 private:
  Eigen::VectorXd q_stage_, qd_stage_, qdd_[4], dq_[4];
};

// ---- The sensor model ----

// What the controller sees of the true state: q rounded to the encoder
// resolution, qd with Gaussian noise, both one sample late with delay.
class SensorModel {
 public:
  SensorModel(const PlantOptions& options, int n)
      : options_(options),
        q_(Eigen::VectorXd::Zero(n)),
        qd_(Eigen::VectorXd::Zero(n)),
        q_delayed_(Eigen::VectorXd::Zero(n)),
        qd_delayed_(Eigen::VectorXd::Zero(n)),
        rng_(1) {}

  bool exact() const {
    return options_.encoder_resolution == 0.0 &&
           options_.velocity_noise == 0.0 && !options_.delay;
  }
  void reset(std::uint64_t seed) {
    have_delayed_ = false;
    rng_.seed(seed);
    normal_.reset();
  }

  // Measures (q, qd); q() and qd() are then what the controller sees.
  void sense(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    const double r = options_.encoder_resolution;
    const double noise = options_.velocity_noise;
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      q_[j] = r > 0.0 ? r * std::round(q[j] / r) : q[j];
      qd_[j] = qd[j] + noise * (noise > 0.0 ? normal_(rng_) : 0.0);
    }
    if (options_.delay) {
      if (!have_delayed_) {
        q_delayed_ = q_;
        qd_delayed_ = qd_;
        have_delayed_ = true;
      }
      q_delayed_.swap(q_);  // use the previous, keep this one
      qd_delayed_.swap(qd_);
    }
  }
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }

 private:
  const PlantOptions& options_;
  Eigen::VectorXd q_, qd_, q_delayed_, qd_delayed_;
  bool have_delayed_ = false;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// ---- The energy watch ----

// E at each control sample into EnergyWatch: its start, largest rise
// between samples (not across a switch of the potential) and deviation.
class EnergyTracker {
 public:
  void reset() { first_ = true; }

  // `law_switched`: the potential jumped since the last sample; consumed.
  void sample(double t, double energy, bool& law_switched, EnergyWatch& e) {
    if (first_) {
      e.initial = energy;
      e.max_increase = -std::numeric_limits<double>::infinity();
      e.max_excess = -std::numeric_limits<double>::infinity();
      first_ = false;
      second_ = true;
    } else if (law_switched) {
      // A new law or a moved attractor: its potential differs by a constant and
      // more; that jump is not the dynamics adding energy.
      law_switched = false;
      second_ = false;
    } else {
      const double increase = energy - previous_;
      if (increase > e.max_increase) {
        e.max_increase = increase;
        e.max_increase_time = t;
      }
      // A quarter more than the leading order, for the terms it leaves out.
      const double allowance = second_ ? 1.25 * e.hold_allowance : 0.0;
      if (second_) e.first_increase = increase;
      e.max_excess = std::max(e.max_excess, increase - allowance);
      second_ = false;
    }
    e.max_deviation = std::max(e.max_deviation, std::abs(energy - e.initial));
    e.final = energy;
    previous_ = energy;
  }

 private:
  bool first_ = true;
  bool second_ = false;  // the next rise is the first control period's
  double previous_ = 0.0;
};

// The relative figures of the watch and why dE/dt = -qd^T K2 qd need not
// hold in this run (EnergyWatch::exact, note).
void finish_energy_watch(const SimulationOptions& o, bool sensing_exact,
                         const RunResult& result, EnergyWatch& e) {
  if (result.control_samples <= 1) e.max_increase = e.max_excess = 0.0;
  const double scale = std::max(std::abs(e.initial), EnergyWatch::kEnergyFloor);
  e.max_increase_relative = e.max_increase / scale;
  e.max_deviation_relative = e.max_deviation / scale;
  std::vector<std::string> why;
  if (o.plant.payload.mass != 0.0)
    why.push_back("the plant carries a payload the law does not know");
  if (result.adaptation)
    why.push_back(
        "the law adapts its payload estimate (the energy with the estimate's error, docs/adaptive_gravity.md, is the one that falls)");
  if (o.plant.friction) why.push_back("the plant has friction");
  if (!sensing_exact)
    why.push_back("the controller senses a quantised, noisy or delayed state");
  if (!o.continuous_control) {
    why.push_back(
        "the command is held between control samples (zero-order hold), so E may rise by O(dt) per sample");
  }
  if (result.saturated_samples > 0)
    why.push_back("the command saturated at effort limits");
  if (result.stop_hits > 0)
    why.push_back("a joint was held at a hard stop (its limit)");
  if (!result.replans.empty())
    why.push_back(
        "replanning moved the attractor along its path (the jumps are not counted)");
  e.exact = why.empty();
  for (size_t i = 0; i < why.size(); ++i) e.note += (i ? "; " : "") + why[i];
}

// ---- The penetration watch ----

// Penetrations of scene objects by the collision primitives on moving bodies
// (the fixed base cannot move into anything, so a base overlapping e.g. its
// table is not reported), as CollisionEvents that open when a pair first
// penetrates and close when it is clear again.
class PenetrationWatch {
 public:
  PenetrationWatch(const ArmModel& model, const ir::Task& task)
      : model_(model),
        task_(task),
        phase_(primitive_broad_phase(model, scene_solids(task.objects),
                                     PrimitiveClusters::kPerBody, 0.0)),
        open_event_(model.collisions.size() * task.objects.size(), -1),
        touched_(open_event_.size(), 0) {}

  void reset() {
    std::fill(open_event_.begin(), open_event_.end(), -1);
    std::fill(touched_.begin(), touched_.end(), 0);
    open_count_ = 0;
  }

  // At time t with the body poses of the current q; true when a new
  // penetration started.
  bool check(double t, const std::vector<Eigen::Isometry3d>& poses,
             std::vector<CollisionEvent>& events);

 private:
  const ArmModel& model_;
  const ir::Task& task_;
  BroadPhase phase_;
  std::vector<int> open_event_;         // per (primitive, object): event or -1
  std::vector<unsigned char> touched_;  // scratch: pair penetrating now
  int open_count_ = 0;                  // events still open
};

bool PenetrationWatch::check(double t,
                             const std::vector<Eigen::Isometry3d>& poses,
                             std::vector<CollisionEvent>& events) {
  const int objects = static_cast<int>(phase_.objects().size());
  if (objects == 0) return false;
  bool started = false;
  phase_.for_each_candidate(poses, [&](int, const BroadPhase::Element& element,
                                       int k, const Eigen::Isometry3d& pose) {
    const int c = element.id;
    const Solid solid = Solid::placed(model_.collisions[c], pose);
    const double distance =
        natmo::distance(solid, phase_.objects()[k].solid()).distance;
    if (!(distance < 0.0)) return;
    const size_t pair = static_cast<size_t>(c) * objects + k;
    touched_[pair] = 1;
    int& open = open_event_[pair];
    if (open >= 0) {
      events[open].depth = std::max(events[open].depth, -distance);
      return;
    }
    ++open_count_;
    CollisionEvent event;
    event.t = t;
    event.collision = c;
    event.link = model_.collisions[c].link;
    event.object = k;
    event.object_name = task_.objects[k].name;
    event.depth = -distance;
    open = static_cast<int>(events.size());
    events.push_back(std::move(event));
    started = true;
  });
  // Close the events of pairs that came apart (only when some are open).
  if (open_count_ > 0) {
    for (size_t pair = 0; pair < open_event_.size(); ++pair) {
      if (open_event_[pair] >= 0 && !touched_[pair]) {
        events[open_event_[pair]].end_time = t;
        open_event_[pair] = -1;
        --open_count_;
      }
      touched_[pair] = 0;
    }
  }
  return started;
}

// ---- The replanning supervisor ----

// What drives the arm: the task's law, or the moving attractor's while a
// replanned path is followed.
struct Drive {
  Law* law = nullptr;
  bool law_switched = false;  // the potential jumped: skip one energy step
  // Counts switch_to (a plan's law may take its predecessor's address).
  long switches = 0;
  std::unique_ptr<PathFollower> plan;
  void switch_to(Law& next) {
    law = &next;
    law_switched = true;
    ++switches;
  }
};

// `on stall replan`: a stall of the task's law, or of a plan being followed,
// plans again from the current q while replans remain
// (SimulationOptions::replanner), and the arm follows the path, timed at its
// limits, behind a moving attractor (PathFollower) back to the task's law. Each
// replan is a ReplanEvent. Allocates once per replan, never between replans.
class ReplanSupervisor {
 public:
  ReplanSupervisor(const ArmModel& model, const ir::Task& task,
                   const SimulationOptions& options, Law& task_law,
                   StallDetector& stall, Drive& drive)
      : model_(model),
        task_(task),
        o_(options),
        task_law_(task_law),
        stall_(stall),
        drive_(drive) {}

  // Plans from q at t and starts following the path. A planning failure
  // returns the status that ends the run (result.failure says why).
  std::optional<RunStatus> replan(double t, const Eigen::VectorXd& q,
                                  StallClass cause, const std::string& why,
                                  RunResult& result);
  // One control sample on the plan: moves the attractor along the path,
  // hands back to the task's law at its end, replans when it stalls.
  std::optional<RunStatus> follow(double t, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& qd, RunResult& result);

 private:
  void start_following(double t, const Eigen::VectorXd& q, int index,
                       const ReplanPlan& plan, const std::string& why,
                       ReplanEvent& event);
  RunStatus planning_failed(double t, int index, const ReplanPlan& plan,
                            ReplanEvent& event, RunResult& result);
  void measure_end_barrier(const Eigen::VectorXd& end, const Eigen::VectorXd& q,
                           ReplanEvent& event);
  std::optional<std::string> stalled_at_barrier_end(
      const Eigen::VectorXd& q, const RunResult& result) const;
  void leave_plan() {
    drive_.switch_to(task_law_);
    stall_.reset();
    drive_.plan.reset();
  }

  const ArmModel& model_;
  const ir::Task& task_;
  const SimulationOptions& o_;
  Law& task_law_;
  StallDetector& stall_;
  Drive& drive_;
};

std::optional<RunStatus> ReplanSupervisor::replan(double t,
                                                  const Eigen::VectorXd& q,
                                                  StallClass cause,
                                                  const std::string& why,
                                                  RunResult& result) {
  const ir::ReplanSettings& settings = task_.replan;
  // The last plan reached its end, inside a barrier, and the task's law let
  // the arm stall beside it: the same plan would end the same way.
  if (const std::optional<std::string> barrier =
          stalled_at_barrier_end(q, result)) {
    result.failure = fmt::format("{}; {}", why, *barrier);
    return RunStatus::kFailed;
  }
  // A planner time-out tries again, with the next seed, while attempts
  // remain: a sampling planner that timed out once may well succeed on a
  // second draw.
  for (;;) {
    const int index = static_cast<int>(result.replans.size()) + 1;
    if (index > settings.attempts) {
      result.failure = fmt::format(
          "{} after {} replan{} (the task allows {}); raise `attempts`, move the start or the obstacles",
          why, settings.attempts, settings.attempts == 1 ? "" : "s",
          settings.attempts);
      return RunStatus::kFailed;
    }
    ReplanEvent event;
    event.index = index;
    event.t = t;
    event.cause = cause;
    event.planner = settings.planner;
    // Distinct, reproducible streams per replan.
    const std::uint64_t ik_seed = o_.seed * 1000003u + 7919u * index;
    const std::uint64_t planner_seed = o_.seed + static_cast<unsigned>(index);
    const ReplanPlan plan =
        o_.replanner->plan(model_, task_, q, ik_seed, planner_seed);
    event.status = plan.status;
    event.planning_time = plan.planning_time;
    event.ik_time = plan.ik_time;
    event.simplify_time = plan.simplify_time;
    event.ik_solutions = plan.ik_solutions;
    if (plan.status == PlanStatus::kSolved) {
      start_following(t, q, index, plan, why, event);
      result.replans.push_back(std::move(event));
      return std::nullopt;
    }
    if (plan.status == PlanStatus::kTimeout && index < settings.attempts) {
      event.outcome = ir::ReplanOutcome::kPlannerTimeout;
      event.end_time = t;
      event.message = plan.message;
      result.replans.push_back(std::move(event));
      continue;
    }
    return planning_failed(t, index, plan, event, result);
  }
}

void ReplanSupervisor::start_following(double t, const Eigen::VectorXd& q,
                                       int index, const ReplanPlan& plan,
                                       const std::string& why,
                                       ReplanEvent& event) {
  // The path from where the arm is: a plan from a valid configuration near
  // an invalid stall starts there.
  std::vector<Eigen::VectorXd> path;
  path.reserve(plan.path.size() + 1);
  path.push_back(q);
  for (const Eigen::VectorXd& p : plan.path) path.push_back(p);
  event.path_length = plan.length;
  event.waypoints = static_cast<int>(plan.path.size()) - 1;
  event.path = path;
  measure_end_barrier(path.back(), q, event);
  // The obstacle terms guard the corridor the planner checked (its margin,
  // at least 1 mm): along the path they are zero, and they only push back an
  // arm that leaves it, instead of holding it off a path that runs closer to
  // an object than their influence.
  const double guard = std::max({plan.guard, plan.margin, 1e-3});
  // The planner checked the path's segments; the rounded corners cut inside
  // them and are checked here at the planner's margin, each corner on its
  // own: the deepest rounding that is valid, each a quarter as deep as the
  // one before, else the shallowest.
  constexpr int kCornerRounds = 4;
  constexpr double kCornerStep = 0.01;  // rad of arc between checks
  const auto check_start = std::chrono::steady_clock::now();
  PathFollowOptions follow = o_.follow;
  std::vector<double> depths{follow.max_deviation};
  while (static_cast<int>(depths.size()) < kCornerRounds)
    depths.push_back(0.25 * depths.back());
  const std::size_t corners = path.size() - 2;
  follow.corner_deviations.assign(corners, depths.back());
  if (o_.replanner && corners > 0) {
    std::vector<Replanner::Candidates> roundings(corners);
    for (std::size_t k = 0; k + 1 < depths.size(); ++k) {
      PathTimingOptions rounding;
      rounding.max_deviation = depths[k];
      std::vector<std::vector<Eigen::VectorXd>> arcs =
          TimedPath::corner_points(path, rounding, kCornerStep);
      for (std::size_t c = 0; c < corners; ++c)
        roundings[c].push_back(std::move(arcs[c]));
    }
    const std::vector<int> valid =
        o_.replanner->first_valid_each(model_, task_, roundings, plan.margin);
    for (std::size_t c = 0; c < corners; ++c) {
      if (valid[c] >= 0) follow.corner_deviations[c] = depths[valid[c]];
    }
  }
  event.planning_time += std::chrono::duration<double>(
                             std::chrono::steady_clock::now() - check_start)
                             .count();
  event.corner_deviation =
      corners > 0 ? *std::min_element(follow.corner_deviations.begin(),
                                      follow.corner_deviations.end())
                  : follow.max_deviation;
  drive_.plan = std::make_unique<PathFollower>(
      model_, task_, path, index, follow, t, o_.control_period, guard);
  event.path_duration = drive_.plan->timing().duration();
  event.message = fmt::format(
      "{}: planned {} waypoint{} ({:.3f} rad, clearance {:.1f} mm) in {:.1f} ms, corners within {:.3g} rad, timed at {:.2f} s",
      why, event.waypoints, event.waypoints == 1 ? "" : "s", plan.length,
      1e3 * plan.margin, 1e3 * event.planning_time, event.corner_deviation,
      event.path_duration);
  event.start_offset = plan.start_offset;
  event.fine_replan = plan.fine_replan;
  if (plan.fine_replan) {
    event.message +=
        ", planned again at a finer motion check step (the first path failed it)";
  }
  if (plan.start_offset > 0.0) {
    event.message += fmt::format(
        ", from a valid configuration {:.3f} rad away (the stalled one is not valid: {})",
        plan.start_offset, plan.start_contact);
  }
  if (event.end_barrier_object >= 0) {
    event.message += fmt::format(
        ", its end inside the influence of object '{}' (barrier {:.3g} J there)",
        task_.objects[static_cast<std::size_t>(event.end_barrier_object)].name,
        event.end_barrier);
  }
  if (o_.goal_influence_cap > 0.0)
    drive_.plan->cap_influence(o_.goal_influence_cap);
  drive_.plan->set_scaled_saturation(o_.scaled_saturation);
  if (limit_action(o_, task_) == ir::LimitAction::kGovern)
    drive_.plan->law().govern_limits(o_.control_period, o_.governor_fraction);
  drive_.switch_to(drive_.plan->law());
}

RunStatus ReplanSupervisor::planning_failed(double t, int index,
                                            const ReplanPlan& plan,
                                            ReplanEvent& event,
                                            RunResult& result) {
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
    case PlanStatus::kInterrupted:
      // Stopped from outside, as a run is between samples.
      status = RunStatus::kInterrupted;
      event.outcome = ir::ReplanOutcome::kInterrupted;
      break;
    default:
      event.outcome = plan_failure_outcome(plan.status);
      break;
  }
  event.end_time = t;
  event.message = plan.message;
  result.failure = fmt::format("replan {} at t = {:.3f} s ({}): {}", index, t,
                               to_string(task_.replan.planner), plan.message);
  if (plan.status == PlanStatus::kTimeout && index > 1)
    result.failure += fmt::format(" (all {} attempts timed out)", index);
  result.replans.push_back(std::move(event));
  return status;
}

// The task's obstacle potential at the path's end (ReplanEvent::end_barrier);
// the task's law is evaluated there and back at q.
void ReplanSupervisor::measure_end_barrier(const Eigen::VectorXd& end,
                                           const Eigen::VectorXd& q,
                                           ReplanEvent& event) {
  event.path_end = end;
  task_law_.evaluate(end);
  const Eigen::VectorXd& values = task_law_.object_values();
  if (values.size() > 0) {
    Eigen::Index worst = 0;
    const double largest = values.maxCoeff(&worst);
    event.end_barrier = values.sum();
    if (largest > 0.0) event.end_barrier_object = static_cast<int>(worst);
  }
  task_law_.evaluate(q);
}

// Why replanning again is futile, when it is: the last plan was followed to
// its end, which lies inside an object's influence, and the arm stalled
// within kNear of that end under the task's law.
std::optional<std::string> ReplanSupervisor::stalled_at_barrier_end(
    const Eigen::VectorXd& q, const RunResult& result) const {
  constexpr double kNear = 0.25;  // rad
  if (result.replans.empty()) return std::nullopt;
  const ReplanEvent& last = result.replans.back();
  if (last.outcome != ir::ReplanOutcome::kReached ||
      last.end_barrier_object < 0 || last.path_end.size() != q.size() ||
      (q - last.path_end).norm() > kNear)
    return std::nullopt;
  const ir::SceneObject& object =
      task_.objects[static_cast<std::size_t>(last.end_barrier_object)];
  return fmt::format(
      "the goal configuration that plan {} reached lies inside the influence "
      "of object '{}' (the task's obstacle potential there is {:.3g} J), so "
      "the task's law holds the arm off it and the same plan would end the "
      "same way ({:.3f} rad from that end); move the goal or the object "
      "apart, or give `avoid` a smaller `influence` or `gain`",
      last.index, object.name, last.end_barrier, (q - last.path_end).norm());
}

std::optional<RunStatus> ReplanSupervisor::follow(double t,
                                                  const Eigen::VectorXd& q,
                                                  const Eigen::VectorXd& qd,
                                                  RunResult& result) {
  PathFollower& plan = *drive_.plan;
  switch (plan.update(t, q, qd)) {
    case PathFollower::Step::kFollowing:
      // The attractor moved: its potential is not the one of the last
      // sample.
      drive_.law_switched = true;
      return std::nullopt;
    case PathFollower::Step::kArrived: {
      ReplanEvent& event = result.replans.back();
      event.outcome = ir::ReplanOutcome::kReached;
      event.end_time = t;
      leave_plan();
      return std::nullopt;
    }
    case PathFollower::Step::kStalled: {
      ReplanEvent& event = result.replans.back();
      const std::string why =
          fmt::format("plan {} stalled: {}", event.index, plan.stall_reason());
      event.outcome = ir::ReplanOutcome::kStalled;
      event.end_time = t;
      event.message += "; " + why;
      leave_plan();
      return replan(t, q, StallClass::kUnclassified, why, result);
    }
  }
  return std::nullopt;
}

// ---- The run ----

// Everything a run needs, sized once by the constructor.
struct SimState {
  SimState(const ArmModel& model, const ir::Task& task, const ArmModel& plant,
           const SimulationOptions& options, double no_progress_window,
           double slow_progress_window)
      : law(model, task),
        goals(model, task),
        stall(task.stall, no_progress_window, slow_progress_window,
              options.slow_progress_fraction),
        plant(plant, options.plant),
        sensors(options.plant, model.dof()),
        stepper(model.dof()),
        penetration(model, task),
        limits(plant),
        replanning(model, task, options, law, stall, drive),
        q(Eigen::VectorXd::Zero(model.dof())),
        qd(Eigen::VectorXd::Zero(model.dof())),
        tau_hold(Eigen::VectorXd::Zero(model.dof())),
        term_values(Eigen::VectorXd::Zero(
            static_cast<Eigen::Index>(task.terms.size()))) {}

  Law law;  // the task's
  GoalMonitor goals;
  StallDetector stall;
  Plant plant;
  SensorModel sensors;
  Stepper stepper;
  PenetrationWatch penetration;
  LimitWatch limits;
  EnergyTracker energy;
  Drive drive;
  ReplanSupervisor replanning;
  Eigen::VectorXd q, qd;     // the true state
  Eigen::VectorXd tau_hold;  // the command, held between control samples
  // The term values a plan reports, in the task's term order.
  Eigen::VectorXd term_values;
};

// One run of the loop (see simulation.hpp): the state, the clock and the
// result, and the steps of the loop as members.
class RunLoop {
 public:
  RunLoop(const ArmModel& model, const ir::Task& task,
          const SimulationOptions& options, SimState& state,
          RunObserver* observer)
      : model_(model),
        task_(task),
        o_(options),
        s_(state),
        observer_(observer),
        substeps_(o_.continuous_control
                      ? 1
                      : std::max(1L, std::lround(o_.control_period / o_.dt))),
        total_steps_(std::lround(o_.duration / o_.dt)) {}

  RunResult run();

 private:
  void start();
  void integrate(long step);
  void control_sample();
  void measure_hold_allowance();
  void command_after_switch();
  void after_sample();
  void watch_stall(double speed, bool goals_met);
  void watch_limits();
  void plan_ahead();
  void log_sample();
  bool state_trouble();
  void finish();

  void end_run(RunStatus status) {
    result_.status = status;
    stop_ = true;
  }
  void end_if(std::optional<RunStatus> status) {
    if (status) end_run(*status);
  }
  void diverge(std::string reason) {
    Divergence d;
    d.t = t_;
    d.reason = std::move(reason);
    d.q = s_.q;
    d.qd = s_.qd;
    result_.divergence = std::move(d);
    end_run(RunStatus::kDiverged);
  }
  Law& law() { return *s_.drive.law; }

  const ArmModel& model_;
  const ir::Task& task_;
  const SimulationOptions& o_;
  SimState& s_;
  RunObserver* observer_;
  const long substeps_, total_steps_;

  RunResult result_;
  double t_ = 0.0;
  bool stop_ = false;
  std::exception_ptr observer_error_;
  // At the last control sample.
  double potential_ = 0.0, kinetic_ = 0.0, energy_ = 0.0;
  // `follow`: each curve's arc length at the last sample, and when.
  std::vector<double> curve_progress_;
  double curve_progress_time_ = -1.0;
  long since_log_ = 0;
  bool last_logged_ = false;
};

RunResult RunLoop::run() {
  const auto wall_start = std::chrono::steady_clock::now();
  start();
  try {
    // t = 0.
    control_sample();
    if (!all_finite(s_.tau_hold)) {
      diverge(fmt::format("the law's torque is not finite at the start {}",
                          vector_text(s_.q)));
    } else {
      after_sample();
    }
    for (long step = 0; !stop_ && step < total_steps_; ++step) integrate(step);
  } catch (const std::domain_error& error) {
    diverge(fmt::format("the dynamics failed: {}", error.what()));
  } catch (const std::runtime_error& error) {
    diverge(fmt::format("numerical failure: {}", error.what()));
  }
  finish();
  result_.wall_seconds = std::chrono::duration<double>(
                             std::chrono::steady_clock::now() - wall_start)
                             .count();
  return std::move(result_);
}

// From task.start at rest (or at the options' initial velocity), the task's
// law driving.
void RunLoop::start() {
  result_.energy.gravity_included = task_.gravity == ir::GravityMode::kNone;
  s_.q = task_.start;
  if (o_.initial_velocity.size() == s_.qd.size()) {
    s_.qd = o_.initial_velocity;
  } else {
    s_.qd.setZero();
  }
  s_.law.set_payload_estimate(o_.start_estimate);
  s_.sensors.reset(o_.seed);
  s_.stall.reset();
  s_.penetration.reset();
  s_.limits.reset();
  s_.energy.reset();
  s_.drive.plan.reset();
  s_.drive.law = &s_.law;
  s_.drive.law_switched = false;
  result_.friction_smoothing = s_.plant.start_friction(s_.q, o_.dt);
}

// One integration step, then the checks of the new state and, when due, a
// control sample (zero-order hold between samples).
void RunLoop::integrate(long step) {
  const double h = o_.dt;
  if (o_.integrator == Integrator::kRk4) {
    auto stage_torque =
        [&](const Eigen::VectorXd& q,
            const Eigen::VectorXd& qd) -> const Eigen::VectorXd& {
      if (!o_.continuous_control) return s_.tau_hold;
      s_.tau_hold = law().torque(q, qd);
      if (law().saturated()) ++result_.saturated_samples;
      if (law().governed()) ++result_.governed_samples;
      return s_.tau_hold;
    };
    s_.stepper.rk4(s_.plant, h, s_.tau_hold, stage_torque, s_.q, s_.qd);
  } else {
    s_.stepper.semi_implicit_euler(s_.plant, h, s_.tau_hold, s_.q, s_.qd);
  }
  s_.limits.step(t_, s_.stepper.start_acceleration());
  t_ = static_cast<double>(step + 1) * o_.dt;
  ++result_.steps;
  if (state_trouble()) {
    stop_ = true;
    return;
  }
  if (s_.plant.apply_stops(s_.q, s_.qd)) ++result_.stop_hits;

  const bool sample_due = o_.continuous_control ||
                          (step + 1) % substeps_ == 0 ||
                          step + 1 == total_steps_;
  if (sample_due) {
    control_sample();
    if (!all_finite(s_.tau_hold)) {
      diverge(fmt::format("the law's torque became non-finite at q = {}",
                          vector_text(s_.q)));
      return;
    }
    after_sample();
    return;
  }
  ArmData& data = s_.plant.data();
  forward_kinematics(s_.plant.model(), data, s_.q);
  if (s_.penetration.check(t_, data.body_pose, result_.collisions) &&
      o_.stop_on_collision) {
    end_run(RunStatus::kCollided);
    control_sample();  // so that the last logged line is this state
    last_logged_ = false;
  }
}

// One control sample at the current (t, q, qd): the command, the energy,
// the goal errors. Leaves the law's data at the true q.
void RunLoop::control_sample() {
  const bool sensing_exact = s_.sensors.exact();
  const double period = static_cast<double>(substeps_) * o_.dt;
  if (!sensing_exact) s_.sensors.sense(s_.q, s_.qd);
  const Eigen::VectorXd& q_sensed = sensing_exact ? s_.q : s_.sensors.q();
  const Eigen::VectorXd& qd_sensed = sensing_exact ? s_.qd : s_.sensors.qd();
  // The plant's response to the command held since the last sample (an
  // adaptive law measures it); not with a command at every RK4 stage.
  if (!o_.continuous_control) law().observe(t_, q_sensed, qd_sensed, period);
  s_.tau_hold = law().torque(q_sensed, qd_sensed);
  if (&law() == &s_.law) {
    s_.law.adapt(qd_sensed, period);
  }
  ++result_.control_samples;
  if (law().saturated()) ++result_.saturated_samples;
  if (law().governed()) ++result_.governed_samples;
  potential_ = sensing_exact ? law().potential() : law().evaluate(s_.q);
  const double curve_distance = law().curve_distance();
  if (curve_distance > result_.max_curve_distance) {
    result_.max_curve_distance = curve_distance;
    result_.max_curve_distance_time = t_;
  }
  if (curve_distance >= 0.0) {
    const std::vector<double>& progress = law().curve_progress();
    if (curve_progress_time_ >= 0.0 && t_ > curve_progress_time_ &&
        progress.size() == curve_progress_.size()) {
      for (size_t c = 0; c < progress.size(); ++c) {
        result_.max_curve_speed =
            std::max(result_.max_curve_speed,
                     std::abs(progress[c] - curve_progress_[c]) /
                         (t_ - curve_progress_time_));
      }
    } else {
      result_.max_curve_speed = std::max(result_.max_curve_speed, 0.0);
    }
    curve_progress_ = progress;  // allocates once: sizes never change
    curve_progress_time_ = t_;
  }
  const ArmModel& plant = s_.plant.model();
  ArmData& data = s_.plant.data();
  kinetic_ = kinetic_energy(plant, data, s_.q, s_.qd);
  energy_ = potential_ + kinetic_;
  if (result_.energy.gravity_included)
    energy_ += gravity_potential(plant, data, s_.q);
  s_.goals.update(law().data(), s_.q);
  if (result_.control_samples == 1 && !o_.continuous_control &&
      s_.qd.isZero(0.0))
    measure_hold_allowance();
  s_.energy.sample(t_, energy_, s_.drive.law_switched, result_.energy);
}

// EnergyWatch::hold_allowance, T^4/8 a^T S a, at the start from rest: a from
// the plant's M and g under the held command, a^T S a as the law's torque's
// directional derivative along a (one more law evaluation, then the law is
// evaluated again at the true q so that its data stays there).
void RunLoop::measure_hold_allowance() {
  const ArmModel& plant = s_.plant.model();
  ArmData& data = s_.plant.data();
  const Eigen::VectorXd tau0 = s_.tau_hold;
  const Eigen::VectorXd a = mass_matrix(plant, data, s_.q)
                                .llt()
                                .solve(tau0 - gravity(plant, data, s_.q));
  const double scale = a.lpNorm<Eigen::Infinity>();
  if (!std::isfinite(scale) || scale == 0.0) return;
  const double h = 1e-6 / scale;  // a step of 1e-6 rad on the fastest joint
  const Eigen::VectorXd q_ahead = s_.q + h * a;
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(s_.q.size());
  const double a_s_a = -a.dot(law().torque(q_ahead, rest) - tau0) / h;
  law().torque(s_.q, s_.qd);
  const double period = static_cast<double>(substeps_) * o_.dt;
  const double allowance = std::pow(period, 4) / 8.0 * a_s_a;
  result_.energy.hold_allowance =
      std::isfinite(allowance) ? std::max(0.0, allowance) : 0.0;
}

// The law changed at this sample (a plan started, arrived or was replaced):
// the command held from now on, and the row logged for now, are the new
// law's, on the state the old one was sensed at. The energy watch counts
// the jump as a switch, not as the dynamics'.
void RunLoop::command_after_switch() {
  const bool sensing_exact = s_.sensors.exact();
  s_.tau_hold = sensing_exact ? law().torque(s_.q, s_.qd)
                              : law().torque(s_.sensors.q(), s_.sensors.qd());
  potential_ = sensing_exact ? law().potential() : law().evaluate(s_.q);
  energy_ = potential_ + kinetic_;
  if (result_.energy.gravity_included) {
    energy_ += gravity_potential(s_.plant.model(), s_.plant.data(), s_.q);
  }
  s_.energy.sample(t_, energy_, s_.drive.law_switched, result_.energy);
  if (!all_finite(s_.tau_hold)) {
    diverge(fmt::format("the law's torque became non-finite at q = {}",
                        vector_text(s_.q)));
  }
}

// Decisions after a control sample: collision, convergence, stall, log.
// control_sample() left the law's body poses at the true q: the
// penetration check reuses them.
void RunLoop::after_sample() {
  const long switches_before = s_.drive.switches;
  if (s_.penetration.check(t_, law().data().body_pose, result_.collisions) &&
      o_.stop_on_collision) {
    end_run(RunStatus::kCollided);
  }
  watch_limits();
  const double speed = s_.qd.norm();
  const bool goals_met = s_.goals.all_met();
  if (!stop_ && goals_met && speed < o_.convergence_speed) {
    if (!result_.time_to_converge) result_.time_to_converge = t_;
    if (o_.stop_at_convergence) end_run(RunStatus::kConverged);
  }
  // PathFollowOptions::plan_at_start (natmo bench mbm --mode plan): plan once
  // before the first move, then follow the path as after a stall.
  if (!stop_ && o_.follow.plan_at_start && task_.replan.enabled &&
      result_.replans.empty() && !s_.drive.plan) {
    end_if(s_.replanning.replan(t_, s_.q, StallClass::kUnclassified,
                                "planned from the start", result_));
  } else if (!stop_ && t_ == 0.0 && task_.replan.enabled &&
             task_.replan.ahead && result_.replans.empty() && !s_.drive.plan) {
    plan_ahead();
  }
  if (!stop_ && s_.drive.plan) {
    end_if(s_.replanning.follow(t_, s_.q, s_.qd, result_));
  } else if (!stop_) {
    watch_stall(speed, goals_met);
  }
  if (!stop_ && s_.drive.switches != switches_before) command_after_switch();
  last_logged_ = false;
  if (o_.log_every > 0 && (since_log_++ % o_.log_every == 0 || stop_)) {
    log_sample();
    last_logged_ = true;
  }
  if (!stop_ && observer_ && observer_->interrupt_requested()) {
    end_run(RunStatus::kInterrupted);
  }
}

// `on stall replan ahead`, at t = 0: when the straight joint-space segment to
// a full joint goal is not valid for the planner, natural motion along it
// would stall, so the arm plans at once (replan 1, cause blocked) instead of
// waiting seconds for the stall detector. A clear segment, or a goal
// without one (not a full joint goal), leaves the run as it is.
void RunLoop::plan_ahead() {
  const Eigen::VectorXd goal = full_joint_goal(model_, task_);
  if (goal.size() != s_.q.size()) return;
  const SegmentCheck segment =
      o_.replanner->check_segment(model_, task_, s_.q, goal);
  if (segment.valid) return;
  end_if(s_.replanning.replan(
      t_, s_.q, StallClass::kBlocked,
      fmt::format(
          "the straight path to the goal is blocked {:.0f}% of the way, at q = {}: {} (planner margin {:.1f} mm)",
          100.0 * segment.fraction, vector_text(segment.q_blocked),
          segment.contact, 1e3 * segment.margin),
      result_));
}

// The stall detector on the task's law: a stall is classified and replanned
// from (`on stall replan`) or ends the run.
void RunLoop::watch_stall(double speed, bool goals_met) {
  if (!s_.stall.update(t_, speed, potential_, goals_met)) return;
  if (s_.goals.empty()) {
    // Nothing to reach: at rest with no progress is the end state.
    if (!result_.time_to_converge) result_.time_to_converge = t_;
    if (o_.stop_at_convergence) end_run(RunStatus::kConverged);
    return;
  }
  StallEvent event;
  event.t = t_;
  event.window_start = s_.stall.window_start();
  event.speed = speed;
  event.progress = s_.stall.last_progress();
  event.q = s_.q;
  event.diagnosis = classify_stall(s_.law, s_.goals, s_.q, o_.classifier);
  result_.stalls.push_back(std::move(event));
  const StallClass kind = result_.stalls.back().diagnosis.kind;
  if (task_.replan.enabled) {
    end_if(s_.replanning.replan(
        t_, s_.q, kind,
        fmt::format("stalled ({}) at t = {:.3f} s", to_string(kind), t_),
        result_));
  } else if (o_.stop_on_stall) {
    end_run(RunStatus::kStalled);
  }
}

// The limit watch at a control sample; under `on limit stop` (or `govern`,
// should the governed arm still pass a limit) a joint faster than its
// velocity limit ends the run here.
void RunLoop::watch_limits() {
  if (!s_.limits.sample(t_, s_.qd, s_.tau_hold) || stop_) return;
  if (limit_action(o_, task_) == ir::LimitAction::kReport) return;
  const LimitViolation& v = s_.limits.last_velocity_violation();
  const Joint& joint = model_.joints[v.joint];
  const char* unit = joint.type == JointType::kPrismatic ? "m/s" : "rad/s";
  const bool governed = limit_action(o_, task_) == ir::LimitAction::kGovern;
  // Governed, a command held at the effort limits is why: the governor keeps
  // the effort first, and what is left cannot brake every joint.
  const char* fix =
      governed && law().saturated()
          ? "the command is at the effort limits, which the governor keeps first, and what they leave cannot brake every joint (a stiff barrier or goal met at speed): give the obstacles' `avoid` a wider `influence` or a smaller `gain`, lower the stiffness, or write `on limit report`"
      : governed
          ? "the governor's model of the arm is not the plant's (a payload, friction, sensing): lower the governor's fraction or write `on limit report`"
          : "slow the task (more damping, less stiffness), write `on limit govern` to keep the command within the limits, or `on limit report`";
  result_.failure = fmt::format(
      "joint '{}' reached {:.4g} {} at t = {:.3f} s, beyond its velocity limit {:.4g} {}; {}",
      joint.name, v.value, unit, v.t, v.limit, unit, fix);
  end_run(RunStatus::kLimitExceeded);
}

void RunLoop::log_sample() {
  if (!observer_ || o_.log_every == 0) return;
  const Eigen::VectorXd* term_values = &s_.law.term_values();
  std::string_view mode = "law";
  if (s_.drive.plan) {
    // The attractor law's terms, back in the task's order (its goals are
    // not active while the plan drives: 0).
    const std::vector<int>& term_of = s_.drive.plan->term_of();
    const Eigen::VectorXd& values = law().term_values();
    s_.term_values.setZero();
    for (size_t i = 0; i < term_of.size(); ++i) {
      if (term_of[i] >= 0) s_.term_values[term_of[i]] = values[i];
    }
    term_values = &s_.term_values;
    mode = s_.drive.plan->mode();
  }
  const Sample sample{t_,
                      s_.q,
                      s_.qd,
                      s_.tau_hold,
                      potential_,
                      kinetic_,
                      energy_,
                      mode,
                      *term_values,
                      law().object_values(),
                      s_.law.adaptive() ? &s_.law.payload_estimate() : nullptr};
  try {
    observer_->on_sample(sample);
  } catch (...) {
    // The observer's own failure (e.g. a full disk) is not numerical
    // trouble: end the loop and hand it back to the caller unchanged.
    observer_error_ = std::current_exception();
    stop_ = true;
  }
  ++result_.logged_samples;
}

// A non-finite or blown-up state ends the run as diverged.
bool RunLoop::state_trouble() {
  if (!all_finite(s_.q) || !all_finite(s_.qd)) {
    diverge("the state became non-finite (NaN or infinity)");
    return true;
  }
  const double top = s_.qd.cwiseAbs().maxCoeff();
  if (top > o_.max_joint_speed) {
    int j = 0;
    s_.qd.cwiseAbs().maxCoeff(&j);
    diverge(fmt::format(
        "joint '{}' reached {:.3g} rad/s, beyond the blow-up bound {:.3g} rad/s; reduce dt or the gains",
        model_.joints[j].name, top, o_.max_joint_speed));
    return true;
  }
  return false;
}

// The end state, the last trajectory line and the energy watch's verdict.
void RunLoop::finish() {
  if (!stop_) {
    // The duration elapsed.
    result_.status = result_.time_to_converge && s_.goals.all_met()
                         ? RunStatus::kConverged
                         : RunStatus::kTimeout;
  }
  // The last state ends the trajectory, unless it is the diverged one (the
  // trajectory never holds a non-finite or blown-up line).
  if (result_.status != RunStatus::kDiverged && !last_logged_ &&
      !observer_error_)
    log_sample();
  if (observer_error_) std::rethrow_exception(observer_error_);

  if (s_.drive.plan && !result_.replans.empty()) {
    // The run ended while following a plan.
    ReplanEvent& event = result_.replans.back();
    event.outcome = path_outcome(result_.status);
    if (result_.status == RunStatus::kConverged) event.end_time = t_;
  }
  result_.end_time = t_;
  result_.final_q = s_.q;
  result_.final_qd = s_.qd;
  result_.final_speed = s_.qd.norm();
  result_.final_errors = s_.goals.errors();
  result_.limits = s_.limits.report();
  if (s_.law.adaptive()) {
    AdaptationReport a;
    a.estimate = s_.law.payload_estimate();
    a.plant = payload_parameters(o_.plant.payload);
    ArmData data(model_);
    forward_kinematics(model_, data, s_.q);
    Eigen::MatrixXd jacobian(6, model_.dof());
    Eigen::MatrixXd regressor(model_.dof(), kPayloadParameters);
    payload_gravity_regressor(model_, data, jacobian, regressor);
    const PayloadParameters& law_side = a.estimate;
    a.estimate_torque = (regressor * law_side).norm();
    a.plant_torque = (regressor * a.plant).norm();
    a.torque_error = (regressor * (law_side - a.plant)).norm();
    a.torque_error_relative = a.torque_error / std::max(a.plant_torque, 1e-9);
    result_.adaptation = a;
  }
  finish_energy_watch(o_, s_.sensors.exact(), result_, result_.energy);
}

}  // namespace

struct Simulator::State : SimState {
  using SimState::SimState;
};

Simulator::Simulator(const ArmModel& model, const ir::Task& task,
                     SimulationOptions options)
    : model_(model), task_(task), options_(std::move(options)) {
  const SimulationOptions& o = options_;
  check_options(model, task, o);
  try {
    plant_model_ = with_payload(model, o.plant.payload);
  } catch (const ModelError& e) {
    throw SimulationError(e.what());
  }
  // The no-progress and slow-progress watches serve replanning: without
  // `on stall replan` a stall ends the run, and it should be declared at
  // rest, where it is classified best.
  const bool replan = task.replan.enabled;
  state_ = std::make_unique<State>(model, task, plant_model_, o,
                                   replan ? o.no_progress_window : 0.0,
                                   replan ? o.slow_progress_window : 0.0);
  Law& law = state_->law;
  law.set_scaled_saturation(o.scaled_saturation);
  if (limit_action(o, task) == ir::LimitAction::kGovern)
    law.govern_limits(o.control_period, o.governor_fraction);
  if (o.goal_influence_cap > 0.0) {
    const int n = model.dof();
    const Eigen::VectorXd goal = full_joint_goal(model, task);
    if (goal.size() == n) law.cap_influence_at(goal, o.goal_influence_cap);
    // And at the start: a barrier already pushing at t = 0 kicks the light
    // wrist links before the goal's pull has built up any motion.
    if (task.start.size() == n)
      law.cap_influence_at(task.start, o.goal_influence_cap);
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
  return RunLoop(model_, task_, options_, *state_, observer).run();
}

}  // namespace natmo
