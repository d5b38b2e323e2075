// natmo run FILE: compiles a task (or reads its IR from a .json file) and
// executes its feedback law on the simulated arm; prints what happened and
// writes DIR/trajectory.csv and DIR/summary.json with --out. Exit 0 when the
// goal was reached, 1 when the run ended otherwise, 2 on bad input.
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "interrupt_handlers.hpp"
#include "json_output.hpp"
#include "natmo/compiler/analysis.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/planning/replan.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/sequence.hpp"
#include "natmo/runtime/simulation.hpp"
#include "option_checks.hpp"
#include "output_file.hpp"
#include "task_loading.hpp"

namespace natmo::cli {
namespace {

// SIGINT and SIGTERM (InterruptHandlers) end the run as interrupted (whole
// CSV rows, a summary).
std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

struct RunOptions {
  std::string file;
  std::string task;
  double duration = -1.0;  // < 0: from the task's expectations, else 10 s
  double dt = 1e-3;
  double control_period = 1e-3;
  std::string integrator = "rk4";
  std::uint64_t seed = 1;
  std::string out;
  bool quiet = false;
  bool json = false;
  // Plant mismatch (the controller does not know these).
  std::vector<double>
      payload;  // mass [kg], then optional COM x, y, z in the tip frame
  bool payload_known = false;  // the controller's model includes the payload
  bool friction = false;
  double encoder_resolution = 0.0;
  double velocity_noise = 0.0;
  bool delay = false;
  bool joint_stops = false;
  std::string limits;  // --limits stop|report; empty: the task's `on limit`
  // Replanning (`on stall replan`) and the obstacle terms near the goal.
  bool plan_first = false;
  double planner_margin = -1;    // m; < 0: ReplanOptions' default
  long planner_budget = 0;       // state checks per replan; 0: the time
  double waypoint_spacing = -1;  // rad; < 0: the default
  double goal_influence_cap = -1;
};

// The trajectory's columns: one per term, except that the obstacle terms
// (one per `avoid` statement, each a selection of robot spheres and scene
// objects) give one column per scene object they reach, "avoid_OBJECT", the
// sum of every obstacle pair on that object.
struct TermColumns {
  std::vector<std::string> names;
  std::vector<int> column_of_term;    // -1: an obstacle term
  std::vector<int> column_of_object;  // -1: no obstacle pair on it
  explicit TermColumns(const ir::Task& task)
      : column_of_object(task.objects.size(), -1) {
    std::map<std::string, int> index;
    auto column = [&](const std::string& name) {
      auto [it, added] = index.emplace(name, static_cast<int>(names.size()));
      if (added) names.push_back(name);
      return it->second;
    };
    for (const ir::Term& term : task.terms) {
      const ir::TaskMap& map = term.map;
      if (map.kind != ir::MapKind::kDistance ||
          term.potential.kind != ir::PotentialKind::kFiras) {
        column_of_term.push_back(column(term.name));
        continue;
      }
      column_of_term.push_back(-1);
      if (map.is_selection() && map.pair_count <= 0) continue;
      for (int k : natmo::selected_objects(
               map, static_cast<int>(task.objects.size()))) {
        if (column_of_object[k] < 0) {
          column_of_object[k] = column("avoid_" + task.objects[k].name);
        }
      }
    }
  }
};

// `gravity adaptive`: the law's payload estimate [m, m c] (kg, kg m).
constexpr const char* kEstimateColumns =
    ",estimate_mass,estimate_mcx,estimate_mcy,estimate_mcz";

std::string csv_header(const ArmModel& model, const TermColumns& columns,
                       bool estimate) {
  std::string header = "t";
  for (int i = 0; i < model.dof(); ++i) header += fmt::format(",q{}", i);
  for (int i = 0; i < model.dof(); ++i) header += fmt::format(",qd{}", i);
  for (int i = 0; i < model.dof(); ++i) header += fmt::format(",tau{}", i);
  header += ",potential,kinetic,energy,mode";
  for (const std::string& name : columns.names) header += "," + name;
  if (estimate) header += kEstimateColumns;
  return header + "\n";
}

class RunWriter : public RunObserver {
 public:
  // A sequence's writer (`sequence`) has no term columns: its steps' tasks
  // have different terms.
  RunWriter(const ArmModel& model, const ir::Task& task,
            const RunOptions& options, double duration,
            const ir::Sequence* sequence = nullptr,
            const ir::Program* program = nullptr)
      : columns_(sequence ? ir::Task{} : task),
        duration_(duration),
        quiet_(options.quiet) {
    estimate_ = task.gravity == ir::GravityMode::kAdaptive;
    if (sequence) {
      for (const ir::Step& step : sequence->steps) {
        estimate_ =
            estimate_ ||
            program->tasks[static_cast<std::size_t>(step.task)].gravity ==
                ir::GravityMode::kAdaptive;
      }
    }
    progress_ = !options.quiet && isatty(STDERR_FILENO);
    column_values_.resize(columns_.names.size());
    if (!options.out.empty()) {
      // Opened before the run starts: a folder that takes no files fails
      // at once, not after the run.
      try {
        csv_ = std::make_unique<OutputFile>(
            std::filesystem::path(options.out) / "trajectory.csv",
            OutputFile::Mode::kStreamed);
      } catch (const OutputError& e) {
        throw OutputError(fmt::format(
            "--out: {}; give --out a folder that can be written to", e.what()));
      }
      csv_->write(csv_header(model, columns_, estimate_));
    }
  }

