// Evaluating expectations: see expectations.hpp for the rules.
#include "natmo/runtime/expectations.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/broad_phase.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/scene_geometry.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/potentials.hpp"
#include "natmo/runtime/sweep.hpp"

namespace natmo {
namespace {

constexpr double kDefaultDuration = 10.0;      // s, as natmo run
constexpr double kDurationFactor = 1.5;        // x the largest `within`
constexpr double kNoiseHalfWidth = 0.5;        // rad (or m): random starts
constexpr double kEnergyRelativeBound = 1e-9;  // default energy tolerance

// Shortest readable form: 6 s, 0.001, 1e-9 (not 1e-09).
std::string number(double value) {
  std::string text = fmt::format("{:.4g}", value);
  for (const char* from : {"e-0", "e+0"}) {
    const std::size_t at = text.find(from);
    if (at != std::string::npos) text.erase(at + 2, 1);
  }
  const std::size_t plus = text.find("e+");
  if (plus != std::string::npos) text.erase(plus + 1, 1);
  return text;
}

std::string vector_text(const Eigen::VectorXd& v) {
  std::string text = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    text += (i ? ", " : "") + fmt::format("{:.3f}", v[i]);
  return text + "]";
}

// The goal furthest outside its tolerance, "goal tip error 3.1 mm > 1 mm".
std::string worst_goal(const RunResult& r) {
  const GoalError* worst = nullptr;
  for (const GoalError& e : r.final_errors) {
    if (e.met()) continue;
    const double ratio = e.error / std::max(e.tolerance, 1e-300);
    if (!worst || ratio > worst->error / std::max(worst->tolerance, 1e-300))
      worst = &e;
  }
  if (!worst) return "";
  return fmt::format(", goal {} error {} {} > {} {}", worst->name,
                     number(worst->error), worst->unit(),
                     number(worst->tolerance), worst->unit());
}

// How a run ended, one phrase: "stalled at 3.2 s as local_minimum".
std::string describe_end(const RunRecord& record) {
  if (!record.error.empty())
    return "the simulation could not start: " + record.error;
  const RunResult& r = record.result;
  switch (r.status) {
    case RunStatus::kConverged:
      return fmt::format("converged in {} s",
                         number(r.time_to_converge.value_or(r.end_time)));
    case RunStatus::kStalled:
      return fmt::format(
          "stalled at {} s as {}", number(r.end_time),
          r.stalls.empty() ? "?" : to_string(r.stalls.back().diagnosis.kind));
    case RunStatus::kCollided:
      if (!r.collisions.empty()) {
        const CollisionEvent& c = r.collisions.front();
        return fmt::format("collided at {} s ({} in {})", number(c.t), c.link,
                           c.object_name);
      }
      return fmt::format("collided at {} s", number(r.end_time));
    case RunStatus::kTimeout:
      return fmt::format("timeout at {} s{}", number(r.end_time),
                         worst_goal(r));
    case RunStatus::kDiverged:
      return fmt::format("diverged at {} s ({})", number(r.end_time),
                         r.divergence ? r.divergence->reason : "?");
    case RunStatus::kInterrupted:
      return fmt::format("interrupted at {} s", number(r.end_time));
    case RunStatus::kLimitExceeded:
      return fmt::format("limit_exceeded at {} s ({})", number(r.end_time),
                         r.failure);
    default:
      return fmt::format("{} at {} s{}", to_string(r.status),
                         number(r.end_time),
                         r.failure.empty() ? "" : " (" + r.failure + ")");
  }
}

bool converged_within(const RunResult& r, double within) {
  return r.status == RunStatus::kConverged &&
         (within <= 0.0 || r.time_to_converge.value_or(r.end_time) <= within);
}

std::string collision_text(const CollisionEvent& c) {
  return fmt::format("{} in {} at {} s by {} mm", c.link, c.object_name,
                     number(c.t), number(1e3 * c.depth));
}

bool is_sampled(const ir::Expectation& e) {
  return e.random_starts > 0 && (e.kind == ir::ExpectKind::kConverged ||
                                 e.kind == ir::ExpectKind::kNoCollision ||
                                 e.kind == ir::ExpectKind::kEstimate);
}

double nominal_duration(const ir::Task& task,
                        const ExpectationOptions& options) {
  return options.duration > 0.0 ? options.duration : default_duration(task);
}

class TorqueRecorder : public RunObserver {
 public:
  TorqueRecorder(RunRecord& record, const std::atomic<bool>* interrupt,
                 RunObserver* next)
      : record_(record), interrupt_(interrupt), next_(next) {}
  void on_sample(const Sample& s) override {
    if (next_) next_->on_sample(s);
    record_.record_torque(s.tau, s.t);
  }
  bool interrupt_requested() override {
    return interrupt_ != nullptr && interrupt_->load();
  }

