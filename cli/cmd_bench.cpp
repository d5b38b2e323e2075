// natmo bench mbm DIR: the clutter benchmark. Runs MotionBenchMaker problems
// (MoveIt scene + request YAML, joint-space start and goal) on the built-in
// panda through the normal compiler and runtime path, three ways:
//   potential  natural motion only (joint goal, obstacle and limit terms);
//   hybrid     the same with `on stall replan` (the product);
//   plan       plan with OMPL from the start, then follow the plan.
// Each problem becomes a task in natmo's own language, compiled in memory
// and simulated; the table and DIR-independent JSON report success rates,
// replans, planning, compute and simulated times and joint-space path
// lengths. Problems whose start or goal is not valid for the panda's sphere
// model are reported apart, not counted as failures.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "command.hpp"
#include "json_output.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/mbm/mbm_problem.hpp"
#include "natmo/model/motion_limits.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo/planning/replan.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/path_following.hpp"
#include "natmo/runtime/path_timing.hpp"
#include "natmo/runtime/simulation.hpp"
#include "option_checks.hpp"
#include "output_file.hpp"
#include "report_html.hpp"
#include "text_table.hpp"

namespace natmo::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

enum class Mode { kPotential, kHybrid, kPlan };
constexpr Mode kAllModes[] = {Mode::kPotential, Mode::kHybrid, Mode::kPlan};

std::string_view mode_name(Mode mode) {
  switch (mode) {
    case Mode::kPotential:
      return "potential";
    case Mode::kHybrid:
      return "hybrid";
    case Mode::kPlan:
      return "plan";
  }
  return "?";
}

// The task every problem is run as. The defaults are chosen for the Panda
// (docs/benchmarks.md explains them): a joint goal with `speed limits`, so
// that the arm moves at its joints' limits, and the damping that `speed`
// derives (--speed none writes the soft, overdamped goal of earlier rounds
// with --damping instead); a strong barrier (10 cm, 2e-2), which the runtime
// narrows near the goal so that grasp poses 1-3 cm from a shelf stay the
// minimum; and no joint-limit barrier: a third of MotionBenchMaker's goals lie
// exactly on a joint limit, where a barrier is infinite (--limit-margin adds
// one; the plant's hard stops hold the arm inside its limits).
struct TaskSettings {
  std::string stiffness;         // empty: the default for `speed` (below)
  std::string speed = "limits";  // the goal's `speed`; "none": without
  std::string damping = "diag(12, 12, 10, 8, 4, 4, 3)";  // without speed
  std::string on_limit = "govern";  // the task's `on limit`
  double influence = 0.1;           // m
  double avoid_gain = 2e-2;         // FIRAS eta
  double limit_margin = 0;          // rad; 0: no `limits` statement
  double limit_gain = 1e-3;
  double tolerance = 0.01;  // rad, ||q - q*||
  std::string planner = "rrtconnect";
  double plan_time = 1.0;  // s per attempt
  int attempts = 3;
  bool no_ahead = false;    // --no-ahead: `on stall replan` without `ahead`
  double duration = 120.0;  // s simulated (stops at convergence)
  // The runtime's and the planner's defaults (SimulationOptions,
  // PathFollowOptions, ReplanOptions), as options.
  double goal_cap = SimulationOptions{}.goal_influence_cap;
  double margin = ReplanOptions{}.margin;
  double spacing = ReplanOptions{}.waypoint_spacing;
  double raised_margin = ReplanOptions{}.raised_margin_fraction;
  double resolution = ReplanOptions{}.resolution;
  double range_fraction = ReplanOptions{}.range_fraction;
  double limit_fraction = PathFollowOptions{}.limit_fraction;
  double tracking_frequency = PathFollowOptions{}.tracking_frequency;
  double corner_deviation = PathFollowOptions{}.max_deviation;
  bool scaled_saturation = false;  // SimulationOptions::scaled_saturation
};

// The goal stiffness without --stiffness: near the goal with `speed` (its
// pull is limited far from it), or the soft goal without.
constexpr const char* kSpeedStiffness = "diag(100, 100, 60, 60, 10, 10, 4)";
constexpr const char* kSoftStiffness = "diag(8, 8, 8, 8, 0.75, 0.75, 0.75)";
std::string goal_stiffness(const TaskSettings& s) {
  if (!s.stiffness.empty()) return s.stiffness;
  return s.speed != "none" ? kSpeedStiffness : kSoftStiffness;
}

struct BenchOptions {
  std::string suite;  // "mbm"
  std::string dir;
  int limit = -1;
  std::vector<std::string> families;
  std::vector<std::string> modes;
  int jobs = 1;
  std::string json;  // default bench_mbm.json (in --out when given)
  std::string out;
  std::string report;     // the HTML page of the plots per family
  std::string tasks_dir;  // --write-tasks: each problem's hybrid task source
  bool progress = false;
  bool quiet = false;
  std::uint64_t seed = 1;
  TaskSettings task;
  // Potential mode's own: natural motion alone, the law as the theory writes
  // it (a soft goal, no speed profile, the limits reported rather than
  // governed: a governed soft goal leaves no room to brake at a barrier), and
  // a wider obstacle influence. The rest as `task`.
  std::string potential_speed = "none";
  std::string potential_on_limit = "report";
  double potential_influence = 0.4;  // m
  TaskSettings potential_task() const {
    TaskSettings t = task;
    t.speed = potential_speed;
    t.on_limit = potential_on_limit;
    t.influence = potential_influence;
    return t;
  }
};