  void on_sample(const Sample& s) override {
    if (csv_) {
      line_.clear();
      fmt::format_to(std::back_inserter(line_), "{}", s.t);
      for (double v : s.q) fmt::format_to(std::back_inserter(line_), ",{}", v);
      for (double v : s.qd) fmt::format_to(std::back_inserter(line_), ",{}", v);
      for (double v : s.tau)
        fmt::format_to(std::back_inserter(line_), ",{}", v);
      fmt::format_to(std::back_inserter(line_), ",{},{},{},{}", s.potential,
                     s.kinetic, s.energy, s.mode);
      std::fill(column_values_.begin(), column_values_.end(), 0.0);
      const auto terms = std::min<Eigen::Index>(s.term_values.size(),
                                                columns_.column_of_term.size());
      for (Eigen::Index i = 0; i < terms; ++i) {
        const int column = columns_.column_of_term[i];
        if (column >= 0) column_values_[column] += s.term_values[i];
      }
      const auto objects = std::min<Eigen::Index>(
          s.object_values.size(), columns_.column_of_object.size());
      for (Eigen::Index k = 0; k < objects; ++k) {
        const int column = columns_.column_of_object[k];
        if (column >= 0) column_values_[column] += s.object_values[k];
      }
      for (double v : column_values_)
        fmt::format_to(std::back_inserter(line_), ",{}", v);
      if (estimate_) {
        // A step without adaptation estimates nothing: 0.
        for (int k = 0; k < kPayloadParameters; ++k) {
          fmt::format_to(std::back_inserter(line_), ",{}",
                         s.payload_estimate ? (*s.payload_estimate)[k] : 0.0);
        }
      }
      line_.push_back('\n');
      // Whole lines only, so that an interrupted run leaves a valid file.
      // A failed write ends the run (it is reported after it): the
      // trajectory it was for is lost anyway.
      try {
        csv_->write(line_);
        if (++lines_ % 500 == 0) csv_->flush();
      } catch (const OutputError& e) {
        write_error_ = e.what();
        csv_.reset();
      }
    }
    if (progress_) draw_progress(s.t);
  }
  bool interrupt_requested() override {
    return g_interrupted.load() || !write_error_.empty();
  }

  // Throws OutputError when trajectory.csv could not be written whole.
  void finish() {
    if (progress_ && drawn_) std::fputs("\r\033[K", stderr);
    if (!write_error_.empty()) throw OutputError(write_error_);
    if (csv_) csv_->commit();
  }

 private:
  void draw_progress(double t) {
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    drawn_ = true;
    const double fraction =
        duration_ > 0 ? std::clamp(t / duration_, 0.0, 1.0) : 0.0;
    const int width = 40;
    const int filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r[%s%s] %5.1f%%  t = %.3f s",
                 std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), 100.0 * fraction, t);
    std::fflush(stderr);
  }

  TermColumns columns_;
  double duration_;
  bool quiet_;
  bool estimate_ = false;
  bool progress_ = false;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_draw_;
  std::unique_ptr<OutputFile> csv_;
  std::string write_error_;
  std::string line_;
  std::vector<double> column_values_;
  long lines_ = 0;
};

nlohmann::ordered_json vector_json(const Eigen::VectorXd& v) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (double x : v) out.push_back(x);
  return out;
}

// summary.json's "final_errors": each goal's error against its tolerance.
nlohmann::ordered_json final_errors_json(const std::vector<GoalError>& goals) {
  nlohmann::ordered_json errors = nlohmann::ordered_json::array();
  for (const GoalError& e : goals) {
    errors.push_back({{"term", e.name},
                      {"kind", std::string(to_string(e.kind))},
                      {"error", e.error},
                      {"tolerance", e.tolerance},
                      {"unit", std::string(e.unit())},
                      {"met", e.met()}});
  }
  return errors;
}