 private:
  RunRecord& record_;
  const std::atomic<bool>* interrupt_;
  RunObserver* next_;
};

// ---- The checks, on one run ----

ExpectationOutcome start_outcome(const ir::Expectation& e) {
  ExpectationOutcome out;
  out.kind = e.kind;
  out.loc = e.loc;
  out.text = e.text.empty() ? describe(e) : e.text;
  return out;
}

void set_verdict(ExpectationOutcome& out, bool held, std::string message) {
  out.verdict = held ? Verdict::kPass : Verdict::kFail;
  out.message = std::move(message);
}

void check_converged(const ir::Expectation& e, const RunRecord& record,
                     ExpectationOutcome& out) {
  const RunResult& r = record.result;
  const std::string bound =
      e.within > 0 ? fmt::format(" (bound {} s)", number(e.within)) : "";
  out.bound = e.within > 0 ? e.within : out.bound;
  if (record.error.empty() && r.status == RunStatus::kConverged) {
    out.measured = r.time_to_converge.value_or(r.end_time);
    set_verdict(
        out, converged_within(r, e.within),
        fmt::format("converged in {} s{}", number(out.measured), bound));
    return;
  }
  set_verdict(out, false,
              fmt::format("not converged: {}{}", describe_end(record), bound));
}

void check_no_collision(const RunRecord& record, ExpectationOutcome& out) {
  const RunResult& r = record.result;
  out.bound = 0;
  out.measured = static_cast<double>(r.collisions.size());
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
  } else if (r.collisions.empty()) {
    set_verdict(out, true,
                fmt::format("no collision in {} s simulated (ended: {})",
                            number(r.end_time), to_string(r.status)));
  } else {
    const std::size_t more = r.collisions.size() - 1;
    set_verdict(out, false,
                fmt::format("collision: {}{}", collision_text(r.collisions[0]),
                            more ? fmt::format(" (and {} more)", more) : ""));
  }
}

void check_stalled(const ir::Expectation& e, const ir::Task& task,
                   const RunRecord& record, ExpectationOutcome& out) {
  const std::string expected =
      e.stall_class ? fmt::format("stalled as {}", to_string(*e.stall_class))
                    : std::string("stalled");
  const RunResult& r = record.result;
  if (!record.error.empty()) {
    set_verdict(
        out, false,
        fmt::format("{} (expected {})", describe_end(record), expected));
    return;
  }
  auto matches = [&](const StallEvent& s) {
    return !e.stall_class || s.diagnosis.kind == *e.stall_class;
  };
  if (task.replan.enabled) {
    // With replanning, the run goes on after a stall: any stall event counts.
    for (const StallEvent& s : r.stalls) {
      if (!matches(s)) continue;
      out.measured = s.t;
      set_verdict(out, true,
                  fmt::format("stall at {} s as {}, run ended {} (expected {})",
                              number(s.t), to_string(s.diagnosis.kind),
                              to_string(r.status), expected));
      return;
    }
    std::string seen;
    for (const StallEvent& s : r.stalls)
      seen +=
          (seen.empty() ? "" : ", ") + std::string(to_string(s.diagnosis.kind));
    set_verdict(out, false,
                fmt::format("{}{} (expected {})", describe_end(record),
                            seen.empty() ? ", no stall event"
                                         : "; stall events: " + seen,
                            expected));
    return;
  }
  const bool held = r.status == RunStatus::kStalled && !r.stalls.empty() &&
                    matches(r.stalls.back());
  if (r.status == RunStatus::kStalled) out.measured = r.end_time;
  set_verdict(out, held,
              fmt::format("{} (expected {})", describe_end(record), expected));
}

void check_energy(const ir::Expectation& e, const RunRecord& record,
                  ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
    return;
  }
  const EnergyWatch& w = record.result.energy;
  std::string bound_text;
  if (e.tolerance > 0) {
    out.bound = e.tolerance;
    bound_text = fmt::format("bound {} J", number(out.bound));
  } else {
    const double scale =
        std::max(std::abs(w.initial), EnergyWatch::kEnergyFloor);
    out.bound = kEnergyRelativeBound * scale;
    bound_text =
        fmt::format("bound {} x {} J = {} J", number(kEnergyRelativeBound),
                    number(scale), number(out.bound));
  }
  // The default bound is on the rise beyond the zero-order hold's from rest
  // (EnergyWatch::hold_allowance); a stated tolerance is on the rise itself.
  const bool hold_allowed = e.tolerance <= 0 && w.hold_allowance > 0;
  out.measured = hold_allowed ? w.max_excess : w.max_increase;
  std::string figure =
      w.max_increase > 0
          ? fmt::format("energy rose by at most {} J at {} s",
                        number(w.max_increase), number(w.max_increase_time))
          : fmt::format(
                "energy fell at every control sample (largest change {} J)",
                number(w.max_increase));
  if (hold_allowed && w.first_increase > 0) {
    figure += fmt::format(
        "; the first control period's {} J is the zero-order hold's from rest "
        "(T^4/8 a^T S a = {} J, allowed with 25 % for the higher orders)",
        number(w.first_increase), number(w.hold_allowance));
  }
  const std::string note = w.exact || w.note.empty() ? "" : "; " + w.note;
  set_verdict(out, out.measured <= out.bound,
              fmt::format("{} ({}){}", figure, bound_text, note));
}

