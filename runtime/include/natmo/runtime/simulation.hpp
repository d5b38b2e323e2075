// The simulated plant: a task's compiled law (Law::torque) driving the arm's
// rigid-body dynamics, with the energy watch, convergence and stall
// detection, penetration detection and divergence guards.
//
// Usage (the CLI's `natmo run`):
//   natmo::SimulationOptions options;          // 10 s, RK4 at 1 kHz, ZOH 1 kHz
//   natmo::Simulator sim(model, task, options); // throws SimulationError
//   MyObserver observer;                        // optional, see RunObserver
//   natmo::RunResult result = sim.run(&observer);
//
// The loop. Time advances in integration steps of `dt` (the duration is
// rounded to a whole number of steps; the last step is always sampled). Every
// `control_period` (a whole multiple of dt) the controller samples the
// (sensed) state and computes tau = Law::torque(q, qd), held constant until
// the next sample (zero-order hold); with `continuous_control` it is
// evaluated at every RK4 stage instead (for energy tests). At each control
// sample the simulator also records the energy, checks convergence and
// stalls, and hands a Sample to the observer every `log_every` samples.
// After every integration step it checks the state for numerical trouble and
// every robot collision primitive (on moving bodies) against every scene
// object for penetration (the obstacle broad phase of model/broad_phase.hpp,
// clustered per body, then the exact distance).
//
// Ending a run: converged (stop_at_convergence), stalled (stop_on_stall; the
// stall is classified, see stall.hpp), collided (stop_on_collision),
// limit_exceeded (a joint faster than its velocity limit at a control
// sample, SimulationOptions::on_limit; see the limit watch below),
// diverged (NaN/inf state or torque, |qd_j| > max_joint_speed, a singular
// mass matrix: with the time, state and reason; no sample past it is
// logged), interrupted (observer), else timeout. An exception thrown by the
// observer ends the loop and propagates unchanged.
//
// The plant. With default PlantOptions it is exactly the controller's model.
// Options that make it differ, as the paper discusses:
//  - payload: a mass at the tip (COM offset and inertia in the tip frame)
//    the controller does not know (its gravity compensation misses it);
//  - friction: each joint's viscous and Coulomb friction from the model,
//    tau_f = -b qd - c tanh(qd / v_s). The sign is smoothed so that RK4 sees
//    a smooth right-hand side; v_s is friction_smoothing (1e-3 rad/s), raised
//    per joint to c dt / M_jj(q0) where the smoothed Coulomb law would
//    otherwise be too stiff for the explicit integrator (reported in
//    RunResult::friction_smoothing);
//  - encoder_resolution: the controller sees q rounded to multiples of it;
//  - velocity_noise: Gaussian noise (std dev, rad/s) added to the sensed qd,
//    from std::mt19937_64 seeded with `seed`;
//  - delay: the controller sees the measurement of the previous sample;
//  - joint_stops: hard mechanical stops at the position limits, as on a
//    real arm (off by default: the theorems are about the arm without
//    them, and a task keeps inside its limits with a `limits` barrier). The
//    stops are unilateral constraints (runtime/joint_stops.hpp): a joint
//    resting on a stop that the dynamics drive further in is held there by a
//    reaction acting through M^-1, and a joint that passes a limit in a step
//    is put back on it by an inelastic impact (kinetic energy is only
//    removed). Without
//    them an arm whose goal lies on a limit drifts past it, into states no
//    planner accepts.
// Sensing options and delay need sampled control (not continuous_control).
//
// The energy watch. E = 1/2 qd^T M qd + phi(q), plus the gravity potential
// of the plant when the task does not compensate gravity, all at the true
// state, using the plant's M (so with a payload or friction E is still
// logged, but dE/dt = -qd^T K2 qd no longer holds: EnergyWatch::exact says
// whether the run is one where it must). With an exact plant, continuous
// control and no saturation, dE/dt = -qd^T K2 qd <= 0.
//
// The limit watch (limit_watch.hpp): at every step the plant's acceleration
// (the stepper's first stage: forward dynamics under the applied torque),
// at every control sample qd and the command, against the model's velocity,
// acceleration and effort limits, into RunResult::limits.
//
// Allocation: everything is sized in the constructor and run()'s setup; the
// step loop does not allocate, except FCL for non-sphere collision pairs
// that are close enough to be measured, and when events are recorded.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/enum_list.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/payload.hpp"
#include "natmo/runtime/limit_watch.hpp"
#include "natmo/runtime/path_following.hpp"
#include "natmo/runtime/replanner.hpp"
#include "natmo/runtime/stall.hpp"