// summary.json's "limits": per kind the per-joint peaks, limits (null:
// none) and ratios, the largest ratio and its joint, the control samples
// beyond; and the first violation.
nlohmann::ordered_json limits_json(const ArmModel& model,
                                   const LimitReport& limits) {
  auto limit_value = [](double v) {
    return v < 1e299 ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
  };
  nlohmann::ordered_json j;
  for (const LimitKind kind : enum_values<LimitKind>()) {
    const LimitPeaks& p = limits.of(kind);
    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (Eigen::Index i = 0; i < p.peak.size(); ++i) {
      joints.push_back({{"joint", model.joints[i].name},
                        {"peak", p.peak[i]},
                        {"limit", limit_value(p.limit[i])},
                        {"ratio", p.ratio[i]}});
    }
    j[std::string(to_string(kind))] = {
        {"joints", joints},
        {"max_ratio", p.max_ratio},
        {"max_joint", p.max_joint >= 0 ? nlohmann::ordered_json(
                                             model.joints[p.max_joint].name)
                                       : nlohmann::ordered_json()},
        {"violation_samples", p.violation_samples}};
  }
  j["within"] = limits.within();
  if (limits.first_violation) {
    const LimitViolation& v = *limits.first_violation;
    j["first_violation"] = {{"t", v.t},
                            {"joint", v.joint_name},
                            {"kind", std::string(to_string(v.kind))},
                            {"value", v.value},
                            {"limit", v.limit}};
  } else {
    j["first_violation"] = nullptr;
  }
  return j;
}

// One line: the peak ratio of each kind that has limits.
std::string limits_text(const ArmModel& model, const LimitReport& limits) {
  std::string s;
  for (const LimitKind kind : enum_values<LimitKind>()) {
    const LimitPeaks& p = limits.of(kind);
    s += s.empty() ? "  peak " : ", ";
    if (p.max_joint < 0) {
      s += fmt::format("{}: no limits", to_string(kind));
      continue;
    }
    s += fmt::format("{} {:.2f} of limit ({})", to_string(kind), p.max_ratio,
                     model.joints[p.max_joint].name);
    if (p.violation_samples > 0)
      s += fmt::format(" EXCEEDED at {} samples", p.violation_samples);
  }
  return s + "\n";
}

// summary.json's "adaptation" (`gravity adaptive`): the estimate against the
// plant's payload and their gravity torques at the final q.
nlohmann::ordered_json adaptation_json(const AdaptationReport& a) {
  auto theta = [](const PayloadParameters& p) {
    return nlohmann::ordered_json{{"mass", p[0]},
                                  {"first_moment", {p[1], p[2], p[3]}}};
  };
  return {{"estimate", theta(a.estimate)},
          {"plant", theta(a.plant)},
          {"estimate_gravity_torque", a.estimate_torque},
          {"plant_gravity_torque", a.plant_torque},
          {"gravity_torque_error", a.torque_error},
          {"gravity_torque_error_relative", a.torque_error_relative}};
}