void check_replans(const ir::Expectation& e, const RunRecord& record,
                   ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
    return;
  }
  const std::size_t replans = record.result.replans.size();
  out.measured = static_cast<double>(replans);
  out.bound = e.max_replans;
  set_verdict(out,
              replans <= static_cast<std::size_t>(std::max(0, e.max_replans)),
              fmt::format("{} replan{}, run {} (bound {})", replans,
                          replans == 1 ? "" : "s", describe_end(record),
                          e.max_replans));
}

void check_status(const ir::Expectation& e, const RunRecord& record,
                  ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false,
                fmt::format("{} (expected status {})", describe_end(record),
                            to_string(e.status)));
    return;
  }
  set_verdict(out, record.result.status == e.status,
              fmt::format("status {}: {} (expected {})",
                          to_string(record.result.status), describe_end(record),
                          to_string(e.status)));
}

void check_final_q(const ir::Expectation& e, const ArmModel& model,
                   const RunRecord& record, ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
    return;
  }
  const Eigen::VectorXd& q = record.result.final_q;
  if (e.q_near.size() != q.size()) {
    set_verdict(
        out, false,
        fmt::format(
            "the expected q has {} entries but {} has {} joints; give one value per joint",
            e.q_near.size(), model.name, q.size()));
    return;
  }
  out.measured = (q - e.q_near).norm();
  out.bound = e.tolerance;
  set_verdict(
      out, out.measured <= out.bound,
      fmt::format("final q {} rad from the target (bound {} rad); final q {}",
                  number(out.measured), number(out.bound), vector_text(q)));
}

void check_tube(const ir::Expectation& e, const RunRecord& record,
                ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
    return;
  }
  const RunResult& r = record.result;
  out.bound = e.max_distance;
  if (r.max_curve_distance < 0.0) {
    set_verdict(out, false, "the run followed no curve");
    return;
  }
  out.measured = r.max_curve_distance;
  set_verdict(
      out, out.measured <= out.bound,
      fmt::format("largest distance from the curve {} mm at t = {} s "
                  "(bound {} mm)",
                  number(1e3 * out.measured), number(r.max_curve_distance_time),
                  number(1e3 * out.bound)));
}

void check_max_torque(const ir::Expectation& e, const ArmModel& model,
                      const RunRecord& record, ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
    return;
  }
  out.measured = record.max_torque;
  out.bound = e.max_torque;
  const int j = record.max_torque_joint;
  const bool prismatic =
      j >= 0 && j < model.dof() &&
      model.joints[static_cast<std::size_t>(j)].type == JointType::kPrismatic;
  const std::string unit = prismatic ? "N" : "N m";
  const std::string where =
      j >= 0 && j < model.dof()
          ? fmt::format(" at joint {} (t = {} s)",
                        model.joints[static_cast<std::size_t>(j)].name,
                        number(record.max_torque_time))
          : "";
  set_verdict(
      out, out.measured <= out.bound,
      fmt::format("max torque {} {}{} (bound {} {})", number(out.measured),
                  unit, where, number(out.bound), unit));
}

