// The sweep engine: sampled starts (and targets, initial velocities) of a
// task, each run to its end and classified, and the estimates of how often
// each outcome happens, with 95 % intervals; `natmo sweep` and the sampled
// expectations (`expect converged from N random starts`) run on it.
//
// Samples. Sample `index` of a sweep depends only on (seed, index): its unit
// point in [0, 1)^d comes from the Halton sequence at `index` (shifted by a
// seeded offset) or from std::mt19937_64(sample_seed(seed, index)), so any
// split of the indices over threads, MPI ranks or job-array shards gives the
// same samples. The coordinates, in order: the start (one per joint), the
// initial velocity (one per joint, when sampled), the target (3). A start in
// which the robot penetrates the scene is drawn again from the sample's own
// stream (uniform), up to max_redraws times: the starts are uniform over the
// region's collision-free part.
//
// Cells. Each parameter axis (`damping`, `stiffness`, `TERM.PROPERTY`, see
// set_task_property) has a list of values; a cell is one value per axis
// (the full product, or the axes taken together). Every cell sees the same
// samples (common random numbers), so that differences between cells are
// the parameters', not the sampling's.
//
// Estimates. In a cell of n samples, k of one outcome: the fraction k / n
// with its 95 % Wilson score interval. The stopping rule (precision p): the
// samples of a cell are taken in batches of indices [0, b), [b, 2b), ...;
// after each batch the cell stops when every outcome's interval is narrower
// than p; the kept count is therefore a function of the outcomes in index
// order only, whatever the number of threads or processes
// (stopping_count).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/enum_list.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {

enum class SweepOutcome {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/sweep_outcome.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(SweepOutcome)

enum class SweepSampler {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/sweep_sampler.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(SweepSampler)

enum class StartRegion {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/start_region.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(StartRegion)

enum class TargetRegion {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/target_region.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(TargetRegion)

// A sweep set up wrongly (an unknown property, a value of the wrong size):
// the message names the setting and the fix.
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether a run that ended so is a stall of the law (any stalled_ class).
bool is_stall(SweepOutcome outcome);
// How a run ended, as a sweep counts it.
SweepOutcome sweep_outcome(const RunResult& result);

// ---- Sampling ----

// The seed of sample `index`'s own stream (SplitMix64 of both).
std::uint64_t sample_seed(std::uint64_t seed, std::uint64_t index);
// The radical inverse of `index` in `base` (the Halton coordinate), [0, 1).
double radical_inverse(std::uint64_t index, int base);
// Sample `index`'s point in [0, 1)^dim (dim <= 64).
Eigen::VectorXd unit_point(SweepSampler sampler, std::uint64_t seed,
                           std::uint64_t index, int dim);

struct SweepSpace {
  SweepSampler sampler = SweepSampler::kUniform;
  std::uint64_t seed = 1;
  StartRegion starts = StartRegion::kLimits;
  // kAround: each joint within +- this of the task's start [rad | m]; also
  // the half width for kLimits on a joint without limits (revolute: [-pi, pi]).
  double start_radius = 0.5;
  double initial_speed = 0.0;  // > 0: each qd_j uniform in +- this
  TargetRegion targets = TargetRegion::kNone;
  int target_term = -1;  // the point goal moved (Task::terms index)
  Eigen::Vector3d half_width = Eigen::Vector3d::Zero();  // kBox, kGrid [m]
  int grid_nodes = 2;      // kGrid: nodes per axis of nonzero half width
  double radius = 0.0;     // kSphere, kCircle [m]
  int max_redraws = 1000;  // per sample
};

// The point goal of the task a target region moves: the term named `name`,
// or (empty name) its only point goal; throws SweepError.
int point_goal_term(const ir::Task& task, std::string_view name);
// The measure of the target region [m^d, d = its dimension] and d: the box's
// volume over its axes of nonzero width, the sphere's area, the circle's
// length; 0 and 0 for kNone.
double target_measure(const SweepSpace& space, int* dimension = nullptr);

struct SweepDraw {
  Eigen::VectorXd start, velocity;  // velocity empty: at rest
  std::optional<Eigen::Vector3d> target;
  int redraws = 0;    // starts in collision drawn again
  bool clear = true;  // false: max_redraws reached, start in collision
};

SweepDraw draw_sample(const ArmModel& model, const ir::Task& task,
                      const SweepSpace& space, std::uint64_t index);

// ---- Parameters ----

// Sets the task property `name` to `value`:
//   damping                 K2 = v I (one value) or diag(v) (one per joint)
//   stiffness               every goal's stiffness, v I or diag(v)
//   TERM.stiffness          that goal's
//   TERM.weight             the term's weight (one value)
//   TERM.gain               an avoid term's gain (Khatib's eta) or a
//                           barrier's gain
//   TERM.influence          an avoid term's influence distance [m]
//   TERM.margin             a barrier's margin
//   stall.velocity | stall.window | stall.progress
// Throws SweepError for an unknown name (listing the names the task has), a
// value of the wrong size, or a value the IR rejects (ir::validate).
void set_task_property(const ArmModel& model, ir::Task& task,
                       std::string_view name, const Eigen::VectorXd& value);
// The names set_task_property takes for this task.
std::vector<std::string> task_property_names(const ir::Task& task);

struct SweepAxis {
  std::string name;
  std::vector<Eigen::VectorXd> values;  // each of one entry, or per joint
};

// The cells, each a value index per axis: the full product (last axis
// fastest), or with `paired` the i-th value of every axis together (the
// axes must have as many values). One cell of no axis when there is none.
std::vector<std::vector<int>> sweep_cells(const std::vector<SweepAxis>& axes,
                                          bool paired);

// ---- Running ----

struct SweepRecord {
  int cell = 0;
  std::int64_t index = 0;
  SweepDraw draw;
  SweepOutcome outcome = SweepOutcome::kNotRun;
  RunStatus status = RunStatus::kInterrupted;
  double end_time = 0.0;                                  // simulated s
  std::optional<double> time_to_goal;                     // converged: when
  Eigen::VectorXd final_q;                                // empty when not run
  Eigen::Vector3d final_point = Eigen::Vector3d::Zero();  // goal or tip point
  double final_error = 0.0;  // the largest goal error / its tolerance
  // Some control sample beyond a velocity, acceleration or effort limit
  // (RunResult::limits), whether or not that ended the run.
  bool beyond_limits = false;
  std::string error;  // kNotRun: why
};

// Runs one sample of `task` (the cell's task): draws it, simulates from it
// and classifies the end. Safe from several threads at once. Never throws
// for a task the simulator refuses (SweepRecord::error says why).
SweepRecord run_sample(const ArmModel& model, const ir::Task& task,
                       const SweepSpace& space,
                       const SimulationOptions& simulation, int cell,
                       std::uint64_t index);

// ---- Estimates ----

struct Interval {
  double lower = 0.0, upper = 1.0;
};
inline constexpr double kZ95 = 1.959963984540054;
// The Wilson score interval of k successes in n trials (n = 0: [0, 1]).
Interval wilson_interval(long k, long n, double z = kZ95);

// Whether every outcome's interval (counts indexed by SweepOutcome, of n
// samples; missing entries 0) is narrower than `precision`.
bool intervals_narrower(const std::vector<long>& counts, long n,
                        double precision);

// The samples a cell keeps under the stopping rule: `outcomes` in index
// order; the first multiple of `batch` (or the end) at which every
// outcome's interval is narrower than `precision`; all with precision <= 0.
long stopping_count(const std::vector<SweepOutcome>& outcomes, long batch,
                    double precision);

struct OutcomeShare {
  SweepOutcome outcome = SweepOutcome::kConverged;
  long count = 0;
  double fraction = 0.0;
  Interval interval;
};

// A distinct equilibrium: stall points within `radius` (joint space, max
// norm) of one another, chained (single linkage).
struct StallCluster {
  SweepOutcome outcome = SweepOutcome::kStalledUnclassified;  // most common
  long count = 0;
  double share = 0.0;  // of the cell's samples: its basin's share
  Interval interval;
  Eigen::VectorXd q;                                // mean final q
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // mean final point
  std::int64_t first_index = 0;
};

struct CellSummary {
  int cell = 0;
  long samples = 0;                  // kept
  std::vector<OutcomeShare> shares;  // every outcome seen, in enum order
  long stalls = 0;
  long beyond_limits = 0;              // samples that passed a joint limit
  Interval stall_interval;             // of the stall fraction
  std::vector<StallCluster> clusters;  // largest first
  // Target-space goals: the stall fraction x the target region's measure,
  // with its interval [m^d].
  double stall_measure = 0.0;
  Interval stall_measure_interval;
  std::optional<double> median_time_to_goal;
};

// The summary of one cell's `records` (index order, already cut by
// stopping_count).
CellSummary summarize_cell(int cell, const std::vector<SweepRecord>& records,
                           double cluster_radius, double region_measure);

// Sorts records by (cell, index) and, with precision > 0, keeps per cell the
// stopping_count(...) first; checks that each cell's indices are 0, 1, ...
// without gaps or repeats (throws SweepError naming the first problem).
std::vector<SweepRecord> finalize_records(std::vector<SweepRecord> records,
                                          int cells, long batch,
                                          double precision);

}  // namespace natmo