nlohmann::ordered_json summary_json(const std::string& file,
                                    const ir::Task& task, const ArmModel& model,
                                    const RunResult& r,
                                    const SimulationOptions& sim,
                                    const ReplanOptions& replan,
                                    const RunOptions& options) {
  nlohmann::ordered_json j;
  j["file"] = file;
  j["task"] = task.name;
  j["robot"] = model.name;
  j["status"] = std::string(to_string(r.status));
  j["end_time"] = r.end_time;
  j["time_to_converge"] = r.time_to_converge
                              ? nlohmann::ordered_json(*r.time_to_converge)
                              : nlohmann::ordered_json();
  j["final_errors"] = final_errors_json(r.final_errors);
  j["limits"] = limits_json(model, r.limits);
  j["final_speed"] = r.final_speed;
  j["final_q"] = vector_json(r.final_q);
  j["final_qd"] = vector_json(r.final_qd);
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const StallEvent& s : r.stalls) {
    nlohmann::ordered_json e;
    e["type"] = "stall";
    e["t"] = s.t;
    e["window_start"] = s.window_start;
    e["class"] = std::string(to_string(s.diagnosis.kind));
    const StallDiagnosis& d = s.diagnosis;
    e["reason"] = d.reason;
    e["figures"] = {
        {"potential", d.potential},
        {"goal_gradient_norm", d.goal_gradient_norm},
        {"total_gradient_norm", d.total_gradient_norm},
        {"pull_scale", d.pull_scale},
        {"hessian_min_eigenvalue", d.hessian_min_eigenvalue},
        {"hessian_max_eigenvalue", d.hessian_max_eigenvalue},
        {"goal", d.goal},
        {"jacobian_min_singular_value", d.jacobian_min_singular_value},
        {"jacobian_max_singular_value", d.jacobian_max_singular_value},
        {"task_gradient_norm", d.task_gradient_norm},
        {"pull_ratio", d.pull_ratio},
        {"joint", d.joint_name},
        {"limit_distance", d.limit_distance},
        {"goal_push", d.goal_push}};
    e["q"] = vector_json(s.q);
    events.push_back(e);
  }
  for (const CollisionEvent& c : r.collisions) {
    events.push_back({{"type", "collision"},
                      {"t", c.t},
                      {"end_time", c.end_time},
                      {"link", c.link},
                      {"object", c.object_name},
                      {"depth", c.depth}});
  }
  if (r.divergence) {
    events.push_back({{"type", "divergence"},
                      {"t", r.divergence->t},
                      {"reason", r.divergence->reason},
                      {"q", vector_json(r.divergence->q)},
                      {"qd", vector_json(r.divergence->qd)}});
  }
  j["events"] = events;
  if (task.replan.enabled || !r.replans.empty()) {
    nlohmann::ordered_json replans = nlohmann::ordered_json::array();
    for (const ReplanEvent& p : r.replans) {
      replans.push_back(
          {{"index", p.index},
           {"t", p.t},
           {"cause", std::string(to_string(p.cause))},
           {"planner", std::string(to_string(p.planner))},
           {"plan_status", std::string(to_string(p.status))},
           {"planning_time", p.planning_time},
           {"ik_time", p.ik_time},
           {"simplify_time", p.simplify_time},
           {"ik_solutions", p.ik_solutions},
           {"path_length", p.path_length},
           {"waypoints", p.waypoints},
           {"path_duration", p.path_duration},
           {"corner_deviation", p.corner_deviation},
           {"start_offset", p.start_offset},
           {"outcome",
            p.outcome ? std::string(to_string(*p.outcome)) : std::string()},
           {"end_time", p.end_time >= 0 ? nlohmann::ordered_json(p.end_time)
                                        : nlohmann::ordered_json()},
           {"message", p.message}});
    }
    j["replans"] = replans;
  }
  j["failure"] = r.failure.empty() ? nlohmann::ordered_json()
                                   : nlohmann::ordered_json(r.failure);
  if (r.adaptation) j["adaptation"] = adaptation_json(*r.adaptation);
  j["energy"] = {{"initial", r.energy.initial},
                 {"final", r.energy.final},
                 {"max_increase", r.energy.max_increase},
                 {"max_increase_time", r.energy.max_increase_time},
                 {"max_increase_relative", r.energy.max_increase_relative},
                 {"hold_allowance", r.energy.hold_allowance},
                 {"first_increase", r.energy.first_increase},
                 {"max_excess", r.energy.max_excess},
                 {"gravity_included", r.energy.gravity_included},
                 {"exact", r.energy.exact},
                 {"note", r.energy.note}};
  j["steps"] = r.steps;
  j["control_samples"] = r.control_samples;
  j["saturated_samples"] = r.saturated_samples;
  j["governed_samples"] = r.governed_samples;
  j["stop_hits"] = r.stop_hits;
  j["wall_seconds"] = r.wall_seconds;
  j["real_time_factor"] = r.real_time_factor();
  j["settings"] = {{"duration", sim.duration},
                   {"dt", sim.dt},
                   {"control_period", sim.control_period},
                   {"integrator", std::string(to_string(sim.integrator))},
                   {"seed", sim.seed},
                   {"payload_mass", sim.plant.payload.mass},
                   {"payload_known", options.payload_known},
                   {"friction", sim.plant.friction},
                   {"encoder_resolution", sim.plant.encoder_resolution},
                   {"velocity_noise", sim.plant.velocity_noise},
                   {"delay", sim.plant.delay},
                   {"joint_stops", sim.plant.joint_stops},
                   {"gravity", std::string(ir::to_string(task.gravity))}};
  if (task.replan.enabled) {
    j["settings"]["replan"] = {
        {"planner", std::string(to_string(task.replan.planner))},
        {"time", task.replan.time},
        {"attempts", task.replan.attempts},
        {"ahead", task.replan.ahead},
        {"limit_fraction", sim.follow.limit_fraction},
        {"tracking_frequency", sim.follow.tracking_frequency},
        {"final_distance", sim.follow.final_distance},
        {"hold_timeout", sim.follow.hold_timeout},
        {"margin", replan.margin},
        {"resolution", replan.resolution},
        {"waypoint_spacing", replan.waypoint_spacing}};
  }
  j["settings"]["goal_influence_cap"] = sim.goal_influence_cap;
  j["settings"]["no_progress_window"] = sim.no_progress_window;
  j["settings"]["slow_progress_window"] = sim.slow_progress_window;
  j["settings"]["slow_progress_fraction"] = sim.slow_progress_fraction;
  return j;
}