// `expect within limits`: the peaks of velocity, acceleration and effort
// (RunResult::limits) at or below their limits. Measured: the largest
// ratio peak / limit of the three kinds; bound 1.
void check_within_limits(const ArmModel& model, const RunRecord& record,
                         ExpectationOutcome& out) {
  if (!record.error.empty()) {
    set_verdict(out, false, describe_end(record));
    return;
  }
  const LimitReport& limits = record.result.limits;
  std::string message;
  double worst = 0.0;
  for (const LimitKind kind : enum_values<LimitKind>()) {
    const LimitPeaks& p = limits.of(kind);
    if (p.max_joint < 0) {
      message += fmt::format("{}{}: no limits", message.empty() ? "" : "; ",
                             to_string(kind));
      continue;
    }
    worst = std::max(worst, p.max_ratio);
    message += fmt::format(
        "{}{} peak {} of its limit at joint {}", message.empty() ? "" : "; ",
        to_string(kind), number(p.max_ratio),
        model.joints[static_cast<std::size_t>(p.max_joint)].name);
    if (p.violation_samples > 0)
      message += fmt::format(" ({} samples beyond)", p.violation_samples);
  }
  if (limits.first_violation) {
    const LimitViolation& v = *limits.first_violation;
    message +=
        fmt::format("; first beyond: {} of joint {} at t = {} s ({} > {})",
                    to_string(v.kind), v.joint_name, number(v.t),
                    number(v.value), number(v.limit));
  }
  out.measured = worst;
  out.bound = 1.0;
  set_verdict(
      out, limits.within() && record.result.status != RunStatus::kLimitExceeded,
      message);
}

// The payload estimate's gravity torque against the plant payload's, at
// the end of the run (RunResult::adaptation).
void check_estimate(const ir::Expectation& e, const RunRecord& record,
                    ExpectationOutcome& out) {
  const std::optional<AdaptationReport>& a = record.result.adaptation;
  out.bound = e.tolerance;
  if (!a) {
    set_verdict(out, false, "the run has no payload estimate");
    return;
  }
  out.measured = a->torque_error_relative;
  set_verdict(
      out, a->torque_error_relative <= e.tolerance,
      fmt::format(
          "estimate m {:.4g} kg, m c [{:.4g}, {:.4g}, {:.4g}] kg m: its gravity torque {:.4g} N m against the payload's {:.4g} N m, error {:.3g} relative (bound {}); {}",
          a->estimate[0], a->estimate[1], a->estimate[2], a->estimate[3],
          a->estimate_torque, a->plant_torque, a->torque_error_relative,
          number(e.tolerance), describe_end(record)));
}

