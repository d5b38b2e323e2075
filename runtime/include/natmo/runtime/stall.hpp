// Goal monitoring, stall detection and stall classification.
//
//  - GoalMonitor: the task's goals (quadratic joint and point goals,
//    orientation goals) and their errors at the current state: joint goal
//    ||q_sel - q*||_2 [rad], point goal ||p - p*|| [m], orientation goal the
//    angle of R*^T R [rad]. Each goal's tolerance is the smallest positive
//    tolerance of the task's `expect converged` expectations (in the goal's
//    own unit), else 1 mm / 1e-3 rad.
//  - StallDetector: the arm has stalled when, over the task's stall window,
//    the joint speed stayed below its threshold while some goal error stayed
//    above tolerance and the total potential fell by less than the progress
//    fraction of its value at the window's start (ir::StallSettings), or of
//    a millionth of its largest value since the run began, if that is more.
//  - classify_stall: what holds the arm, with the numbers that decided it.
//    The tests, in order (the first that applies wins):
//      goal_reached    every goal error within tolerance (not a stall);
//      plant_mismatch  ||grad phi|| is not ~0 although the arm is at rest:
//                      forces outside the potential (friction, an unknown
//                      payload, torque saturation) hold it;
//      joint_limit     a joint inside its barrier margin (or within 1e-3 of
//                      a hard limit) while the goals' gradient pushes it
//                      further in;
//      saddle          the Hessian of phi has a clearly negative eigenvalue
//                      (an unstable critical point: saddle or maximum);
//      singularity     a goal's task-space pull f = K (y - y*) is not small
//                      but its joint-space image J^T f is (relative to
//                      sigma_max(J) ||f||): the arm is at a singular
//                      configuration of that goal's task map, e.g. a planar
//                      arm stretched towards a target out of reach;
//      local_minimum   the goals pull hard, other terms (obstacles, barriers,
//                      expressions) balance them, the Hessian is positive
//                      (semi)definite: a spurious minimum of phi;
//      unclassified    none of these (reported with its numbers).
//    The Hessian comes from central differences of the law's analytic
//    gradient, symmetrised. "Positive semidefinite" allows the flat
//    self-motion directions of redundant arms.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/runtime/law.hpp"

namespace natmo {

class GoalMonitor {
 public:
  // Keeps references to model and task. Allocates here only.
  GoalMonitor(const ArmModel& model, const ir::Task& task);

  // Goal errors at q; `data` must hold the body poses at q (e.g. the law's
  // data after Law::evaluate(q)). Does not allocate.
  void update(const ArmData& data, const Eigen::Ref<const Eigen::VectorXd>& q);

  const std::vector<GoalError>& errors() const { return errors_; }
  bool empty() const { return errors_.empty(); }
  // True when there are goals and every one is within tolerance.
  bool all_met() const;
  // Default tolerances when the task states none.
  static constexpr double kDefaultPointTolerance = 1e-3;  // m
  static constexpr double kDefaultAngleTolerance = 1e-3;  // rad

 private:
  const ArmModel& model_;
  const ir::Task& task_;
  std::vector<GoalError> errors_;
};

// Besides the task's window (at rest, no progress), a stall is declared
// when phi has not reached a new low (by the task's progress fraction) for
// `no_progress_window` seconds, however fast the arm moves: an arm that
// chatters against an obstacle's barrier, or circles, is not at rest but
// gets nowhere. Likewise when phi has not fallen by `slow_progress_fraction`
// of its low for `slow_progress_window` seconds: an arm creeping along a
// shallow valley at 0.05 % of phi per second is hours from its goal. 0 s
// turns either watch off.
class StallDetector {
 public:
  explicit StallDetector(const ir::StallSettings& settings,
                         double no_progress_window = 0.0,
                         double slow_progress_window = 0.0,
                         double slow_progress_fraction = 0.01);

  // One sample at time t; returns true when a stall is declared (the window
  // then restarts). `goals_met`: the convergence expectation holds.
  bool update(double t, double speed, double potential, bool goals_met);
  void reset() {
    armed_ = false;
    peak_potential_ = 0.0;
    no_progress_.tracking = false;
    slow_progress_.tracking = false;
  }
  // Whether the last declared stall came from the no-progress watch.
  bool last_was_no_progress() const { return last_no_progress_; }

  // The window that declared the last stall.
  double window_start() const { return start_time_; }
  double window_start_potential() const { return start_potential_; }
  double last_progress() const { return last_progress_; }  // fraction fallen
  const ir::StallSettings& settings() const { return settings_; }

 private:
  ir::StallSettings settings_;
  bool armed_ = false;
  double start_time_ = 0.0, start_potential_ = 0.0, last_progress_ = 0.0;
  double peak_potential_ = 0.0;  // largest |phi| since reset
  // A watch for new lows of phi: the last low and when it was reached.
  struct LowWatch {
    double window = 0.0, fraction = 0.0;
    bool tracking = false;
    double low = 0.0, time = 0.0;
    // Whether `window` has passed without a new low (by `fraction`).
    bool expired(double t, double potential, double floor);
  };
  LowWatch no_progress_, slow_progress_;
  bool last_no_progress_ = false;
};

// What holds the arm (the list is natmo/ir/enums/stall_class.def).
using ir::StallClass;

// The thresholds of classify_stall (dimensionless unless stated).
struct StallClassifierSettings {
  double hessian_step = 1e-5;  // rad or m: central-difference step
  // ||grad phi|| <= balance * pull_scale counts as "at a critical point",
  // pull_scale = the largest sigma_max(J_i) ||f_i|| over the goals.
  double balance = 0.05;
  // A goal whose ||J^T f|| <= singular_ratio * sigma_max(J) ||f|| has lost
  // its pull in joint space.
  double singular_ratio = 1e-2;
  // An eigenvalue below -negative_curvature * max|eigenvalue| is negative.
  double negative_curvature = 1e-4;
  // Within this of a hard limit without a barrier counts as at the limit.
  double hard_limit_margin = 1e-3;
  // The goals' push on the limited joint must be at least this fraction of
  // the goals' whole joint-space pull.
  double limit_push_share = 0.1;
};

struct StallDiagnosis {
  StallClass kind = StallClass::kUnclassified;
  double potential = 0.0;
  double goal_gradient_norm = 0.0;   // ||sum of the goals' joint gradients||
  double total_gradient_norm = 0.0;  // ||grad phi||
  double pull_scale = 0.0;           // max_i sigma_max(J_i) ||f_i||
  double hessian_min_eigenvalue = 0.0, hessian_max_eigenvalue = 0.0;
  // The task-space goal with the smallest ||J^T f|| / (sigma_max ||f||).
  std::string goal;  // its term name ("" when there is none)
  double jacobian_min_singular_value = 0.0;  // of that goal's task Jacobian
  double jacobian_max_singular_value = 0.0;
  double task_gradient_norm = 0.0;  // ||f||
  double pull_ratio = 1.0;          // ||J^T f|| / (sigma_max ||f||)
  // joint_limit: the trapped joint.
  int joint = -1;
  std::string joint_name;
  double limit_distance = 0.0;  // from the joint to its limit [rad | m]
  double goal_push = 0.0;       // the goals' generalised force into it
  std::string reason;           // one sentence with the deciding numbers
};

// Classifies the state q at rest. Uses law.evaluate (the law's state after
// the call is not that of q). Allocates (it runs once per stall).
StallDiagnosis classify_stall(Law& law, const GoalMonitor& goals,
                              const Eigen::Ref<const Eigen::VectorXd>& q,
                              const StallClassifierSettings& settings = {});

}  // namespace natmo