std::string human_summary(const ir::Task& task, const ArmModel& model,
                          const RunResult& r) {
  std::string s = fmt::format("task {}: {}", task.name, to_string(r.status));
  if (r.time_to_converge) s += fmt::format(" in {:.3f} s", *r.time_to_converge);
  s += fmt::format(" (simulated {:.3f} s)\n", r.end_time);
  s += r.time_to_converge
           ? fmt::format("  time to goal {:.3f} s\n", *r.time_to_converge)
           : std::string("  time to goal: not reached\n");
  s += limits_text(model, r.limits);
  if (r.governed_samples > 0) {
    s += fmt::format(
        "  limit governor: bent the command at {} of {} control samples\n",
        r.governed_samples, r.control_samples);
  }
  for (const GoalError& e : r.final_errors) {
    s += fmt::format("  goal {:<20} error {:.3e} {} (tolerance {:.3e}) {}\n",
                     e.name, e.error, e.unit(), e.tolerance,
                     e.met() ? "met" : "NOT met");
  }
  for (const StallEvent& st : r.stalls) {
    s += fmt::format("  stall at t = {:.3f} s: {} - {}\n", st.t,
                     to_string(st.diagnosis.kind), st.diagnosis.reason);
  }
  for (const CollisionEvent& c : r.collisions) {
    s += fmt::format("  collision at t = {:.3f} s: {} in {} by {:.1f} mm\n",
                     c.t, c.link, c.object_name, 1e3 * c.depth);
  }
  for (const ReplanEvent& p : r.replans) {
    s += fmt::format("  replan {} at t = {:.3f} s after {}: {} {} in {:.1f} ms",
                     p.index, p.t, to_string(p.cause), to_string(p.planner),
                     to_string(p.status), 1e3 * p.planning_time);
    if (p.status == PlanStatus::kSolved) {
      s += fmt::format(", {} waypoint{}, {:.3f} rad", p.waypoints,
                       p.waypoints == 1 ? "" : "s", p.path_length);
    }
    s += fmt::format(" -> {}",
                     p.outcome ? to_string(*p.outcome) : "(run ended)");
    if (p.end_time >= 0) s += fmt::format(" at t = {:.3f} s", p.end_time);
    s += "\n";
  }
  if (!r.failure.empty())
    s += fmt::format("  {}: {}\n", to_string(r.status), r.failure);
  if (r.adaptation) {
    const AdaptationReport& a = *r.adaptation;
    s += fmt::format(
        "  payload estimate {:.4g} kg (plant {:.4g} kg), gravity torque error {:.3g} N m ({:.3g} relative)\n",
        a.estimate[0], a.plant[0], a.torque_error, a.torque_error_relative);
  }
  if (r.divergence) {
    s += fmt::format("  diverged at t = {:.3f} s: {}\n", r.divergence->t,
                     r.divergence->reason);
  }
  s += fmt::format(
      "  energy: {:.6g} J -> {:.6g} J, largest increase {:.3g} J ({:.3g} relative){}\n",
      r.energy.initial, r.energy.final, r.energy.max_increase,
      r.energy.max_increase_relative,
      r.energy.exact ? "" : " [" + r.energy.note + "]");
  s += fmt::format("  wall time {:.3f} s, {:.0f}x real time\n", r.wall_seconds,
                   r.real_time_factor());
  return s;
}