// The checks of a sampled form, over its set's runs.
void check_sampled(const ir::Expectation& e, const ExpectationPlan& plan,
                   const StartSet& set, const std::vector<RunRecord>& records,
                   ExpectationOutcome& out) {
  const bool converged = e.kind == ir::ExpectKind::kConverged;
  const bool estimate = e.kind == ir::ExpectKind::kEstimate;
  int held = 0;
  double worst = 0.0;
  int first_failure = -1;
  // How the failed runs ended, as the sweep counts outcomes.
  std::map<SweepOutcome, int> failures;
  for (int i = 0;
       i < set.count && set.first_run + i < static_cast<int>(records.size());
       ++i) {
    const RunRecord& record =
        records[static_cast<std::size_t>(set.first_run + i)];
    const std::optional<AdaptationReport>& a = record.result.adaptation;
    if (estimate && a) worst = std::max(worst, a->torque_error_relative);
    const bool ok = record.error.empty() &&
                    (converged  ? converged_within(record.result, e.within)
                     : estimate ? a && a->torque_error_relative <= e.tolerance
                                : record.result.collisions.empty());
    if (ok) {
      ++held;
      continue;
    }
    ++failures[record.error.empty() ? sweep_outcome(record.result)
                                    : SweepOutcome::kNotRun];
    if (first_failure < 0) first_failure = i;
  }
  const int drawn = std::min<int>(
      set.count, static_cast<int>(records.size()) - set.first_run);
  out.runs = drawn;
  out.held = held;
  out.measured = held;
  out.bound = e.random_starts;
  std::string message =
      converged
          ? fmt::format("{}/{} converged{}", held, e.random_starts,
                        e.within > 0
                            ? fmt::format(" within {} s", number(e.within))
                            : "")
      : estimate
          ? fmt::format(
                "{}/{} estimates' gravity torque within {} of the payload's (worst {:.3g})",
                held, e.random_starts, number(e.tolerance), worst)
          : fmt::format("{}/{} without collision", held, e.random_starts);
  const Interval rate = wilson_interval(held, drawn);
  message += fmt::format(" (95 % interval {}-{} %)", number(100 * rate.lower),
                         number(100 * rate.upper));
  if (!failures.empty()) {
    std::string ends;
    for (const auto& [outcome, count] : failures)
      ends += fmt::format("{}{} {}", ends.empty() ? "" : ", ", count,
                          to_string(outcome));
    message += "; failed runs: " + ends;
  }
  if (set.redrawn > 0)
    message += fmt::format("; {} start{} in collision drawn again", set.redrawn,
                           set.redrawn == 1 ? "" : "s");
  if (!set.error.empty()) message += "; " + set.error;
  if (first_failure >= 0) {
    const RunRecord& record =
        records[static_cast<std::size_t>(set.first_run + first_failure)];
    const std::string what =
        estimate && record.error.empty() && record.result.adaptation
            ? fmt::format("gravity torque error {:.3g} relative, {}",
                          record.result.adaptation->torque_error_relative,
                          describe_end(record))
        : converged || !record.error.empty() || record.result.collisions.empty()
            ? describe_end(record)
            : "collision " + collision_text(record.result.collisions.front());
    message += fmt::format(
        "; first failure: start #{} {}: {}", first_failure + 1,
        vector_text(
            plan.runs[static_cast<std::size_t>(set.first_run + first_failure)]
                .start),
        what);
  }
  set_verdict(out, held == e.random_starts && set.error.empty(),
              std::move(message));
}

}  // namespace

double default_duration(const ir::Task& task) {
  double within = 0.0;
  for (const ir::Expectation& e : task.expectations)
    within = std::max(within, e.within);
  return within > 0 ? kDurationFactor * within : kDefaultDuration;
}

std::string describe(const ir::Expectation& e) {
  std::string text = "expect ";
  switch (e.kind) {
    case ir::ExpectKind::kConverged:
      text += "converged";
      if (e.within > 0) text += fmt::format(" within {} s", number(e.within));
      if (e.tolerance > 0 && e.angle_tolerance > 0) {
        text += fmt::format(" tolerance {} m, {} rad", number(e.tolerance),
                            number(e.angle_tolerance));
      } else if (e.tolerance > 0) {
        text += fmt::format(" tolerance {}", number(e.tolerance));
      }
      break;
    case ir::ExpectKind::kNoCollision:
      text += "no collision";
      break;
    case ir::ExpectKind::kStalled:
      text += "stalled";
      if (e.stall_class)
        text += fmt::format(" as {}", to_string(*e.stall_class));
      break;
    case ir::ExpectKind::kEnergyNonincreasing:
      text += "energy nonincreasing";
      if (e.tolerance > 0)
        text += fmt::format(" tolerance {} J", number(e.tolerance));
      break;
    case ir::ExpectKind::kReplans:
      text += fmt::format("replans <= {}", e.max_replans);
      break;
    case ir::ExpectKind::kStatus:
      text += fmt::format("status {}", to_string(e.status));
      break;
    case ir::ExpectKind::kFinalQNear: {
      std::string values;
      for (Eigen::Index i = 0; i < e.q_near.size(); ++i)
        values += (i ? ", " : "") + number(e.q_near[i]);
      text += fmt::format("final q near [{}] tolerance {}", values,
                          number(e.tolerance));
      break;
    }
    case ir::ExpectKind::kMaxTorque:
      text += fmt::format("max torque <= {}", number(e.max_torque));
      break;
    case ir::ExpectKind::kTube:
      text += fmt::format("tube <= {}", number(e.max_distance));
      break;
    case ir::ExpectKind::kWithinLimits:
      text += "within limits";
      break;
    case ir::ExpectKind::kEstimate:
      text += fmt::format("estimate tolerance {}", number(e.tolerance));
      break;
    case ir::ExpectKind::kOutcome:
      text += fmt::format("outcome {}", to_string(e.outcome));
      break;
  }
  if (e.random_starts > 0) {
    text += fmt::format(" from {} random starts{} seed {}", e.random_starts,
                        e.within_limits ? " within limits" : "", e.seed);
  }
  return text;
}