// One problem in one mode.
struct ModeRun {
  bool ran = false;
  std::string status;  // RunStatus, or "error"
  bool success = false;
  int replans = 0;
  std::vector<double> planning_times;  // s, per replan
  // Per replan, where its planning time went and what it planned: the
  // figures behind the planning and time-to-goal quantiles.
  struct Replan {
    double t = 0.0;                 // s simulated, when it planned
    double ik_time = 0.0;           // s wall, of planning_time
    double simplify_time = 0.0;     // s wall, of planning_time
    double path_duration = 0.0;     // s, the path timed at the limits
    double path_length = 0.0;       // rad
    double corner_deviation = 0.0;  // rad
    int waypoints = 0;
    bool fine_replan = false;  // ReplanEvent::fine_replan
  };
  std::vector<Replan> replan_details;
  double compute_time = 0.0;           // s wall: compile + simulate
  double simulated_time = 0.0;         // s
  std::optional<double> time_to_goal;  // s simulated
  double path_length = 0.0;            // rad, joint space, executed
  int collisions = 0;
  double final_error = 0.0;  // rad, ||q - q*|| at the end
  std::string cause;         // why not a success (empty on success)
  // The run's peaks against the joints' limits (RunResult::limits): the
  // largest peak / limit over the joints, and whether any sample broke one.
  double velocity_ratio = 0.0, acceleration_ratio = 0.0, effort_ratio = 0.0;
  bool velocity_violated = false, acceleration_violated = false,
       effort_violated = false;
};

struct ProblemResult {
  MbmProblemFiles files;
  std::string invalid;       // why start or goal is not valid (then not run)
  std::string error;         // the problem could not be read or compiled
  std::string output_error;  // its --write-tasks file could not be written
  double start_clearance = 0, goal_clearance = 0;  // m, to the scene
  // s: the straight-line move at the joints' velocity and acceleration
  // limits, each joint trapezoidal, the slowest setting the time
  // (straight_line_time): a lower bound that ignores the obstacles.
  double limit_bound = 0;
  std::map<Mode, ModeRun> runs;
};

// Numbers as natmo's source text: exact enough to round-trip.
std::string number_text(double value) { return fmt::format("{}", value); }

std::string vector_text(const Eigen::VectorXd& q) {
  std::vector<std::string> items;
  for (double v : q) items.push_back(number_text(v));
  return fmt::format("[{}]", fmt::join(items, ", "));
}

std::string task_source(const std::string& scene_path,
                        const Eigen::VectorXd& start,
                        const Eigen::VectorXd& goal, const TaskSettings& s,
                        bool replan) {
  std::string text = "use robot panda\n";
  text += fmt::format("scene clutter from \"{}\"\n", scene_path);
  text += "task problem {\n  scene clutter\n";
  text += fmt::format("  start q {}\n", vector_text(start));
  const bool speed = s.speed != "none";
  text += fmt::format("  goal q {} stiffness {}{}\n", vector_text(goal),
                      goal_stiffness(s), speed ? " speed " + s.speed : "");
  text += fmt::format("  avoid scene influence {} gain {}\n",
                      number_text(s.influence), number_text(s.avoid_gain));
  if (s.limit_margin > 0) {
    text += fmt::format("  limits margin {} gain {}\n",
                        number_text(s.limit_margin), number_text(s.limit_gain));
  }
  if (!speed) text += fmt::format("  damping {}\n", s.damping);
  text += "  gravity compensate\n";
  // A real arm's hard stops: about a third of the goals lie on a limit.
  text += "  plant stops\n";
  text += fmt::format("  on limit {}\n", s.on_limit);
  if (replan) {
    text += fmt::format("  on stall replan{} with {} within {} s attempts {}\n",
                        s.no_ahead ? "" : " ahead", s.planner,
                        number_text(s.plan_time), s.attempts);
  }
  text += fmt::format("  expect converged tolerance {}\n}}\n",
                      number_text(s.tolerance));
  return text;
}

struct CompiledTask {
  std::unique_ptr<compiler::Compilation> compilation;
  ir::Program program;
  const ir::Task* task = nullptr;
  std::string errors;          // rendered diagnostics when it failed
  bool invalid_state = false;  // failed because start/goal is not valid
};

// The URDF loader's console capture is not thread-safe, and every
// compilation loads the robot: compile one task at a time.
std::mutex g_compile_mutex;

CompiledTask compile_task(const std::string& name, const std::string& text) {
  std::lock_guard<std::mutex> lock(g_compile_mutex);
  CompiledTask out;
  out.compilation = compiler::load_string(name, text);
  compiler::Compilation& c = *out.compilation;
  compiler::check_if_parsed(c);
  if (c.diags.has_errors()) {
    out.errors = c.diags.render();
    out.invalid_state =
        c.diags.has(compiler::DiagnosticKind::kStartInCollision) ||
        c.diags.has(compiler::DiagnosticKind::kOutsideJointLimits);
    return out;
  }
  try {
    compiler::LowerOptions options;
    options.task = "problem";
    out.program = compiler::lower(c, options);
    out.task = out.program.find_task("problem");
  } catch (const compiler::LowerError& e) {
    out.errors = e.what();
  }
  if (!out.task && out.errors.empty()) out.errors = "task was not lowered";
  return out;
}

