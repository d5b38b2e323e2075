// Running a sequence (ir::Sequence): its steps' tasks one after another on
// one simulated arm, and judging its expectations.
//
// Each step runs its task's law with a Simulator from the state the last
// step left: q, qd and the law's payload estimate carry over (the first
// step starts from its task's start, at rest), the scene is the task's. The
// plant's payload is the sequence's: a step's `grasp` sets it from the
// step's start (when `known`, part of the law's model as well: natmo::
// with_payload, its weight and inertia),
// `release` clears it, else it carries over; a task's own `plant payload`
// is for its runs on its own. The step's run ends on its criterion:
//   converged [within T]  the simulator stops at convergence; met when the
//                         run converged (by T; default: default_duration).
//   time T                runs T s without stopping at convergence or a
//                         stall; met unless it ended otherwise (collided,
//                         diverged, limit_exceeded, ...).
//   stalled [as C]        met when the run stalled (its last stall of
//                         class C).
// Met: the next step in order, or `then`'s; not met: `else`'s step, or the
// sequence fails. Every target lies ahead, so a sequence ends.
#pragma once

#include <string>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {

struct StepRun {
  int step = -1;  // ir::Sequence::steps index
  std::string name;
  double start_time = 0.0;  // s, on the sequence's clock
  double duration = 0.0;    // s, the simulator's limit for the step
  bool met = false;         // its criterion
  std::string error;        // the simulator refused the step (then not met)
  Payload payload;          // the plant's during the step
  bool payload_known = false;
  RunRecord record;  // the run (max torque recorded)
};

struct SequenceResult {
  ir::SequenceOutcome outcome = ir::SequenceOutcome::kFailed;
  std::vector<StepRun> steps;  // in the order they ran
  // The whole sequence as one run: the last step's status, final state,
  // errors, energy watch and estimate; every step's stalls, collisions and
  // replans (times on the sequence's clock); limits over all steps; counts
  // summed.
  RunRecord merged;
  bool interrupted = false;
};

// Runs `sequence` of `program` on `model`. `base` gives every step's
// simulator settings (its duration, start state, payloads and stopping
// rules are the step's). The observer sees every step's samples on the
// sequence's clock, its mode column "STEP" (or "STEP plan k ..." while a
// replanned path drives). Throws std::invalid_argument for a sequence that
// does not fit the program (ir::validate's checks).
SequenceResult run_sequence(const ArmModel& model, const ir::Program& program,
                            const ir::Sequence& sequence,
                            const SimulationOptions& base,
                            RunObserver* observer = nullptr);

// One outcome per sequence.expectations entry, in order: `expect in STEP`
// on that step's run (not evaluated, a failure, when the step did not run),
// `expect outcome` on the outcome, the rest on the merged run, as
// judge_expectations checks a task's run.
std::vector<ExpectationOutcome> judge_sequence(const ArmModel& model,
                                               const ir::Program& program,
                                               const ir::Sequence& sequence,
                                               const SequenceResult& result);

}  // namespace natmo