// summary.json of a sequence: its outcome, each step run (criterion, met,
// status, payload, time, goal errors, stalls, limits, estimate) and the
// whole (limits over every step, the final state).
nlohmann::ordered_json sequence_summary_json(const std::string& file,
                                             const ir::Program& program,
                                             const ir::Sequence& sequence,
                                             const ArmModel& model,
                                             const SequenceResult& r) {
  nlohmann::ordered_json j;
  j["file"] = file;
  j["sequence"] = sequence.name;
  j["robot"] = model.name;
  j["outcome"] = std::string(to_string(r.outcome));
  const RunResult& whole = r.merged.result;
  j["status"] = std::string(to_string(whole.status));
  j["end_time"] = whole.end_time;
  nlohmann::ordered_json steps = nlohmann::ordered_json::array();
  for (const StepRun& run : r.steps) {
    const ir::Step& step = sequence.steps[static_cast<std::size_t>(run.step)];
    const RunResult& s = run.record.result;
    nlohmann::ordered_json stalls = nlohmann::ordered_json::array();
    for (const StallEvent& st : s.stalls) {
      stalls.push_back({{"t", run.start_time + st.t},
                        {"class", std::string(to_string(st.diagnosis.kind))},
                        {"reason", st.diagnosis.reason}});
    }
    nlohmann::ordered_json entry = {
        {"step", run.name},
        {"task", program.tasks[static_cast<std::size_t>(step.task)].name},
        {"until", std::string(to_string(step.until))},
        {"met", run.met},
        {"status", run.record.error.empty() ? std::string(to_string(s.status))
                                            : std::string("refused")},
        {"error", run.record.error},
        {"start_time", run.start_time},
        {"end_time", run.start_time + s.end_time},
        {"payload_mass", run.payload.mass},
        {"payload_known", run.payload_known},
        {"final_errors", final_errors_json(s.final_errors)},
        {"stalls", stalls},
        {"within_limits", s.limits.within()},
        {"max_velocity_ratio", s.limits.velocity.max_ratio},
        {"max_acceleration_ratio", s.limits.acceleration.max_ratio},
        {"max_effort_ratio", s.limits.effort.max_ratio}};
    if (s.adaptation) entry["adaptation"] = adaptation_json(*s.adaptation);
    steps.push_back(entry);
  }
  j["steps"] = steps;
  j["final_errors"] = final_errors_json(whole.final_errors);  // the last step's
  j["limits"] = limits_json(model, whole.limits);
  j["final_q"] = vector_json(whole.final_q);
  j["final_qd"] = vector_json(whole.final_qd);
  j["wall_seconds"] = whole.wall_seconds;
  return j;
}

std::string sequence_human_summary(const ir::Sequence& sequence,
                                   const ArmModel& model,
                                   const SequenceResult& r) {
  std::string s =
      fmt::format("sequence {}: {} (simulated {:.3f} s)\n", sequence.name,
                  to_string(r.outcome), r.merged.result.end_time);
  for (const StepRun& run : r.steps) {
    const RunResult& res = run.record.result;
    s += fmt::format(
        "  step {:<16} {:<8} {}{} at t = {:.3f} s", run.name,
        run.met ? "met" : "NOT met",
        run.record.error.empty() ? to_string(res.status) : "refused",
        run.payload.mass > 0
            ? fmt::format(" carrying {:.4g} kg{}", run.payload.mass,
                          run.payload_known ? " (known)" : "")
            : std::string(),
        run.start_time + res.end_time);
    for (const GoalError& e : res.final_errors)
      s += fmt::format(", {} error {:.3e} {}", e.name, e.error, e.unit());
    for (const StallEvent& st : res.stalls)
      s += fmt::format(", stall {}", to_string(st.diagnosis.kind));
    if (res.adaptation) {
      s += fmt::format(", estimate {:.4g} kg ({:.3g} relative torque error)",
                       res.adaptation->estimate[0],
                       res.adaptation->torque_error_relative);
    }
    if (!run.record.error.empty()) s += ": " + run.record.error;
    s += "\n";
  }
  s += limits_text(model, r.merged.result.limits);
  return s;
}

int run_sequence_file(const LoadedTask& loaded, const SimulationOptions& sim,
                      const RunOptions& options) {
  const ir::Sequence& sequence = *loaded.sequence;
  const ArmModel& model = *loaded.arm;
  if (!options.payload.empty() || options.payload_known) {
    throw UsageError(fmt::format(
        "--payload and --payload-known do not apply to sequence '{}': its steps `grasp` and `release` the payload",
        sequence.name));
  }
  if (!options.out.empty()) {
    create_output_folder(options.out, "--out");
    const std::filesystem::path stale =
        std::filesystem::path(options.out) / "summary.json";
    std::error_code ec;
    if (std::filesystem::is_regular_file(stale, ec) &&
        !std::filesystem::remove(stale, ec)) {
      throw OutputError(fmt::format("cannot remove the previous '{}': {}",
                                    stale.string(), ec.message()));
    }
  }
  double duration = 0.0;
  for (const ir::Step& step : sequence.steps) {
    duration +=
        step.time > 0
            ? step.time
            : default_duration(
                  loaded.program.tasks[static_cast<std::size_t>(step.task)]);
  }
  SequenceResult result;
  {
    g_interrupted.store(false);
    InterruptHandlers handlers(on_interrupt);
    RunWriter writer(model, *loaded.task, options, duration, &sequence,
                     &loaded.program);
    result = run_sequence(model, loaded.program, sequence, sim, &writer);
    writer.finish();
  }
  const nlohmann::ordered_json summary = sequence_summary_json(
      options.file, loaded.program, sequence, model, result);
  if (!options.out.empty()) {
    write_output_file(std::filesystem::path(options.out) / "summary.json",
                      format_json(summary) + "\n");
  }
  if (options.json) {
    std::cout << format_json(summary) << "\n";
  } else if (!options.quiet) {
    std::cout << sequence_human_summary(sequence, model, result);
  }
  return result.outcome == ir::SequenceOutcome::kFailed ? kExitFailure
                                                        : kExitOk;
}

