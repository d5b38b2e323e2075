// A sequence's steps on one simulated arm (see sequence.hpp).
#include "natmo/runtime/sequence.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "natmo/runtime/law.hpp"

namespace natmo {
namespace {

// The user's observer, on the sequence's clock and with the step's name in
// the mode column; records the step's largest torque.
class StepObserver : public RunObserver {
 public:
  StepObserver(RunObserver* inner, RunRecord& record, std::string step,
               double offset)
      : inner_(inner),
        record_(record),
        step_(std::move(step)),
        offset_(offset) {}
  void on_sample(const Sample& s) override {
    record_.record_torque(s.tau, offset_ + s.t);
    if (!inner_) return;
    mode_ = step_;
    if (s.mode != "law") {
      mode_ += ' ';
      mode_ += s.mode;
    }
    const Sample shifted{
        offset_ + s.t,     s.q,      s.qd,  s.tau,         s.potential,
        s.kinetic,         s.energy, mode_, s.term_values, s.object_values,
        s.payload_estimate};
    inner_->on_sample(shifted);
  }
  bool interrupt_requested() override {
    return inner_ && inner_->interrupt_requested();
  }

 private:
  RunObserver* inner_;
  RunRecord& record_;
  std::string step_;
  double offset_;
  std::string mode_;
};

bool criterion_met(const ir::Step& step, const RunResult& r) {
  switch (step.until) {
    case ir::StepCriterion::kConverged:
      return r.status == RunStatus::kConverged;
    case ir::StepCriterion::kTime:
      return r.status == RunStatus::kConverged ||
             r.status == RunStatus::kTimeout;
    case ir::StepCriterion::kStalled:
      return r.status == RunStatus::kStalled &&
             (!step.stall_class ||
              (!r.stalls.empty() &&
               r.stalls.back().diagnosis.kind == *step.stall_class));
  }
  return false;
}

void merge_peaks(LimitPeaks& into, const LimitPeaks& from) {
  if (into.peak.size() == 0) {
    into = from;
    return;
  }
  into.peak = into.peak.cwiseMax(from.peak);
  into.ratio = into.ratio.cwiseMax(from.ratio);
  if (from.max_ratio > into.max_ratio) {
    into.max_ratio = from.max_ratio;
    into.max_joint = from.max_joint;
  }
  into.violation_samples += from.violation_samples;
}

// Adds one step's run to the whole (see SequenceResult::merged).
void merge_step(RunRecord& whole, const StepRun& step) {
  const RunResult& r = step.record.result;
  RunResult& w = whole.result;
  const double t0 = step.start_time;
  whole.executed = true;
  if (!step.record.error.empty()) whole.error = step.record.error;
  w.status = r.status;
  w.end_time = t0 + r.end_time;
  w.time_to_converge = r.time_to_converge
                           ? std::optional<double>(t0 + *r.time_to_converge)
                           : std::nullopt;
  w.final_errors = r.final_errors;
  w.final_speed = r.final_speed;
  w.final_q = r.final_q;
  w.final_qd = r.final_qd;
  for (StallEvent s : r.stalls) {
    s.t += t0;
    s.window_start += t0;
    w.stalls.push_back(std::move(s));
  }
  for (CollisionEvent c : r.collisions) {
    c.t += t0;
    if (c.end_time >= 0) c.end_time += t0;
    w.collisions.push_back(std::move(c));
  }
  for (ReplanEvent p : r.replans) {
    p.t += t0;
    if (p.end_time >= 0) p.end_time += t0;
    w.replans.push_back(std::move(p));
  }
  if (!r.failure.empty()) w.failure = r.failure;
  w.energy = r.energy;
  w.divergence = r.divergence;
  merge_peaks(w.limits.velocity, r.limits.velocity);
  merge_peaks(w.limits.acceleration, r.limits.acceleration);
  merge_peaks(w.limits.effort, r.limits.effort);
  if (!w.limits.first_violation && r.limits.first_violation) {
    w.limits.first_violation = r.limits.first_violation;
    w.limits.first_violation->t += t0;
  }
  if (r.max_curve_distance > w.max_curve_distance) {
    w.max_curve_distance = r.max_curve_distance;
    w.max_curve_distance_time = t0 + r.max_curve_distance_time;
  }
  w.steps += r.steps;
  w.control_samples += r.control_samples;
  w.logged_samples += r.logged_samples;
  w.saturated_samples += r.saturated_samples;
  w.governed_samples += r.governed_samples;
  w.stop_hits += r.stop_hits;
  w.wall_seconds += r.wall_seconds;
  w.adaptation = r.adaptation;
  if (step.record.max_torque_joint >= 0 &&
      (whole.max_torque_joint < 0 ||
       step.record.max_torque > whole.max_torque)) {
    whole.max_torque = step.record.max_torque;
    whole.max_torque_joint = step.record.max_torque_joint;
    whole.max_torque_time = step.record.max_torque_time;
  }
}

}  // namespace

SequenceResult run_sequence(const ArmModel& model, const ir::Program& program,
                            const ir::Sequence& sequence,
                            const SimulationOptions& base,
                            RunObserver* observer) {
  const int steps = static_cast<int>(sequence.steps.size());
  for (const ir::Step& step : sequence.steps) {
    if (step.task < 0 || step.task >= static_cast<int>(program.tasks.size()))
      throw std::invalid_argument(
          fmt::format("sequence '{}': step '{}' names no task of the program",
                      sequence.name, step.name));
  }
  SequenceResult result;
  Payload payload;  // the plant's
  bool known = false;
  PayloadParameters estimate = PayloadParameters::Zero();
  Eigen::VectorXd q, qd;
  double clock = 0.0;
  bool branched = false;
  int index = 0;
  while (index >= 0 && index < steps) {
    const ir::Step& step = sequence.steps[static_cast<std::size_t>(index)];
    ir::Task task = program.tasks[static_cast<std::size_t>(step.task)];
    SimulationOptions o = base;
    if (q.size() > 0) {
      task.start = q;
      o.initial_velocity = qd;
    }
    if (step.grasp) {
      payload.mass = step.grasp->mass;
      payload.com = step.grasp->com;
      payload.inertia = step.grasp->inertia;
      known = step.known;
    } else if (step.release) {
      // The tip holds nothing once it lets go: what the estimate learnt of
      // the payload leaves with it.
      if (!known) estimate = PayloadParameters::Zero();
      payload = Payload{};
      known = false;
    }
    // A known grasp is part of the law's model (its weight and its inertia,
    // for the gravity compensation and the limit governor alike) and so of
    // the plant's; an unknown one is the plant's only.
    const bool modelled = known && payload.mass > 0.0;
    const ArmModel carrying = modelled ? with_payload(model, payload) : model;
    o.plant.payload = modelled ? Payload{} : payload;
    o.start_estimate = estimate;
    add_task_plant_features(task, o.plant);
    const double task_time = default_duration(task);
    switch (step.until) {
      case ir::StepCriterion::kConverged:
        o.duration = step.time > 0.0 ? step.time : task_time;
        break;
      case ir::StepCriterion::kTime:
        o.duration = step.time;
        o.stop_at_convergence = false;
        o.stop_on_stall = false;
        break;
      case ir::StepCriterion::kStalled:
        o.duration = task_time;
        break;
    }
    StepRun run;
    run.step = index;
    run.name = step.name;
    run.start_time = clock;
    run.duration = o.duration;
    run.payload = payload;
    run.payload_known = known;
    run.record.executed = true;
    StepObserver step_observer(observer, run.record, step.name, clock);
    try {
      Simulator simulator(carrying, task, o);
      run.record.result = simulator.run(&step_observer);
    } catch (const SimulationError& e) {
      run.record.error = e.what();
    } catch (const LawError& e) {
      run.record.error = e.what();
    }
    const RunResult& r = run.record.result;
    run.met = run.record.error.empty() && criterion_met(step, r);
    merge_step(result.merged, run);
    const bool interrupted =
        run.record.error.empty() && r.status == RunStatus::kInterrupted;
    const bool diverged = !run.record.error.empty() ||
                          r.status == RunStatus::kDiverged ||
                          !r.final_q.allFinite() || r.final_q.size() == 0;
    if (run.record.error.empty()) {
      clock += r.end_time;
      q = r.final_q;
      qd = r.final_qd;
      if (r.adaptation) estimate = r.adaptation->estimate;
    }
    const bool met = run.met;
    const int next = met ? step.next : step.on_failure;
    result.steps.push_back(std::move(run));
    if (interrupted) {
      result.interrupted = true;
      result.outcome = ir::SequenceOutcome::kFailed;
      return result;
    }
    // No state to go on from: the sequence ends here.
    if (diverged && !met) {
      result.outcome = ir::SequenceOutcome::kFailed;
      return result;
    }
    if (!met) {
      if (next == ir::kEndSequence) {
        result.outcome = ir::SequenceOutcome::kFailed;
        return result;
      }
      branched = true;
    }
    index = next == ir::kNextStep      ? index + 1
            : next == ir::kEndSequence ? steps
                                       : next;
  }
  result.outcome = branched ? ir::SequenceOutcome::kRecovered
                            : ir::SequenceOutcome::kCompleted;
  return result;
}

std::vector<ExpectationOutcome> judge_sequence(const ArmModel& model,
                                               const ir::Program& program,
                                               const ir::Sequence& sequence,
                                               const SequenceResult& result) {
  std::vector<ExpectationOutcome> outcomes;
  for (const ir::Expectation& e : sequence.expectations) {
    if (e.kind == ir::ExpectKind::kOutcome) {
      ExpectationOutcome out;
      out.kind = e.kind;
      out.loc = e.loc;
      out.text = e.text.empty() ? describe(e) : e.text;
      out.runs = 1;
      const bool held = result.outcome == e.outcome;
      out.verdict = held ? Verdict::kPass : Verdict::kFail;
      out.held = held ? 1 : 0;
      std::string path;
      for (const StepRun& s : result.steps) {
        path += fmt::format("{}{} {}", path.empty() ? "" : ", ", s.name,
                            s.met ? "met" : "not met");
      }
      out.message =
          fmt::format("outcome {} (expected {}): {}", to_string(result.outcome),
                      to_string(e.outcome), path);
      outcomes.push_back(std::move(out));
      continue;
    }
    const StepRun* step = nullptr;
    if (e.step >= 0) {
      for (const StepRun& s : result.steps)
        if (s.step == e.step) step = &s;
      if (!step) {
        ExpectationOutcome out;
        out.kind = e.kind;
        out.loc = e.loc;
        out.text = e.text.empty() ? describe(e) : e.text;
        out.verdict = Verdict::kFail;
        out.message =
            fmt::format("step '{}' did not run",
                        sequence.steps[static_cast<std::size_t>(e.step)].name);
        outcomes.push_back(std::move(out));
        continue;
      }
    }
    // The task whose run it reads (its stall rules and goals), with this
    // expectation alone.
    const int task_index =
        step ? sequence.steps[static_cast<std::size_t>(step->step)].task
        : result.steps.empty()
            ? sequence.steps.front().task
            : sequence.steps[static_cast<std::size_t>(result.steps.back().step)]
                  .task;
    ir::Task task = program.tasks[static_cast<std::size_t>(task_index)];
    task.expectations = {e};
    task.expectations.front().random_starts = 0;
    ExpectationPlan plan;
    plan.runs.resize(1);
    plan.set_of = {-1};
    plan.nominal_run = 0;
    const std::vector<RunRecord> records = {step ? step->record
                                                 : result.merged};
    std::vector<ExpectationOutcome> judged =
        judge_expectations(model, task, plan, records);
    outcomes.push_back(std::move(judged.front()));
  }
  return outcomes;
}

}  // namespace natmo
