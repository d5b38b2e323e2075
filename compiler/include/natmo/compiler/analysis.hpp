// Stability analysis of a lowered task (`natmo check --explain`): which of
// Koditschek's results applies to tau = g(q) - K2 qdot - sum J^T grad phi,
// and what that means for the user.
//
//   Theorem 1  joint-space quadratic goal, K1 and K2 SPD, gravity
//              compensated (joint-limit barriers allowed: they are convex and
//              zero away from the limits): the goal is globally
//              asymptotically stable.
//   Theorem 2  task-space goal: the arm converges to the critical points of
//              the total potential, which include spurious equilibria at
//              kinematic singularities (J^T K e = 0 with e != 0).
// Plus: FIRAS obstacle terms (stall points possible), no gravity
// compensation (equilibrium shifted: sag), torque limits (saturation voids
// the theorems), zero or partial damping (never settles), non-smooth
// expressions, orientation potentials (antipodal critical points).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "natmo/compiler/compilation.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo::compiler {

enum class StabilityResult {
  kTheorem1,  // global asymptotic stability of the joint goal
  kTheorem2,  // convergence to the critical set, singularities included
  kNone,      // no theorem covers the task (see the findings)
};
std::string_view to_string(StabilityResult result);

struct Finding {
  enum class Severity { kNote, kAdvice, kWarning };
  Severity severity = Severity::kNote;
  ir::FindingId id = ir::FindingId::kTheorem1;  // the stable key
  std::string message;                          // what holds and what to do
  ir::SourceLoc loc;  // the statement it is about (may be empty)
};

struct StabilityReport {
  std::string task;
  StabilityResult result = StabilityResult::kNone;
  std::string summary;  // one line
  std::vector<Finding> findings;
  bool has(ir::FindingId id) const;
};

// The potential of a lowered task at q, writing its gradient: the analysis
// evaluates the task with it to make its torque findings quantitative. The
// runtime's reference evaluator is one (natmo::evaluate_task_potential of
// runtime/potentials.hpp); the compiler itself stays on the IR and the model.
using TaskPotential =
    std::function<double(const ArmModel& model, const ir::Task& task,
                         const Eigen::VectorXd& q, Eigen::VectorXd& grad)>;

// What the analysis assumes of the run.
struct AnalysisOptions {
  double control_period = 1e-3;  // s, natmo run's default
  // Empty: the torque at the start is not estimated (the findings say less).
  TaskPotential task_potential;
};

// The peak joint speed of a task started at rest, estimated at its start
// q0 (the analysis `speed_limits`, finding speed_limit):
//  - energy: with gravity compensated the closed loop's energy
//    1/2 qd^T M qd + phi(q) does not rise (Theorem 1's Lyapunov function),
//    so with phi >= 0 (every built-in term is) 1/2 qd^T M qd <= phi(q0)
//    and |qd_j| <= sqrt(2 phi(q0) (M^-1)_jj): the largest qd_j on that
//    ellipsoid. Evaluated at M(q0), so an estimate where M varies along the
//    motion; sampled control, saturation and a negative user potential
//    void it;
//  - damped: |(K2^-1 grad phi(q0))_j|, the terminal speed under the
//    damping when the start's pull held (an overdamped arm moves about so
//    fast; an underdamped one faster).
// Empty vectors when the task cannot be evaluated (no potential hook, a
// size mismatch) and `energy` empty when gravity is not compensated or the
// plant carries a payload (the energy is then not the closed loop's).
struct JointSpeedEstimate {
  double potential = 0.0;  // phi(q0)
  Eigen::VectorXd energy;  // per joint [rad/s | m/s]
  Eigen::VectorXd damped;  // per joint
};
JointSpeedEstimate estimate_joint_speeds(const ir::Task& task,
                                         const ArmModel& model,
                                         const TaskPotential& task_potential);

// `model` (optional) makes the findings quantitative: gravity sag at the
// goal, torque at the start against the effort limits, the damping against
// the control period.
StabilityReport analyze(const ir::Task& task, const ArmModel* model = nullptr,
                        const AnalysisOptions& options = {});

// The report as text for `natmo check --explain`.
std::string explain(const ir::Task& task, const ArmModel* model = nullptr,
                    const AnalysisOptions& options = {});
std::string explain(const ir::Program& program, const ArmModel* model = nullptr,
                    const AnalysisOptions& options = {});
std::string to_text(const StabilityReport& report);

// Lowers every task of a checked, error-free compilation and explains each
// with its robot model: what `natmo check --explain` prints. The CLI installs
// it, with the runtime's evaluator, as the front end's hook (cli/main.cpp):
// `compiler::explain_hook() = [](const Compilation& c) { return
// compiler::explain(c, options); };`. A lowering problem comes back as its
// message.
std::string explain(const Compilation& compilation,
                    const AnalysisOptions& options = {});

}  // namespace natmo::compiler