// The first error line of rendered diagnostics.
std::string first_line(const std::string& text) {
  const std::size_t end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

// Joint-space length of the executed motion, summed over control samples.
class PathObserver : public RunObserver {
 public:
  void on_sample(const Sample& s) override {
    if (has_last_) length_ += (s.q - last_).norm();
    last_ = s.q;
    has_last_ = true;
  }
  double length() const { return length_; }

 private:
  Eigen::VectorXd last_;
  bool has_last_ = false;
  double length_ = 0.0;
};

// Why a run is not a success, short enough to be counted.
std::string failure_cause(const RunResult& r) {
  std::string cause(to_string(r.status));
  if (r.status == RunStatus::kStalled && !r.stalls.empty())
    cause +=
        " (" + std::string(to_string(r.stalls.back().diagnosis.kind)) + ")";
  if (r.status == RunStatus::kFailed && !r.replans.empty())
    cause += fmt::format(" (last replan {})",
                         r.replans.back().outcome
                             ? to_string(*r.replans.back().outcome)
                             : std::string_view());
  if (r.status == RunStatus::kConverged && !r.collisions.empty())
    cause = "collided (recorded, converged)";
  return cause;
}

ModeRun run_mode(const ArmModel& model, const ProblemResult& problem,
                 const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                 const BenchOptions& options, Mode mode,
                 const CompiledTask* potential_task) {
  ModeRun run;
  run.ran = true;
  const auto begin = Clock::now();
  CompiledTask own;
  const CompiledTask* compiled = potential_task;
  if (mode != Mode::kPotential) {
    own = compile_task(problem.files.id() + ".natmo",
                       task_source(fs::absolute(problem.files.scene).string(),
                                   start, goal, options.task, /*replan=*/true));
    compiled = &own;
  }
  if (!compiled->task) {
    run.status = "error";
    run.cause = "compile error: " + first_line(compiled->errors);
    return run;
  }
  SimulationOptions sim;
  sim.duration = options.task.duration;
  sim.seed = options.seed;
  sim.log_every = 1;
  sim.follow.plan_at_start = mode == Mode::kPlan;
  sim.goal_influence_cap = options.task.goal_cap;
  // The task's `plant stops` (task_source writes it), as natmo run reads it.
  add_task_plant_features(*compiled->task, sim.plant);
  ReplanOptions replan;
  replan.margin = options.task.margin;
  replan.waypoint_spacing = options.task.spacing;
  replan.raised_margin_fraction = options.task.raised_margin;
  replan.resolution = options.task.resolution;
  replan.range_fraction = options.task.range_fraction;
  sim.scaled_saturation = options.task.scaled_saturation;
  sim.follow.limit_fraction = options.task.limit_fraction;
  sim.follow.tracking_frequency = options.task.tracking_frequency;
  sim.follow.max_deviation = options.task.corner_deviation;
  PathObserver observer;
  RunResult r;
  try {
    sim.replanner = make_replanner(replan);
    Simulator simulator(model, *compiled->task, sim);
    r = simulator.run(&observer);
  } catch (const std::exception& e) {
    run.status = "error";
    run.cause = std::string("simulator: ") + e.what();
    return run;
  }
  run.compute_time =
      std::chrono::duration<double>(Clock::now() - begin).count();
  run.status = std::string(to_string(r.status));
  run.collisions = static_cast<int>(r.collisions.size());
  run.success = r.status == RunStatus::kConverged && r.collisions.empty();
  run.replans = static_cast<int>(r.replans.size());
  for (const ReplanEvent& e : r.replans) {
    run.planning_times.push_back(e.planning_time);
    run.replan_details.push_back(
        {e.t, e.ik_time, e.simplify_time, e.path_duration, e.path_length,
         e.corner_deviation, e.waypoints, e.fine_replan});
  }
  run.simulated_time = r.end_time;
  run.time_to_goal = r.time_to_converge;
  run.path_length = observer.length();
  run.final_error = (r.final_q - goal).norm();
  run.velocity_ratio = r.limits.velocity.max_ratio;
  run.acceleration_ratio = r.limits.acceleration.max_ratio;
  run.effort_ratio = r.limits.effort.max_ratio;
  run.velocity_violated = r.limits.velocity.violation_samples > 0;
  run.acceleration_violated = r.limits.acceleration.violation_samples > 0;
  run.effort_violated = r.limits.effort.violation_samples > 0;
  if (!run.success) run.cause = failure_cause(r);
  return run;
}

ProblemResult run_problem(const ArmModel& model, const MbmProblemFiles& files,
                          const std::vector<Mode>& modes,
                          const BenchOptions& options) {
  ProblemResult result;
  result.files = files;
  Eigen::VectorXd start, goal;
  try {
    const MbmRequest request = read_mbm_request(files.request);
    start = mbm_joint_vector(model, request.start, "start", files.request);
    goal = mbm_joint_vector(model, request.goal, "goal", files.request);
  } catch (const MbmError& e) {
    result.error = e.what();
    return result;
  }
  if (!options.tasks_dir.empty()) {
    // The task as natmo source, to rerun one problem with `natmo run`.
    const fs::path file =
        fs::path(options.tasks_dir) /
        fmt::format("{}_{:04d}.natmo", files.family, files.number);
    try {
      write_output_file(file, task_source(fs::absolute(files.scene).string(),
                                          start, goal, options.task,
                                          /*replan=*/true));
    } catch (const OutputError& e) {
      result.output_error = e.what();
    }
  }
  // The natural-motion task, compiled first: the compiler rejects a start in
  // collision or outside the limits, which makes the problem invalid.
  const auto begin = Clock::now();
  CompiledTask potential =
      compile_task(files.id() + ".natmo",
                   task_source(fs::absolute(files.scene).string(), start, goal,
                               options.potential_task(), /*replan=*/false));
  const double compile_seconds =
      std::chrono::duration<double>(Clock::now() - begin).count();
  if (!potential.task) {
    if (potential.invalid_state) {
      // The diagnostic names the start or the goal itself.
      result.invalid = "compiler: " + first_line(potential.errors);
    } else {
      result.error = first_line(potential.errors);
    }
    return result;
  }
  // The whole sphere model, self-collision included, touching allowed.
  CollisionChecker checker(model, potential.task->objects);
  const std::pair<const char*, const Eigen::VectorXd*> states[] = {
      {"start", &start}, {"goal", &goal}};
  for (const auto& [what, q] : states) {
    const Contact contact = checker.first_contact(*q);
    if (contact.kind != Contact::Kind::kNone) {
      result.invalid = fmt::format(
          "{}: {}", what, contact.describe(model, &potential.task->objects));
      return result;
    }
  }
  {
    Eigen::VectorXd velocity, acceleration;
    motion_limits(model, start, 1.0, velocity, acceleration);
    result.limit_bound =
        straight_line_time(start, goal, velocity, acceleration);
  }
  result.start_clearance = checker.min_object_clearance(start);
  result.goal_clearance = checker.min_object_clearance(goal);
  for (Mode mode : modes) {
    ModeRun run =
        run_mode(model, result, start, goal, options, mode, &potential);
    if (mode == Mode::kPotential) run.compute_time += compile_seconds;
    result.runs[mode] = std::move(run);
  }
  return result;
}

// ---- Statistics ----

double quantile(std::vector<double> values, double p) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double position = p * static_cast<double>(values.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(position));
  const std::size_t high = std::min(low + 1, values.size() - 1);
  const double w = position - static_cast<double>(low);
  return (1.0 - w) * values[low] + w * values[high];
}