bool penetrates_scene(const ArmModel& model,
                      const std::vector<ir::SceneObject>& objects,
                      const Eigen::VectorXd& q) {
  if (objects.empty() || model.collisions.empty()) return false;
  return deepest_penetration(model, scene_solids(objects), q).collision >= 0;
}

std::vector<Eigen::VectorXd> draw_random_starts(const ArmModel& model,
                                                const ir::Task& task, int count,
                                                bool within_limits,
                                                std::uint64_t seed,
                                                int max_redraws, int* redrawn) {
  // The sweep's samples, one stream per index (sweep.hpp): start i is the
  // same whatever else is drawn.
  SweepSpace space;
  space.seed = seed;
  space.starts = within_limits ? StartRegion::kLimits : StartRegion::kAround;
  space.start_radius = kNoiseHalfWidth;
  std::vector<Eigen::VectorXd> starts;
  int rejected = 0;
  for (int i = 0; i < count; ++i) {
    space.max_redraws = max_redraws - rejected;
    SweepDraw draw =
        draw_sample(model, task, space, static_cast<std::uint64_t>(i));
    rejected += draw.redraws;
    if (!draw.clear) break;
    starts.push_back(std::move(draw.start));
  }
  if (redrawn) *redrawn = rejected;
  return starts;
}

ExpectationPlan plan_expectations(const ArmModel& model, const ir::Task& task,
                                  const ExpectationOptions& options) {
  ExpectationPlan plan;
  plan.options = options;
  // The task's `plant payload` is part of what it tests, unless the caller
  // simulates a payload of its own.
  if (plan.options.simulation.plant.payload.mass == 0.0) {
    plan.options.simulation.plant.payload = task_payload(task);
  }
  // Likewise its `plant stops` and `plant friction`.
  add_task_plant_features(task, plan.options.simulation.plant);
  const double duration = nominal_duration(task, options);
  bool torque = false, nominal = false;
  for (const ir::Expectation& e : task.expectations) {
    torque = torque || e.kind == ir::ExpectKind::kMaxTorque;
    nominal = nominal || !is_sampled(e);
  }
  if (nominal) {
    PlannedRun run;
    run.start = task.start;
    run.duration = duration;
    run.record_torque = torque;
    plan.nominal_run = 0;
    plan.runs.push_back(std::move(run));
  }
  const double control_period = options.simulation.control_period;
  for (const ir::Expectation& e : task.expectations) {
    if (!is_sampled(e)) {
      plan.set_of.push_back(-1);
      continue;
    }
    // A sampled `converged within T` cannot pass after T: stop there.
    const double set_duration =
        options.duration <= 0 && e.kind == ir::ExpectKind::kConverged &&
                e.within > 0
            ? std::min(duration, e.within + control_period)
            : duration;
    auto same = std::find_if(
        plan.sets.begin(), plan.sets.end(), [&](const StartSet& s) {
          return s.count == e.random_starts &&
                 s.within_limits == e.within_limits && s.seed == e.seed &&
                 s.duration == set_duration;
        });
    if (same != plan.sets.end()) {
      plan.set_of.push_back(static_cast<int>(same - plan.sets.begin()));
      continue;
    }
    StartSet set;
    set.count = e.random_starts;
    set.within_limits = e.within_limits;
    set.seed = e.seed;
    set.duration = set_duration;
    set.first_run = static_cast<int>(plan.runs.size());
    const std::vector<Eigen::VectorXd> starts =
        draw_random_starts(model, task, e.random_starts, e.within_limits,
                           e.seed, options.max_redraws, &set.redrawn);
    if (static_cast<int>(starts.size()) < set.count) {
      set.error = fmt::format(
          "only {} of {} random starts were clear of the scene after {} draws in collision",
          starts.size(), set.count, set.redrawn);
    }
    set.count = static_cast<int>(starts.size());
    for (int i = 0; i < set.count; ++i) {
      PlannedRun run;
      run.start = starts[static_cast<std::size_t>(i)];
      run.duration = set_duration;
      run.set = static_cast<int>(plan.sets.size());
      run.index = i;
      plan.runs.push_back(std::move(run));
    }
    plan.set_of.push_back(static_cast<int>(plan.sets.size()));
    plan.sets.push_back(std::move(set));
  }
  return plan;
}

