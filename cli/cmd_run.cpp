// natmo run FILE: compiles a task (or reads its IR from a .json file) and
// executes its feedback law on the simulated arm; prints what happened and
// writes DIR/trajectory.csv, summary.json, scene.json and report.html with
// --out. Exit 0 when the goal was reached, 1 when the run ended otherwise, 2
// on bad input.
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
#include "natmo/runtime/potentials.hpp"
#include "natmo/runtime/sequence.hpp"
#include "natmo/runtime/simulation.hpp"
#include "option_checks.hpp"
#include "output_file.hpp"
#include "report_html.hpp"
#include "run_files.hpp"
#include "task_loading.hpp"
#include "trajectory_log.hpp"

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
  long log_every = 1;  // a row of trajectory.csv every N control samples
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

// Whether the task, or a step's task of the sequence, adapts its gravity.
bool uses_adaptation(const ir::Task& task, const ir::Sequence* sequence,
                     const ir::Program* program) {
  bool adaptive = task.gravity == ir::GravityMode::kAdaptive;
  if (sequence) {
    for (const ir::Step& step : sequence->steps) {
      adaptive = adaptive ||
                 program->tasks[static_cast<std::size_t>(step.task)].gravity ==
                     ir::GravityMode::kAdaptive;
    }
  }
  return adaptive;
}

class RunWriter : public RunObserver {
 public:
  // A sequence's writer (`sequence`) has no term columns: its steps' tasks
  // have different terms.
  RunWriter(const ArmModel& model, const ir::Task& task,
            const RunOptions& options, double duration,
            const ir::Sequence* sequence = nullptr,
            const ir::Program* program = nullptr)
      : log_(model, sequence ? empty_task_ : task,
             uses_adaptation(task, sequence, program)),
        duration_(duration),
        quiet_(options.quiet) {
    progress_ = !options.quiet && isatty(STDERR_FILENO);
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
      csv_->write(log_.header());
    }
  }

  void on_sample(const Sample& s) override {
    if (csv_) {
      line_.clear();
      log_.append_row(s, line_);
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

  const ir::Task empty_task_;  // a sequence's log: its steps' terms differ
  TrajectoryLog log_;
  double duration_;
  bool quiet_;
  bool progress_ = false;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_draw_;
  std::unique_ptr<OutputFile> csv_;
  std::string write_error_;
  std::string line_;
  long lines_ = 0;
};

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
  if (r.max_curve_distance >= 0.0) {
    s += fmt::format(
        "  curve: largest distance from it {:.3f} mm at t = {:.3f} s, largest "
        "speed along it {:.3f} m/s\n",
        1e3 * r.max_curve_distance, r.max_curve_distance_time,
        r.max_curve_speed);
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
// --out's files besides trajectory.csv: scene.json, summary.json and the
// report drawn from them.
void write_run_outputs(const std::string& folder, const ArmModel& model,
                       const ir::Task& task,
                       const compiler::StabilityReport* analysis,
                       const nlohmann::ordered_json& summary) {
  const std::filesystem::path out(folder);
  write_output_file(out / "scene.json",
                    format_json(scene_json(model, task, analysis)) + "\n");
  write_output_file(out / "summary.json", format_json(summary) + "\n");
  if (report_built_in()) {
    write_run_report(out, out / "report.html");
  } else {
    std::cerr << "natmo: warning: no report.html: " << report_missing_message()
              << "\n";
  }
}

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
  j["limits"] = run_limits_json(model, whole.limits);
  j["final_q"] = vector_list_json(whole.final_q);
  j["final_qd"] = vector_list_json(whole.final_qd);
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
    if (res.adaptation && res.adaptation->plant[0] > 0.0) {
      s += fmt::format(", estimate {:.4g} kg ({:.3g} relative torque error)",
                       res.adaptation->estimate[0],
                       res.adaptation->torque_error_relative);
    } else if (res.adaptation) {
      // No payload: a relative error has nothing to be relative to.
      s += fmt::format(", estimate {:.4g} kg (no payload; torque {:.3g} N m)",
                       res.adaptation->estimate[0],
                       res.adaptation->torque_error);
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
    // The report draws the arm and the scene of the first step's task.
    write_run_outputs(options.out, model, *loaded.task, nullptr, summary);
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
  // would chatter (check --explain has the rest, and so has the report).
  compiler::AnalysisOptions analysis_options;
  analysis_options.control_period = options.control_period;
  analysis_options.task_potential = natmo::evaluate_task_potential;
  const compiler::StabilityReport analysis =
      compiler::analyze(task, loaded.arm.get(), analysis_options);
  {
    for (const compiler::Finding& f : analysis.findings) {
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
  sim.log_every = static_cast<int>(options.log_every);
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
  if (!options.limits.empty())
    sim.on_limit = limit_action_option(options.limits);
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
    // A previous run's summary, scene and report must not sit beside this
    // run's trajectory (trajectory.csv itself is truncated when opened).
    // Only files: a device in their place is the user's choice.
    for (const char* name : {"summary.json", "scene.json", "report.html"}) {
      const std::filesystem::path stale =
          std::filesystem::path(options.out) / name;
      std::error_code ec;
      if (std::filesystem::is_regular_file(stale, ec) &&
          !std::filesystem::remove(stale, ec)) {
        throw OutputError(fmt::format("cannot remove the previous '{}': {}",
                                      stale.string(), ec.message()));
      }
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

  const nlohmann::ordered_json summary =
      summary_json(options.file, task, controller_model, result, sim, replan,
                   options.payload_known);
  if (!options.out.empty()) {
    write_run_outputs(options.out, controller_model, task, &analysis, summary);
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
  app->add_option(
      "--out", options->out,
      "Write DIR/trajectory.csv, DIR/summary.json, DIR/scene.json and DIR/report.html (open it in a browser)");
  app->add_option(
         "--log-every", options->log_every,
         "A row of trajectory.csv every N control samples (and the last)")
      ->capture_default_str()
      ->check(whole_number_in(1, 1000000));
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