Json number_or_null(double value) {
  return std::isfinite(value) ? Json(value) : Json();
}

struct ModeSummary {
  int problems = 0;  // valid problems run
  int successes = 0;
  int replanned = 0;
  int errors = 0;
  std::vector<double> planning_times;  // every replan
  std::vector<double> compute_times;
  std::vector<double> times_to_goal;  // successes
  std::vector<double> bounds;         // every problem run: limit_bound
  std::vector<double> bound_ratios;   // successes: time_to_goal / limit_bound
  std::vector<double> path_lengths;   // successes
  std::vector<double> velocity_ratios, acceleration_ratios;  // every run
  int velocity_violations = 0, acceleration_violations = 0,
      effort_violations = 0;          // runs with a sample beyond a limit
  std::map<std::string, int> causes;  // failures by cause
};

ModeSummary summarize(const std::vector<ProblemResult>& results, Mode mode) {
  ModeSummary s;
  for (const ProblemResult& p : results) {
    const auto it = p.runs.find(mode);
    if (it == p.runs.end() || !it->second.ran) continue;
    const ModeRun& run = it->second;
    ++s.problems;
    if (run.status == "error") ++s.errors;
    if (run.success) ++s.successes;
    if (run.replans > 0) ++s.replanned;
    s.planning_times.insert(s.planning_times.end(), run.planning_times.begin(),
                            run.planning_times.end());
    s.compute_times.push_back(run.compute_time);
    s.bounds.push_back(p.limit_bound);
    s.velocity_ratios.push_back(run.velocity_ratio);
    s.acceleration_ratios.push_back(run.acceleration_ratio);
    s.velocity_violations += run.velocity_violated;
    s.acceleration_violations += run.acceleration_violated;
    s.effort_violations += run.effort_violated;
    if (run.success) {
      if (run.time_to_goal) {
        s.times_to_goal.push_back(*run.time_to_goal);
        if (p.limit_bound > 0)
          s.bound_ratios.push_back(*run.time_to_goal / p.limit_bound);
      }
      s.path_lengths.push_back(run.path_length);
    } else {
      ++s.causes[run.cause];
    }
  }
  return s;
}

Json summary_json(const ModeSummary& s) {
  const double n = std::max(1, s.problems);
  Json j;
  j["problems"] = s.problems;
  j["successes"] = s.successes;
  j["success_rate"] = s.successes / n;
  j["replanned"] = s.replanned;
  j["replanned_fraction"] = s.replanned / n;
  j["errors"] = s.errors;
  j["replans"] = s.planning_times.size();
  j["planning_time_median"] = number_or_null(quantile(s.planning_times, 0.5));
  j["planning_time_p95"] = number_or_null(quantile(s.planning_times, 0.95));
  j["compute_time_median"] = number_or_null(quantile(s.compute_times, 0.5));
  j["time_to_goal_median"] = number_or_null(quantile(s.times_to_goal, 0.5));
  j["time_to_goal_p95"] = number_or_null(quantile(s.times_to_goal, 0.95));
  j["limit_bound_median"] = number_or_null(quantile(s.bounds, 0.5));
  j["bound_ratio_median"] = number_or_null(quantile(s.bound_ratios, 0.5));
  j["path_length_median"] = number_or_null(quantile(s.path_lengths, 0.5));
  j["velocity_ratio_median"] = number_or_null(quantile(s.velocity_ratios, 0.5));
  j["velocity_ratio_max"] = number_or_null(quantile(s.velocity_ratios, 1.0));
  j["acceleration_ratio_median"] =
      number_or_null(quantile(s.acceleration_ratios, 0.5));
  j["acceleration_ratio_max"] =
      number_or_null(quantile(s.acceleration_ratios, 1.0));
  j["limit_violations"] = {{"velocity", s.velocity_violations},
                           {"acceleration", s.acceleration_violations},
                           {"effort", s.effort_violations}};
  Json causes = Json::object();
  for (const auto& [cause, count] : s.causes) causes[cause] = count;
  j["failure_causes"] = causes;
  return j;
}