RunRecord execute_run(const ArmModel& model, const ir::Task& task,
                      const ExpectationPlan& plan, int run,
                      RunObserver* observer) {
  const PlannedRun& planned = plan.runs.at(static_cast<std::size_t>(run));
  RunRecord record;
  record.executed = true;
  SimulationOptions sim = plan.options.simulation;
  sim.duration = planned.duration;
  sim.log_every = planned.record_torque || observer ? 1 : 0;
  // The simulator keeps a reference to its task: a copy with this start.
  ir::Task started = task;
  started.start = planned.start;
  TorqueRecorder recorder(record, plan.options.interrupt, observer);
  try {
    Simulator simulator(model, started, sim);
    record.result = simulator.run(&recorder);
  } catch (const SimulationError& e) {
    record.error = e.what();
  } catch (const LawError& e) {
    record.error = e.what();
  }
  return record;
}

std::vector<ExpectationOutcome> judge_expectations(
    const ArmModel& model, const ir::Task& task, const ExpectationPlan& plan,
    const std::vector<RunRecord>& records) {
  std::vector<ExpectationOutcome> outcomes;
  for (std::size_t k = 0; k < task.expectations.size(); ++k) {
    const ir::Expectation& e = task.expectations[k];
    ExpectationOutcome out = start_outcome(e);
    const int set_index = k < plan.set_of.size() ? plan.set_of[k] : -1;
    // Any run it reads that was interrupted or not run: not evaluated.
    const int first =
        set_index < 0
            ? plan.nominal_run
            : plan.sets[static_cast<std::size_t>(set_index)].first_run;
    const int count =
        set_index < 0 ? 1
                      : plan.sets[static_cast<std::size_t>(set_index)].count;
    bool evaluable = first >= 0 || count == 0;
    for (int i = 0; evaluable && i < count; ++i) {
      const std::size_t at = static_cast<std::size_t>(first + i);
      evaluable = at < records.size() && records[at].executed &&
                  (!records[at].error.empty() ||
                   records[at].result.status != RunStatus::kInterrupted);
    }
    if (!evaluable) {
      out.verdict = Verdict::kSkip;
      out.message = "not evaluated: its run was interrupted";
      outcomes.push_back(std::move(out));
      continue;
    }
    if (set_index >= 0) {
      check_sampled(e, plan, plan.sets[static_cast<std::size_t>(set_index)],
                    records, out);
      outcomes.push_back(std::move(out));
      continue;
    }
    const RunRecord& record = records[static_cast<std::size_t>(first)];
    out.runs = 1;
    switch (e.kind) {
      case ir::ExpectKind::kConverged:
        check_converged(e, record, out);
        break;
      case ir::ExpectKind::kNoCollision:
        check_no_collision(record, out);
        break;
      case ir::ExpectKind::kStalled:
        check_stalled(e, task, record, out);
        break;
      case ir::ExpectKind::kEnergyNonincreasing:
        check_energy(e, record, out);
        break;
      case ir::ExpectKind::kReplans:
        check_replans(e, record, out);
        break;
      case ir::ExpectKind::kStatus:
        check_status(e, record, out);
        break;
      case ir::ExpectKind::kFinalQNear:
        check_final_q(e, model, record, out);
        break;
      case ir::ExpectKind::kMaxTorque:
        check_max_torque(e, model, record, out);
        break;
      case ir::ExpectKind::kTube:
        check_tube(e, record, out);
        break;
      case ir::ExpectKind::kWithinLimits:
        check_within_limits(model, record, out);
        break;
      case ir::ExpectKind::kEstimate:
        check_estimate(e, record, out);
        break;
      case ir::ExpectKind::kOutcome:
        // A sequence's (judge_sequence): a task's run has none.
        set_verdict(out, false, "a single run has no sequence outcome");
        break;
    }
    out.held = out.verdict == Verdict::kPass ? 1 : 0;
    outcomes.push_back(std::move(out));
  }
  return outcomes;
}

std::vector<ExpectationOutcome> evaluate_expectations(
    const ArmModel& model, const ir::Task& task,
    const ExpectationOptions& options) {
  const ExpectationPlan plan = plan_expectations(model, task, options);
  std::vector<RunRecord> records;
  records.reserve(plan.runs.size());
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    records.push_back(execute_run(model, task, plan, static_cast<int>(i)));
  return judge_expectations(model, task, plan, records);
}

}  // namespace natmo
