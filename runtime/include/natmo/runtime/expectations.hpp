// Evaluating a task's expectations (`expect ...`, ir::Expectation): which
// simulations they need, running them, and one verdict per expectation with
// the measured figure against its bound (what `natmo test` prints).
//
// In one thread:
//   std::vector<natmo::ExpectationOutcome> outcomes =
//       natmo::evaluate_expectations(model, task);
// In parallel (the CLI spreads the runs of every task over its threads):
//   ExpectationPlan plan = plan_expectations(model, task, options);
//   std::vector<RunRecord> records(plan.runs.size());
//   for (i ...) records[i] = execute_run(model, task, plan, i);  // any thread
//   outcomes = judge_expectations(model, task, plan, records);
//
// The runs. One from the task's own start when some expectation is not a
// sampled one, plus, for each sampled expectation (`from N random starts
// [within limits] seed S`), N runs from seeded random starts; sampled
// expectations with the same N, seed, start rule and duration share their
// runs. Random starts are the sweep's samples (sweep.hpp, draw_sample with
// the uniform sampler): start i comes from its own stream, seeded by (S, i);
// with `within limits` uniform between the joint's limits (a joint without
// limits: uniform in [-pi, pi] if revolute, start +- 0.5 m if prismatic);
// otherwise the task's start plus U(-0.5, 0.5) per joint, clipped to the
// limits. A start where a robot collision primitive penetrates a scene object
// is drawn again from the same stream (counted and reported).
//
// The plant: the task's `plant payload` (task_payload) when the options'
// plant carries none, else the options' payload.
// Every run keeps the simulator's stop criteria (stop at convergence, stop
// on stall, stop on collision) and the task's own control (zero-order hold
// at the control period, not continuous control). Durations: `duration`
// when positive, else default_duration(task) (the same as `natmo run`:
// 1.5 x the task's largest `within`, else 10 s); the runs of a sampled
// `converged within T` stop at T (plus one control period), since later
// convergence cannot pass.
//
// The checks (each against the run from the task's start unless sampled):
//   converged [within T]     status converged and time_to_converge <= T.
//                            The run's goal tolerance is the smallest
//                            tolerance of the task's `expect converged`s
//                            (see stall.hpp), so with several the time is
//                            that of the tightest one.
//   sampled converged        every run converged (within T): "97/100 ...".
//   no collision [sampled]   no CollisionEvent in the run(s).
//   stalled [as C]           without replanning: status stalled and the
//                            stall classified C; with `on stall replan`: some
//                            stall event of the run classified C.
//   energy nonincreasing     EnergyWatch::max_increase (largest rise between
//                            consecutive control samples) <= the tolerance in
//                            J; without one, <= 1e-9 x max(|E(0)|, 1e-6 J).
//   replans <= N             RunResult::replans.size() <= N.
//   status S                 to_string(RunResult::status) == S.
//   final q near v tol E     ||final_q - v||_2 <= E.
//   max torque <= X          max over control samples and joints of the
//                            applied |tau_j| (Sample::tau) <= X.
//   within limits            RunResult::limits: no control sample with a
//                            joint beyond its velocity, acceleration or
//                            effort limit, and the run not ended
//                            limit_exceeded; measured: the largest
//                            peak / limit, bound 1.
// Verdict kSkip: not evaluated because its run was interrupted (or never
// executed).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {

enum class Verdict {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/verdict.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(Verdict)

struct ExpectationOptions {
  // The simulator's settings for every run; its duration is replaced by the
  // rule above, its log_every by what the checks need.
  SimulationOptions simulation;
  double duration = 0.0;  // s; > 0: every run simulates this long
  // Random starts in collision drawn again, at most, per sampled set.
  int max_redraws = 1000;
  // When set and true, runs end as interrupted (their checks are skipped).
  const std::atomic<bool>* interrupt = nullptr;
};

// 1.5 x the largest `within` of the task's expectations, else 10 s.
double default_duration(const ir::Task& task);

// The expectation as the user would write it, for reports when
// ir::Expectation::text is empty ("expect converged within 6 s").
std::string describe(const ir::Expectation& expectation);

// The random starts of one sampled form (or of several sharing them).
struct StartSet {
  int count = 0;
  bool within_limits = false;
  std::uint64_t seed = 0;
  double duration = 0.0;  // s
  int first_run = 0;      // its runs are plan.runs[first_run, + count)
  int redrawn = 0;        // starts found in collision and drawn again
  std::string error;      // why fewer than count starts could be drawn
};

// One simulation the checks need.
struct PlannedRun {
  Eigen::VectorXd start;
  double duration = 0.0;       // s
  bool record_torque = false;  // a `max torque` check reads it
  int set = -1;                // -1: the run from the task's start
  int index = 0;               // within its set
};

struct ExpectationPlan {
  ExpectationOptions options;
  std::vector<PlannedRun> runs;  // the task-start run first, when needed
  std::vector<StartSet> sets;
  // Per task.expectations entry: -1 the task-start run, else its set.
  std::vector<int> set_of;
  int nominal_run = -1;  // index into runs, -1 when no check needs it
};

// What the checks read from one run.
struct RunRecord {
  bool executed = false;
  std::string error;  // the simulator refused the task (message)
  RunResult result;
  double max_torque = 0.0;  // max_t max_j |tau_j| (record_torque only)
  int max_torque_joint = -1;
  double max_torque_time = 0.0;

  // Keeps the largest |tau_j| so far, with its joint and time t.
  void record_torque(const Eigen::VectorXd& tau, double t) {
    for (Eigen::Index j = 0; j < tau.size(); ++j) {
      const double magnitude = std::abs(tau[j]);
      if (max_torque_joint < 0 || magnitude > max_torque) {
        max_torque = magnitude;
        max_torque_joint = static_cast<int>(j);
        max_torque_time = t;
      }
    }
  }
};

struct ExpectationOutcome {
  ir::ExpectKind kind = ir::ExpectKind::kConverged;
  ir::SourceLoc loc;
  std::string text;  // as written (or describe())
  Verdict verdict = Verdict::kSkip;
  // Measured figure against the bound, one line:
  // "converged in 2.31 s (bound 6 s)", "97/100 converged within 8 s".
  std::string message;
  double measured = std::numeric_limits<double>::quiet_NaN();  // SI
  double bound = std::numeric_limits<double>::quiet_NaN();     // SI
  int runs = 0;  // simulations it read
  int held = 0;  // of them, where it held
};

// Decides the runs and draws the random starts (deterministic).
ExpectationPlan plan_expectations(const ArmModel& model, const ir::Task& task,
                                  const ExpectationOptions& options = {});

// Runs plan.runs[run] with its own Simulator; safe to call for different
// runs from several threads at once (model and task are only read). Never
// throws for a task the simulator refuses (RunRecord::error says why).
// `observer`, when given, is handed every control sample too (a report's
// replay of the run).
RunRecord execute_run(const ArmModel& model, const ir::Task& task,
                      const ExpectationPlan& plan, int run,
                      RunObserver* observer = nullptr);

// One outcome per task.expectations entry, in order. `records` has one entry
// per plan.runs entry.
std::vector<ExpectationOutcome> judge_expectations(
    const ArmModel& model, const ir::Task& task, const ExpectationPlan& plan,
    const std::vector<RunRecord>& records);

// All three in the calling thread.
std::vector<ExpectationOutcome> evaluate_expectations(
    const ArmModel& model, const ir::Task& task,
    const ExpectationOptions& options = {});

// The random start rule above; draws until `count` starts are clear of the
// task's scene or `max_redraws` were rejected. `redrawn` (optional) gets the
// number rejected.
std::vector<Eigen::VectorXd> draw_random_starts(
    const ArmModel& model, const ir::Task& task, int count, bool within_limits,
    std::uint64_t seed, int max_redraws, int* redrawn = nullptr);

// Whether some robot collision primitive on a moving body penetrates one of
// `objects` at q (the simulator's collision rule).
bool penetrates_scene(const ArmModel& model,
                      const std::vector<ir::SceneObject>& objects,
                      const Eigen::VectorXd& q);

}  // namespace natmo