int run_task(const RunOptions& options) {
  LoadedTask loaded = load_task(options.file, options.task, std::cerr);
  const ir::Task& task = *loaded.task;

  // The analysis's run-time warning for this run's control period: the arm
  // would chatter (check --explain has the rest).
  {
    compiler::AnalysisOptions analysis;
    analysis.control_period = options.control_period;
    const compiler::StabilityReport report =
        compiler::analyze(task, loaded.arm.get(), analysis);
    for (const compiler::Finding& f : report.findings) {
      if (f.id != ir::FindingId::kSampledDamping &&
          f.id != ir::FindingId::kSampledStiffness)
        continue;
      std::cerr << (f.loc.valid() ? f.loc.str() + ": " : std::string())
                << "warning: " << f.message << "\n";
    }
  }

  SimulationOptions sim;
  sim.dt = options.dt;
  sim.control_period = options.control_period;
  if (const std::string problem =
          control_period_problem(options.control_period, options.dt);
      !problem.empty()) {
    throw UsageError("--control-period: " + problem);
  }
  sim.seed = options.seed;
  const auto integrator = parse_integrator(options.integrator);
  if (!integrator) {
    throw UsageError(fmt::format("--integrator: '{}' is not one of rk4, euler",
                                 options.integrator));
  }
  sim.integrator = *integrator;
  if (options.duration > 0) {
    sim.duration = options.duration;
  } else {
    sim.duration = default_duration(task);
  }
  if (!options.payload.empty()) {
    if (options.payload.size() != 1 && options.payload.size() != 4) {
      throw UsageError(
          "--payload takes MASS or MASS,X,Y,Z (kg, then the COM in the tip frame, m)");
    }
    if (!(options.payload[0] > 0))
      throw UsageError("--payload: the mass must be positive");
    sim.plant.payload.mass = options.payload[0];
    if (options.payload.size() == 4) {
      sim.plant.payload.com = Eigen::Vector3d(
          options.payload[1], options.payload[2], options.payload[3]);
    }
  } else {
    // The task's own `plant payload`, unless --payload replaced it above.
    sim.plant.payload = task_payload(task);
  }
  sim.plant.friction = options.friction;
  sim.plant.encoder_resolution = options.encoder_resolution;
  sim.plant.velocity_noise = options.velocity_noise;
  sim.plant.delay = options.delay;
  sim.plant.joint_stops = options.joint_stops;
  add_task_plant_features(task, sim.plant);  // `plant stops`, `plant friction`
  if (!options.limits.empty()) {
    sim.on_limit = parse_enum<ir::LimitAction>(options.limits);
    if (!sim.on_limit) {
      throw UsageError(fmt::format(
          "--limits: '{}' is not one of stop, report, govern", options.limits));
    }
  }
  sim.follow.plan_at_start = options.plan_first;
  ReplanOptions replan;
  if (options.planner_margin >= 0) replan.margin = options.planner_margin;
  if (options.waypoint_spacing >= 0)
    replan.waypoint_spacing = options.waypoint_spacing;
  replan.check_budget = options.planner_budget;
  replan.interrupt = &g_interrupted;
  sim.replanner = make_replanner(replan);
  if (options.goal_influence_cap >= 0)
    sim.goal_influence_cap = options.goal_influence_cap;

  if (loaded.sequence) return run_sequence_file(loaded, sim, options);

  // A payload the controller knows: its model carries it, and the plant is
  // that model exactly.
  ArmModel controller_model = *loaded.arm;
  if (options.payload_known && sim.plant.payload.mass > 0) {
    controller_model = with_payload(*loaded.arm, sim.plant.payload);
    sim.plant.payload = Payload{};
  }

  if (!options.out.empty()) {
    create_output_folder(options.out, "--out");
  }
  if (!options.out.empty()) {
    // A previous run's summary must not sit beside this run's trajectory
    // (trajectory.csv itself is truncated when opened). Only a file: a
    // device in its place is the user's choice.
    const std::filesystem::path stale =
        std::filesystem::path(options.out) / "summary.json";
    std::error_code ec;
    if (std::filesystem::is_regular_file(stale, ec) &&
        !std::filesystem::remove(stale, ec)) {
      throw OutputError(fmt::format("cannot remove the previous '{}': {}",
                                    stale.string(), ec.message()));
    }
  }

  Simulator simulator(controller_model, task, sim);
  RunResult result;
  {
    // Before trajectory.csv appears: whoever waits for it may signal.
    g_interrupted.store(false);
    InterruptHandlers handlers(on_interrupt);
    RunWriter writer(controller_model, task, options, sim.duration);
    result = simulator.run(&writer);
    writer.finish();
  }

  const nlohmann::ordered_json summary = summary_json(
      options.file, task, controller_model, result, sim, replan, options);
  if (!options.out.empty()) {
    write_output_file(std::filesystem::path(options.out) / "summary.json",
                      format_json(summary) + "\n");
  }
  if (options.json) {
    std::cout << format_json(summary) << "\n";
  } else if (!options.quiet) {
    std::cout << human_summary(task, controller_model, result);
  }
  return result.status == RunStatus::kConverged ? kExitOk : kExitFailure;
}

}  // namespace