Json run_json(const ModeRun& run) {
  Json j;
  j["status"] = run.status;
  j["success"] = run.success;
  j["replans"] = run.replans;
  j["planning_times"] = run.planning_times;
  Json details = Json::array();
  for (const ModeRun::Replan& e : run.replan_details) {
    details.push_back({{"t", e.t},
                       {"ik_time", e.ik_time},
                       {"simplify_time", e.simplify_time},
                       {"path_duration", e.path_duration},
                       {"path_length", e.path_length},
                       {"corner_deviation", e.corner_deviation},
                       {"waypoints", e.waypoints},
                       {"fine_replan", e.fine_replan}});
  }
  j["replan_details"] = details;
  j["compute_time"] = run.compute_time;
  j["simulated_time"] = run.simulated_time;
  j["time_to_goal"] = run.time_to_goal ? Json(*run.time_to_goal) : Json();
  j["path_length"] = run.path_length;
  j["collisions"] = run.collisions;
  j["final_error"] = run.final_error;
  j["velocity_ratio"] = run.velocity_ratio;
  j["acceleration_ratio"] = run.acceleration_ratio;
  j["effort_ratio"] = run.effort_ratio;
  if (!run.cause.empty()) j["cause"] = run.cause;
  return j;
}

std::string milliseconds(double seconds) {
  return std::isfinite(seconds) ? fmt::format("{:.1f}", 1e3 * seconds) : "-";
}
std::string fixed(double value, int digits) {
  return std::isfinite(value) ? fmt::format("{:.{}f}", value, digits) : "-";
}

// ---- Progress ----

class Progress {
 public:
  Progress(bool enabled, std::size_t total)
      : enabled_(enabled), total_(total) {}
  void update(std::size_t done, int successes, const std::string& last) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const int width = 30;
    const double fraction =
        total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1;
    const int filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu problems, %d ok  %s",
                 std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total_,
                 successes, last.c_str());
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_) std::fputs("\r\033[K", stderr);
  }

 private:
  bool enabled_;
  std::size_t total_;
  std::mutex mutex_;
};

std::vector<Mode> parse_modes(const std::vector<std::string>& names) {
  if (names.empty()) return {std::begin(kAllModes), std::end(kAllModes)};
  std::vector<Mode> modes;
  for (const std::string& name : names) {
    bool found = false;
    for (Mode mode : kAllModes) {
      if (name == mode_name(mode)) {
        if (std::find(modes.begin(), modes.end(), mode) == modes.end())
          modes.push_back(mode);
        found = true;
      }
    }
    if (!found) {
      throw UsageError(fmt::format(
          "--mode: '{}' is not one of potential, hybrid, plan", name));
    }
  }
  return modes;
}

// `speed` as the goal statement takes it: limits, none, or a positive number
// of rad/s.
void check_speed(const std::string& option, const std::string& speed) {
  if (speed == "limits" || speed == "none") return;
  char* end = nullptr;
  const double value = std::strtod(speed.c_str(), &end);
  if (speed.empty() || *end != '\0' || !std::isfinite(value) || !(value > 0))
    throw UsageError(
        fmt::format("{}: '{}' is not limits, none or a positive speed in rad/s",
                    option, speed));
}

void check_settings(const BenchOptions& o) {
  check_speed("--speed", o.task.speed);
  check_speed("--potential-speed", o.potential_speed);
  if (o.jobs < 1) throw UsageError("--jobs must be at least 1");
  if (o.limit < -1 || o.limit == 0)
    throw UsageError("--limit must be a positive number of problems");
  if (!(o.task.duration > 0)) throw UsageError("--duration must be positive");
  if (!(o.task.tolerance > 0)) throw UsageError("--tolerance must be positive");
  if (!(o.task.influence > 0)) throw UsageError("--influence must be positive");
  if (!(o.potential_influence > 0))
    throw UsageError("--potential-influence must be positive");
  if (!(o.task.plan_time > 0)) throw UsageError("--plan-time must be positive");
  if (o.task.attempts < 1) throw UsageError("--attempts must be at least 1");
  if (!o.report.empty()) require_report("--report");
  if (!parse_enum<ir::Planner>(o.task.planner)) {
    throw UsageError(fmt::format("--planner: '{}' is not one of {}",
                                 o.task.planner,
                                 fmt::join(enum_names<ir::Planner>(), ", ")));
  }
}