namespace natmo {

class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Integrator {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/integrator.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(Integrator)
// An integrator's word, or one of the other names of semi-implicit Euler
// ("semi-implicit-euler", "symplectic-euler").
std::optional<Integrator> parse_integrator(std::string_view name);

// How a run ended (the list is natmo/ir/enums/run_status.def).
using ir::RunStatus;

struct PlantOptions {
  Payload payload;
  bool friction = false;             // the model's viscous + Coulomb friction
  double friction_smoothing = 1e-3;  // v_s [rad/s or m/s], see above
  double encoder_resolution = 0.0;   // rad (or m); 0: exact positions
  double velocity_noise = 0.0;       // std dev [rad/s]; 0: exact velocities
  bool delay = false;                // one control sample of sensing delay
  bool joint_stops = false;          // hard stops at the position limits
  bool exact() const {
    return payload.mass == 0.0 && !friction && encoder_resolution == 0.0 &&
           velocity_noise == 0.0 && !delay;
  }
};

struct SimulationOptions {
  double duration = 10.0;        // s
  double dt = 1e-3;              // s, integration step
  double control_period = 1e-3;  // s, a whole multiple of dt
  Integrator integrator = Integrator::kRk4;
  bool continuous_control = false;  // law at every RK4 stage (no ZOH)
  PlantOptions plant;
  std::uint64_t seed = 1;  // velocity noise
  int log_every = 1;       // observer gets every Nth control sample; 0: none
  // The joint velocities at t = 0 [rad/s | m/s], one per joint; empty: at
  // rest (natmo sweep's sampled initial velocities, a sequence step's qd).
  Eigen::VectorXd initial_velocity;
  bool stop_at_convergence = true;
  bool stop_on_stall = true;      // `on stall` without replanning ends the run
  bool stop_on_collision = true;  // else penetrations are only recorded
  // Converged also needs ||qd|| below this [rad/s].
  double convergence_speed = 1e-2;
  // |qd_j| beyond this [rad/s] counts as a blow-up.
  double max_joint_speed = 1e3;
  // A joint faster than its velocity limit at a control sample: kStop ends
  // the run there as limit_exceeded (RunResult::limits.first_violation
  // says when, which joint, how fast), kReport only counts it. Unset: the
  // task's own (`on limit stop | report | govern`, ir::Task::on_limit;
  // default stop). Acceleration and effort violations are counted, never
  // stop. kGovern also keeps every law's command within governor_fraction of
  // the limits (Law::govern_limits) and stops as kStop does.
  std::optional<ir::LimitAction> on_limit;
  double governor_fraction = 0.99;
  StallClassifierSettings classifier;
  // Replanning, for a task with `on stall replan`: the planner (required by
  // such a task; natmo::make_replanner of natmo::planning gives OMPL's) and
  // how its path is followed.
  std::shared_ptr<const Replanner> replanner;
  PathFollowOptions follow;
  // > 0: each obstacle pair's influence is capped at this fraction of its
  // clearance at the task's full joint goal (Law::cap_influence_at), and each
  // waypoint law's at its waypoint, so that no obstacle term moves the
  // minimum off the goal: the goal is then the global minimum of phi. The
  // same cap at the start (and at the start of each waypoint's segment):
  // no barrier pushes where the motion begins.
  // 0: the influence distances as written.
  double goal_influence_cap = 0.5;
  // Law::set_scaled_saturation for every law of the run.
  bool scaled_saturation = false;
  // With `on stall replan`, a stall is also declared when phi has not
  // reached a new low for this long [s], even if the arm is not at rest
  // (StallDetector); 0: off.
  double no_progress_window = 3.0;
  // With `on stall replan`, a stall is also declared when phi has not
  // fallen by slow_progress_fraction of its low for slow_progress_window
  // seconds: the arm creeps on, far from its goal; 0 s: off.
  double slow_progress_window = 10.0;
  double slow_progress_fraction = 0.01;
  // Where a run starts, for a step of a sequence that goes on from the last
  // one's state (with initial_velocity its qd): the law's payload estimate
  // under `gravity adaptive` (Law::set_payload_estimate).
  PayloadParameters start_estimate = PayloadParameters::Zero();
};

// One control sample, handed to the observer. References are valid during
// the call only.
struct Sample {
  double t;
  const Eigen::VectorXd& q;  // true state
  const Eigen::VectorXd& qd;
  const Eigen::VectorXd& tau;  // the command applied from t on
  double potential;            // phi(q)
  double kinetic;              // 1/2 qd^T M qd
  double energy;               // potential + kinetic (+ gravity potential)
  // What drives the arm: "law", or "plan k" while following replan k
  // (1-based).
  std::string_view mode;
  const Eigen::VectorXd& term_values;  // w_i phi_i(q), in Task::terms order
  // The weighted obstacle potential on each scene object (all its pairs, of
  // every obstacle term), in Task::objects order (Law::object_values).
  const Eigen::VectorXd& object_values;
  // `gravity adaptive`: the law's payload estimate [m, m c] (else null).
  const PayloadParameters* payload_estimate = nullptr;
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void on_sample(const Sample& /*sample*/) {}
  // Polled at every control sample; true ends the run as kInterrupted.
  virtual bool interrupt_requested() { return false; }
};

struct StallEvent {
  double t = 0.0;             // when declared
  double window_start = 0.0;  // when the arm came to rest
  double speed = 0.0;         // ||qd|| at t
  double progress = 0.0;      // fraction of phi lost over the window
  Eigen::VectorXd q;
  StallDiagnosis diagnosis;
};

struct CollisionEvent {
  double t = 0.0;        // first step found penetrating
  double end_time = -1;  // first step found clear again (-1: still / run ended)
  int collision = -1;    // ArmModel::collisions index
  std::string link;
  int object = -1;  // Task::objects index
  std::string object_name;
  double depth = 0.0;  // deepest penetration seen [m], > 0
};

struct EnergyWatch {
  double initial = 0.0, final = 0.0;
  // Largest E(t_k) - E(t_{k-1}) over consecutive control samples (negative
  // when E fell at every sample), when, and relative to
  // max(|E(0)|, kEnergyFloor).
  double max_increase = 0.0;
  double max_increase_time = 0.0;
  double max_increase_relative = 0.0;
  // From rest under the zero-order hold, the first control period's command
  // has no damping in it while the potentials' pull changes: to leading order
  // E rises over it by T^4/8 a^T S a (a the start acceleration, S = -d
  // tau(q, 0)/dq), the hold's allowance. first_increase is E(t_1) - E(0);
  // max_excess is max_k (E(t_k) - E(t_{k-1}) - allowance_k), the allowance
  // 1.25 x hold_allowance on the first period and 0 after it.
  double hold_allowance = 0.0;
  double first_increase = 0.0;
  double max_excess = 0.0;
  double max_deviation = 0.0;           // max |E(t) - E(0)|
  double max_deviation_relative = 0.0;  // / max(|E(0)|, kEnergyFloor)
  bool gravity_included = false;        // the task does not compensate gravity
  // Whether dE/dt = -qd^T K2 qd must hold: exact plant, continuous control,
  // no saturation. Otherwise `note` says why not.
  bool exact = false;
  std::string note;
  static constexpr double kEnergyFloor = 1e-6;  // J
};

// One replan: when, why, what the planner did and how it ended.
struct ReplanEvent {
  int index = 0;  // 1-based, as in the mode column "plan k waypoint j"
  double t = 0.0;
  StallClass cause = StallClass::kUnclassified;
  ir::Planner planner = ir::Planner::kRrtConnect;
  PlanStatus status = PlanStatus::kError;
  double planning_time = 0.0;  // s, wall clock (IK included)
  double ik_time = 0.0;        // s, wall clock
  double simplify_time = 0.0;  // s, wall clock (part of planning_time)
  int ik_solutions = 0;        // task-space goal: goal configurations found
  double path_length = 0.0;    // rad, joint space, simplified path
  int waypoints = 0;
  // The path followed: from where the arm stalled, then the plan's
  // configurations (empty when none was solved).
  std::vector<Eigen::VectorXd> path;
  double path_duration = 0.0;  // s, the path timed at the limits
  // rad: how far its shallowest rounded corner cuts (each corner's rounding
  // starts at PathFollowOptions::max_deviation and is narrowed until it is
  // valid for the planner)
  double corner_deviation = 0.0;
  // > 0: the stalled configuration was not valid and the plan starts this
  // far from it [rad] (ReplanPlan::start_offset).
  double start_offset = 0.0;
  bool fine_replan = false;  // ReplanPlan::fine_replan
  // How the arm left the path: reached (handed back to the task's law),
  // stalled (stalled again), a planning failure, or how the run ended on it
  // (natmo/ir/enums/replan_outcome.def); none while the run is still on it.
  std::optional<ir::ReplanOutcome> outcome;
  double end_time = -1.0;  // when the path was left (-1: run ended on it)
  // The path's last configuration, and the task's obstacle potential there
  // with the object that gives most of it (-1: none): a path that ends inside
  // a barrier hands the arm to a law that holds it off that end.
  Eigen::VectorXd path_end;
  double end_barrier = 0.0;     // J
  int end_barrier_object = -1;  // Task::objects index
  std::string message;
};

struct Divergence {
  double t = 0.0;
  std::string reason;
  Eigen::VectorXd q, qd;  // the state where it was found
};

// `gravity adaptive`: the law's payload estimate at the end of a run
// against the plant's payload, theta = [m, m c] (natmo::payload_parameters),
// and their gravity torques Y(q) theta at the final q.
struct AdaptationReport {
  PayloadParameters estimate = PayloadParameters::Zero();
  PayloadParameters plant = PayloadParameters::Zero();
  double estimate_torque = 0.0;  // ||Y (estimate + known)|| [N m]
  double plant_torque = 0.0;     // ||Y plant|| [N m]
  // ||Y (estimate + known - plant)|| / max(||Y plant||, 1e-9 N m).
  double torque_error_relative = 0.0;
  double torque_error = 0.0;  // ||Y (estimate + known - plant)|| [N m]
};

struct RunResult {
  RunStatus status = RunStatus::kTimeout;
  double end_time = 0.0;  // simulated s
  std::optional<double> time_to_converge;
  std::vector<GoalError> final_errors;
  double final_speed = 0.0;
  Eigen::VectorXd final_q, final_qd;
  std::vector<StallEvent> stalls;
  std::vector<CollisionEvent> collisions;
  std::vector<ReplanEvent> replans;
  std::string failure;  // kFailed and the planner statuses: why, one sentence
  EnergyWatch energy;
  std::optional<Divergence> divergence;
  // Peak joint speed, acceleration and command against the arm's limits
  // (limit_watch.hpp).
  LimitReport limits;
  // `follow`: the largest distance of a followed point from its curve over
  // the control samples (at the true q), and when; -1: no curve.
  double max_curve_distance = -1.0;
  double max_curve_distance_time = 0.0;
  // `follow`: the largest speed along a curve (of its closest point's arc
  // length, between control samples), m/s; -1: no curve.
  double max_curve_speed = -1.0;
  long steps = 0;              // integration steps
  long control_samples = 0;    // law samples (not counting RK4 stages)
  long logged_samples = 0;     // samples handed to the observer
  long saturated_samples = 0;  // samples where the command hit a limit
  long governed_samples = 0;   // samples the limit governor bent
  long stop_hits = 0;          // steps where a joint was held at a hard stop
  std::optional<AdaptationReport> adaptation;  // `gravity adaptive`
  Eigen::VectorXd friction_smoothing;  // v_s per joint (empty: no friction)
  double wall_seconds = 0.0;
  double real_time_factor() const {
    return wall_seconds > 0.0 ? end_time / wall_seconds : 0.0;
  }
};

class Simulator {
 public:
  // Keeps references to model and task (both must outlive the simulator).
  // Throws SimulationError for bad options, LawError when the task does not
  // fit the model.
  Simulator(const ArmModel& model, const ir::Task& task,
            SimulationOptions options = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Runs from task.start, at rest unless options.initial_velocity says
  // otherwise. Each call starts afresh.
  RunResult run(RunObserver* observer = nullptr);
  // Convenience: on_sample returns false to interrupt.
  RunResult run(const std::function<bool(const Sample&)>& on_sample);

  const SimulationOptions& options() const { return options_; }
  // The plant's model: the controller's plus the payload.
  const ArmModel& plant_model() const { return plant_model_; }

 private:
  struct State;
  const ArmModel& model_;
  const ir::Task& task_;
  SimulationOptions options_;
  ArmModel plant_model_;
  std::unique_ptr<State> state_;
};

// The payload a task states for its plant (`plant payload`, ir::Task::
// plant_payload); mass 0 (none) when it states none. `natmo run` and
// `natmo test` simulate with it unless a payload is given to them.
Payload task_payload(const ir::Task& task);

// Turns on the plant features a task states (`plant stops`, `plant
// friction`) in `plant`; what is on already stays on (`--joint-stops`).
void add_task_plant_features(const ir::Task& task, PlantOptions& plant);

// "" when `control_period` is a whole multiple (at least 1) of `dt`, else
// what is wrong and the nearest valid choices; the simulator's rule, for
// front ends that check their options first.
std::string control_period_problem(double control_period, double dt);

}  // namespace natmo