Command add_run_command(CLI::App& natmo) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* app = natmo.add_subcommand(
      "run",
      "Run a task's feedback law on the simulated arm (exit 0: goal reached).");
  app->add_option(
         "FILE", options->file,
         "Task file (.natmo), or its IR (.json, from natmo compile --emit json)")
      ->required();
  app->add_option("--task", options->task,
                  "Task to run (default: the file's only task)");
  app->add_option(
         "--duration", options->duration,
         "Simulated time [s] (default: 1.5x the task's `within`, else 10 s)")
      ->check(duration_range());
  app->add_option("--dt", options->dt, "Integration step [s]")
      ->capture_default_str()
      ->check(number_in(kMinStep, 1.0, false, "s"));
  app->add_option("--control-period", options->control_period,
                  "Controller sampling period [s], a multiple of --dt")
      ->capture_default_str()
      ->check(number_in(kMinStep, 1.0, false, "s"));
  app->add_option("--integrator", options->integrator,
                  "rk4 or euler (semi-implicit)")
      ->capture_default_str();
  app->add_option("--seed", options->seed, "Seed of every random source")
      ->capture_default_str()
      ->check(seed_range());
  app->add_option(
         "--planner-budget", options->planner_budget,
         "Each replan's planner stops after N state checks instead of the task's `within` time: the same result on any machine")
      ->check(whole_number_in(1, kMaxPlannerBudget));
  app->add_option("--out", options->out,
                  "Write DIR/trajectory.csv and DIR/summary.json");
  app->add_flag("--quiet", options->quiet, "No progress bar and no summary");
  app->add_flag("--json", options->json, "Print the summary as JSON");
  app->add_option(
         "--payload", options->payload,
         "Tip payload unknown to the controller: MASS[,X,Y,Z] (kg, m in the tip frame); replaces the task's `plant payload`")
      ->delimiter(',')
      ->check(finite_number());
  app->add_flag(
      "--payload-known", options->payload_known,
      "The controller's model includes the payload (gravity compensates it)");
  app->add_flag("--friction", options->friction,
                "Plant has the model's joint friction");
  app->add_option("--encoder-resolution", options->encoder_resolution,
                  "Quantise sensed positions [rad]")
      ->check(non_negative("rad"));
  app->add_option("--velocity-noise", options->velocity_noise,
                  "Gaussian noise on sensed velocities, std dev [rad/s]")
      ->check(non_negative("rad/s"));
  app->add_flag("--delay", options->delay,
                "One control sample of sensing delay");
  app->add_flag("--joint-stops", options->joint_stops,
                "Plant with hard stops at the joint limits");
  app->add_option(
      "--limits", options->limits,
      "stop: a joint faster than its velocity limit ends the run (limit_exceeded); report: only count it; govern: keep the law's command within the limits, and stop as stop does (default: the task's `on limit`, else stop)");
  app->add_flag("--plan-first", options->plan_first,
                "With `on stall replan`: plan from the start before moving");
  app->add_option("--planner-margin", options->planner_margin,
                  "Clearance the replanner keeps from the objects [m]")
      ->check(non_negative("m"));
  app->add_option(
         "--waypoint-spacing", options->waypoint_spacing,
         "Largest step between waypoints of a plan [rad] (0: as planned)")
      ->check(non_negative("rad"));
  app->add_option(
         "--goal-influence-cap", options->goal_influence_cap,
         "Cap each obstacle pair's influence at this fraction of its clearance at the joint goal (0: off)")
      ->check(number_in(0.0, 1.0, false, ""));
  return {app, [options] { return run_task(*options); }};
}

}  // namespace natmo::cli