// The --report page's data: per family and mode, the success, the times to
// goal, the planning times and the failure causes.
Json bench_report_data(const std::vector<ProblemResult>& results,
                       const std::vector<Mode>& modes, const std::string& dir) {
  std::vector<std::string> names;
  for (const ProblemResult& p : results) {
    if (std::find(names.begin(), names.end(), p.files.family) == names.end())
      names.push_back(p.files.family);
  }
  Json families = Json::array();
  for (const std::string& name : names) {
    std::vector<ProblemResult> family;
    for (const ProblemResult& p : results)
      if (p.files.family == name) family.push_back(p);
    Json per_mode = Json::array();
    for (Mode mode : modes) {
      const ModeSummary s = summarize(family, mode);
      per_mode.push_back(
          {{"mode", std::string(mode_name(mode))},
           {"problems", s.problems},
           {"successes", s.successes},
           {"success_rate", s.successes / std::max(1.0, 1.0 * s.problems)},
           {"times_to_goal", s.times_to_goal},
           {"planning_times", s.planning_times},
           {"causes", s.causes}});
    }
    families.push_back(
        {{"name", name}, {"problems", family.size()}, {"modes", per_mode}});
  }
  return {{"kind", "bench"},
          {"title", fmt::format("natmo bench mbm {}", dir)},
          {"families", families}};
}

int run_bench(const BenchOptions& options) {
  check_settings(options);
  const std::vector<Mode> modes = parse_modes(options.modes);
  MbmSelection selection;
  selection.families = options.families;
  selection.limit = options.limit;
  std::vector<MbmProblemFiles> problems;
  try {
    problems = find_mbm_problems(options.dir, selection);
  } catch (const MbmError& e) {
    throw UsageError(e.what());
  }
  for (const MbmProblemFiles& p : problems) {
    if (fs::absolute(p.scene).string().find('"') != std::string::npos) {
      throw UsageError(fmt::format(
          "'{}': a scene path with a double quote cannot be named in a task",
          p.scene));
    }
  }
  fs::path json_path = options.json.empty() ? "bench_mbm.json" : options.json;
  if (!options.out.empty()) {
    create_output_folder(options.out, "--out");
    if (json_path.is_relative()) json_path = fs::path(options.out) / json_path;
  }

  // One model for every thread (see compile_task); simulators only read it.
  const ArmModel model = builtin_robot("panda");

  std::vector<ProblemResult> results(problems.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<int> successes{0};
  Progress progress(
      !options.quiet && (options.progress || isatty(STDERR_FILENO)),
      problems.size());
  const Mode headline =
      std::find(modes.begin(), modes.end(), Mode::kHybrid) != modes.end()
          ? Mode::kHybrid
          : modes.front();
  const auto begin = Clock::now();
  auto worker = [&] {
    for (std::size_t i = next++; i < problems.size(); i = next++) {
      results[i] = run_problem(model, problems[i], modes, options);
      const auto it = results[i].runs.find(headline);
      if (it != results[i].runs.end() && it->second.success) ++successes;
      progress.update(++done, successes.load(), problems[i].id());
    }
  };
  const int jobs =
      std::min<int>(options.jobs, std::max<std::size_t>(1, problems.size()));
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  progress.finish();
  const double wall =
      std::chrono::duration<double>(Clock::now() - begin).count();

  // ---- Report ----
  int invalid = 0, errors = 0;
  std::map<std::string, int> invalid_kinds;
  Json invalid_list = Json::array(), error_list = Json::array();
  for (const ProblemResult& p : results) {
    if (!p.invalid.empty()) {
      ++invalid;
      invalid_list.push_back(
          {{"problem", p.files.id()}, {"reason", p.invalid}});
    }
    if (!p.error.empty()) {
      ++errors;
      error_list.push_back({{"problem", p.files.id()}, {"error", p.error}});
    }
  }
  const int valid = static_cast<int>(problems.size()) - invalid - errors;

  Json report;
  report["benchmark"] = "mbm";
  report["robot"] = "panda";
  report["problems"] = problems.size();
  report["valid"] = valid;
  report["invalid"] = invalid;
  report["unreadable"] = errors;
  report["jobs"] = jobs;
  report["wall_seconds"] = wall;
  const TaskSettings& t = options.task;
  report["settings"] = {
      {"stiffness", goal_stiffness(t)}, {"speed", t.speed},
      {"on_limit", t.on_limit},         {"damping", t.damping},
      {"influence", t.influence},       {"avoid_gain", t.avoid_gain},
      {"limit_margin", t.limit_margin}, {"limit_gain", t.limit_gain},
      {"tolerance", t.tolerance},       {"planner", t.planner},
      {"plan_time", t.plan_time},       {"attempts", t.attempts},
      {"duration", t.duration},         {"seed", options.seed}};
  const TaskSettings natural = options.potential_task();
  report["settings"]["potential"] = {{"stiffness", goal_stiffness(natural)},
                                     {"speed", natural.speed},
                                     {"on_limit", natural.on_limit},
                                     {"damping", natural.damping},
                                     {"influence", natural.influence}};
  Json modes_json = Json::object();
  TextTable table(
      {"mode", "valid", "success", "replanned", "plan med ms", "plan p95 ms",
       "compute med s", "t goal med s", "t goal p95 s", "bound med s",
       "ratio med", "path med rad", "peak v", "peak a", "limit viol v/a/e"},
      {TextTable::Align::kLeft, TextTable::Align::kRight,
       TextTable::Align::kRight, TextTable::Align::kRight,
       TextTable::Align::kRight, TextTable::Align::kRight,
       TextTable::Align::kRight, TextTable::Align::kRight,
       TextTable::Align::kRight, TextTable::Align::kRight,
       TextTable::Align::kRight, TextTable::Align::kRight,
       TextTable::Align::kRight, TextTable::Align::kRight,
       TextTable::Align::kRight});
  std::map<Mode, ModeSummary> summaries;
  for (Mode mode : modes) {
    const ModeSummary s = summarize(results, mode);
    summaries[mode] = s;
    Json m = summary_json(s);
    Json runs = Json::array();
    for (const ProblemResult& p : results) {
      const auto it = p.runs.find(mode);
      if (it == p.runs.end()) continue;
      Json r = {{"problem", p.files.id()},
                {"start_clearance", p.start_clearance},
                {"goal_clearance", p.goal_clearance},
                {"limit_bound", p.limit_bound}};
      const Json fields = run_json(it->second);
      for (const auto& [key, value] : fields.items()) r[key] = value;
      runs.push_back(std::move(r));
    }
    m["runs"] = runs;
    modes_json[std::string(mode_name(mode))] = m;
    const double n = std::max(1, s.problems);
    table.add_row(
        {std::string(mode_name(mode)), std::to_string(s.problems),
         fmt::format("{:.1f}%", 100.0 * s.successes / n),
         fmt::format("{:.1f}%", 100.0 * s.replanned / n),
         milliseconds(quantile(s.planning_times, 0.5)),
         milliseconds(quantile(s.planning_times, 0.95)),
         fixed(quantile(s.compute_times, 0.5), 3),
         fixed(quantile(s.times_to_goal, 0.5), 2),
         fixed(quantile(s.times_to_goal, 0.95), 2),
         fixed(quantile(s.bounds, 0.5), 2),
         fixed(quantile(s.bound_ratios, 0.5), 2),
         fixed(quantile(s.path_lengths, 0.5), 2),
         fixed(quantile(s.velocity_ratios, 1.0), 2),
         fixed(quantile(s.acceleration_ratios, 1.0), 2),
         fmt::format("{}/{}/{}", s.velocity_violations,
                     s.acceleration_violations, s.effort_violations)});
  }
  report["modes"] = modes_json;
  report["invalid_problems"] = invalid_list;
  report["unreadable_problems"] = error_list;

  write_output_file(json_path, format_json(report) + "\n");
  if (!options.report.empty()) {
    write_output_file(options.report, report_page(bench_report_data(
                                          results, modes, options.dir)));
  }

  if (!options.quiet) {
    std::printf(
        "natmo bench mbm: %zu problems from '%s', %d valid, %d with a start or goal invalid for the panda's spheres (not counted), %d unreadable; %d job%s, %.1f s\n",
        problems.size(), options.dir.c_str(), valid, invalid, errors, jobs,
        jobs == 1 ? "" : "s", wall);
    table.print(stdout);
    for (Mode mode : modes) {
      const ModeSummary& s = summaries[mode];
      if (s.causes.empty()) continue;
      std::printf("  %s failures:", std::string(mode_name(mode)).c_str());
      for (const auto& [cause, count] : s.causes)
        std::printf(" %s x%d;", cause.c_str(), count);
      std::printf("\n");
    }
    for (const ProblemResult& p : results) {
      if (!p.error.empty())
        std::printf("  unreadable %s: %s\n", p.files.id().c_str(),
                    p.error.c_str());
    }
    std::printf("  results: %s\n", json_path.string().c_str());
  }
  // The results stand; the task files that are missing make it a failure.
  std::vector<std::string> output_errors;
  for (const ProblemResult& p : results) {
    if (!p.output_error.empty()) output_errors.push_back(p.output_error);
  }
  if (!output_errors.empty()) {
    throw OutputError(fmt::format(
        "--write-tasks: {} of {} task files were not written: {}",
        output_errors.size(), problems.size(), fmt::join(output_errors, "; ")));
  }
  return errors == 0 ? kExitOk : kExitFailure;
}

}  // namespace

Command add_bench_command(CLI::App& natmo) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* bench = natmo.add_subcommand(
      "bench", "Benchmarks: `natmo bench mbm DIR` (MotionBenchMaker clutter)");
  bench->require_subcommand(1, 1);
  CLI::App* app = bench->add_subcommand(
      "mbm",
      "Run MotionBenchMaker problems (scene/request YAML) on the panda: natural motion, with replanning, and plan-then-follow.");
  app->add_option(
         "DIR", options->dir,
         "Folder of problem families (sceneNNNN.yaml + requestNNNN.yaml), or one family's folder")
      ->required();
  app->add_option("--limit", options->limit,
                  "The first N problems of each family (default: all)");
  app->add_option("--family", options->families,
                  "Only these families (repeat or comma-separate)")
      ->delimiter(',');
  app->add_option(
         "--mode", options->modes,
         "potential, hybrid, plan (repeat or comma-separate; default: all three)")
      ->delimiter(',');
  app->add_option("--jobs", options->jobs, "Threads (each runs whole problems)")
      ->capture_default_str();
  app->add_option(
      "--json", options->json,
      "Write the results here (default bench_mbm.json, in --out when given)");
  app->add_option("--out", options->out, "Folder for the JSON results");
  app->add_option(
      "--report", options->report,
      "Write an HTML page of plots per family here: success, time to goal, planning times, failure causes");
  app->add_option(
         "--write-tasks", options->tasks_dir,
         "Folder to write each problem's task file into (the hybrid task; rerun one with natmo run)")
      ->check(CLI::ExistingDirectory);
  app->add_flag("--progress", options->progress,
                "Progress bar even when stderr is not a terminal");
  app->add_flag("--quiet", options->quiet, "No progress bar and no table");
  app->add_option("--seed", options->seed, "Seed of the planner and IK")
      ->capture_default_str()
      ->check(seed_range());
  TaskSettings& t = options->task;
  app->add_option("--duration", t.duration,
                  "Simulated seconds per run (stops at convergence)")
      ->capture_default_str()
      ->check(duration_range());
  app->add_option("--tolerance", t.tolerance,
                  "Goal reached: ||q - q*|| below this [rad]")
      ->capture_default_str()
      ->check(positive("rad"));
  app->add_option(
      "--stiffness", t.stiffness,
      "Joint goal stiffness, natmo syntax (default diag(100, 100, 60, 60, 10, 10, 4) with --speed, diag(8, 8, 8, 8, 0.75, 0.75, 0.75) with --speed none)");
  app->add_option(
         "--speed", t.speed,
         "Hybrid and plan: the joint goal's `speed`: limits, a speed in rad/s, or none (then --damping)")
      ->capture_default_str();
  app->add_option("--on-limit", t.on_limit,
                  "Hybrid and plan tasks' `on limit`: stop, report or govern")
      ->check(CLI::IsMember(enum_names<ir::LimitAction>()))
      ->capture_default_str();
  app->add_option(
         "--potential-speed", options->potential_speed,
         "Potential mode's `speed` (limits, a speed in rad/s, or none)")
      ->capture_default_str();
  app->add_option("--potential-on-limit", options->potential_on_limit,
                  "Potential mode's `on limit`: stop, report or govern")
      ->check(CLI::IsMember(enum_names<ir::LimitAction>()))
      ->capture_default_str();
  app->add_option("--potential-influence", options->potential_influence,
                  "Potential mode's obstacle influence distance [m]")
      ->capture_default_str()
      ->check(positive("m"));
  app->add_option("--damping", t.damping,
                  "Damping, natmo syntax, with --speed none")
      ->capture_default_str();
  app->add_option("--influence", t.influence,
                  "Hybrid and plan: obstacle influence distance [m]")
      ->capture_default_str()
      ->check(positive("m"));
  app->add_option("--avoid-gain", t.avoid_gain, "Obstacle (FIRAS) gain")
      ->capture_default_str()
      ->check(non_negative(""));
  app->add_option("--limit-margin", t.limit_margin,
                  "Joint-limit barrier margin [rad]")
      ->capture_default_str()
      ->check(positive("rad"));
  app->add_option("--limit-gain", t.limit_gain, "Joint-limit barrier gain")
      ->capture_default_str()
      ->check(non_negative(""));
  app->add_option("--planner", t.planner, "Planner for hybrid and plan")
      ->capture_default_str();
  app->add_option("--plan-time", t.plan_time, "Planning time per attempt [s]")
      ->capture_default_str()
      ->check(number_in(0.0, kMaxDuration, true, "s"));
  app->add_option(
         "--goal-cap", t.goal_cap,
         "Cap each obstacle pair's influence at this fraction of its clearance at the goal (0: off)")
      ->check(number_in(0.0, 1.0, false, ""));
  app->add_option("--margin", t.margin, "Planner clearance to objects [m]")
      ->check(non_negative("m"));
  app->add_option("--resolution", t.resolution,
                  "Planner motion check step [rad]")
      ->check(positive("rad"));
  app->add_option(
         "--range-fraction", t.range_fraction,
         "Longest edge the planner adds in one step, as a fraction of the joint space's extent (0: OMPL's default, 0.2)")
      ->check(non_negative(""))
      ->capture_default_str();
  app->add_flag(
      "--scaled-saturation", t.scaled_saturation,
      "Meet the effort limits by scaling the whole feedback torque (keeps its direction) instead of clipping each joint");
  app->add_option(
         "--limit-fraction", t.limit_fraction,
         "Fraction of the joints' velocity and acceleration limits a replanned path is timed at")
      ->check(number_in(0.0, 1.0, true, ""));
  app->add_option(
         "--raised-margin", t.raised_margin,
         "The planner's raised margin as a fraction of the obstacle influence (0: the plain margin only)")
      ->check(number_in(0.0, 1.0, false, ""))
      ->capture_default_str();
  app->add_option(
         "--corner-deviation", t.corner_deviation,
         "How far a replanned path's rounded corners may cut them [rad]")
      ->check(positive("rad"))
      ->capture_default_str();
  app->add_option(
         "--tracking-frequency", t.tracking_frequency,
         "Natural frequency of the moving attractor that tracks a replanned path [rad/s]")
      ->check(positive("rad/s"));
  app->add_option(
         "--spacing", t.spacing,
         "Largest joint-space step between waypoints [rad] (0: as planned)")
      ->check(non_negative("rad"));
  app->add_option("--attempts", t.attempts, "Replans allowed per run")
      ->capture_default_str();
  app->add_flag(
      "--no-ahead", t.no_ahead,
      "Hybrid: `on stall replan` without `ahead` (no plan at the start when the straight path to the goal is blocked)");
  return {bench, [options, app] {
            if (!app->parsed())
              throw UsageError("natmo bench: name a benchmark (mbm)");
            options->suite = "mbm";
            return run_bench(*options);
          }};
}

}  // namespace natmo::cli
