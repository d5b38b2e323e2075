// Following a replanned path (`on stall replan`): the execution half of
// replanning. The planning half is the Replanner (replanner.hpp, implemented
// by natmo::planning). The Simulator drives both; they are public so that
// tests can exercise them without a stall.
//
// The path is timed under the joints' velocity and acceleration limits
// (TimedPath, path_timing.hpp: rounded corners, the phase-plane bang-bang
// profile) at `limit_fraction` of them (motion_limits, which also says what
// a joint without published limits gets), and tracked by a moving attractor:
// the task's terms with its goals replaced by
//   1/2 (q - r(t))^T K (q - r(t)),
// the damping acting on qd - rd(t), and the inertial feedforward
// M(q) rdd(t) + C(q, qd) qd (Law::set_reference). The obstacle, limit and
// expression terms stay active, their influence guarded at the planner's
// margin: the planned path keeps that clearance, so along it they are zero
// and they only push back an arm that leaves the corridor the planner
// checked. K = M(q0) w^2 and D = 2 M(q0) w, the whole mass matrix at the
// path's start: critically damped tracking at `tracking_frequency` w on
// every joint alike, without inertial coupling between the corrections of
// the joints (w dt stays small for the explicit integrator).
//
// The path's clock is governed by the tracking error e = ||q - r||: it runs
// at rate 1 while e <= lag_slow and slows linearly to a halt at lag_stop, so
// that the attractor waits for an arm that an obstacle holds back instead of
// running away from it (and the reference's speed, rd = r'(clock) * rate,
// slows with it). A clock held below half rate for hold_timeout is a stall
// of the plan (replanned as today). After the path's end the attractor holds
// its last point; the task's own law takes over when ||q - q_end|| <
// final_distance and ||qd|| < final_speed, so that a soft task goal does not
// have to crawl the last stretch; settle_timeout after the end without that
// is a stall of the plan.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/motion_limits.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/path_timing.hpp"

namespace natmo {

struct PathFollowOptions {
  // The path is timed at this fraction of each joint's velocity and
  // acceleration limits, leaving the rest for the tracking feedback.
  double limit_fraction = 0.95;
  double tracking_frequency = 20.0;  // rad/s, w above
  double lag_slow = 0.05;            // rad: the clock slows beyond this error
  double lag_stop = 0.2;             // rad: and stops at this one
  double hold_timeout = 1.0;         // s held below half rate: a stall
  double final_distance = 0.005;     // rad: ||q - q_end|| to hand back
  double final_speed = 0.05;         // rad/s: ||qd|| to hand back
  double settle_timeout = 2.0;       // s after the end: a stall
  // rad: how far the rounded corners may cut (TimedPath); the replanning
  // supervisor narrows it, corner by corner, until the corners are valid for
  // the planner. Deep corners are fast ones: on the MotionBenchMaker
  // problems 0.4 rad against 0.1 took the plan-mode median time to goal from
  // 1.91 to 1.85 s (docs/benchmarks.md).
  double max_deviation = 0.4;
  // rad, per interior waypoint of the path (TimedPath's corner_deviations):
  // the supervisor's choice for each corner; empty: max_deviation for all.
  std::vector<double> corner_deviations;
  // Plan from task.start at t = 0, as if the arm had stalled there, and
  // follow that path (the `plan` mode of `natmo bench mbm`: plan first, then
  // execute). Needs the task's `on stall replan`; counts as replan 1.
  bool plan_at_start = false;
};

// A copy of `task` whose goal terms (is_goal_term) are replaced by one
// quadratic joint goal at `target` with `stiffness`, appended last, and
// whose damping is `damping`; the other terms keep their order. `term_of`
// (if given) receives, for each term of the copy, its index in task.terms
// (-1 for the attractor). `guard` > 0 caps the obstacle terms' influence
// distance at that clearance (the planner's margin), and scales their eta by
// the square of the ratio, which keeps the barrier's shape.
ir::Task attractor_task(const ir::Task& task, const Eigen::VectorXd& target,
                        const Eigen::MatrixXd& stiffness,
                        const Eigen::MatrixXd& damping,
                        std::vector<int>* term_of = nullptr,
                        double guard = 0.0);

// Tracks one timed path with one moving-attractor Law (built in the
// constructor: the step loop does not allocate).
class PathFollower {
 public:
  enum class Step {
    kFollowing,  // on the path, or holding its end
    kArrived,    // at the end and at rest: hand back to the task's law
    kStalled,    // the clock held, or the end not reached in time
  };

  // `path` starts at the arm's configuration q0 (the first point); `plan`
  // is the 1-based replan index used in mode(); `period` the control period
  // (the reference is set for the next sample). Throws PathTimingError for a
  // path it cannot time. Keeps a reference to model.
  PathFollower(const ArmModel& model, const ir::Task& task,
               const std::vector<Eigen::VectorXd>& path, int plan,
               const PathFollowOptions& options, double t_start, double period,
               double guard = 0.0);

  // The moving attractor's law.
  Law& law() { return *law_; }
  // Law::cap_influence_at at the path's start and end.
  void cap_influence(double fraction);
  void set_scaled_saturation(bool scaled) {
    law_->set_scaled_saturation(scaled);
  }

  // One control sample at time t and the true state: advances the clock,
  // sets the reference for the next sample. Does not allocate.
  Step update(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& qd);

  const TimedPath& timing() const { return timing_; }
  double clock() const { return clock_; }  // s along the timed path
  const Eigen::VectorXd& reference() const { return state_.q; }
  const Eigen::VectorXd& end() const { return end_; }
  // Why update() returned kStalled, one sentence.
  const std::string& stall_reason() const { return stall_reason_; }
  // "plan k".
  std::string_view mode() const { return mode_; }
  // Index in the task's terms of each term of the attractor law (-1: the
  // attractor).
  const std::vector<int>& term_of() const { return term_of_; }

 private:
  const ArmModel& model_;
  PathFollowOptions options_;
  TimedPath timing_;
  PathState state_;
  ArmData data_;
  Eigen::VectorXd start_, end_, feedforward_, reference_velocity_,
      reference_acceleration_;
  std::unique_ptr<ir::Task> task_;  // the law refers to it
  std::unique_ptr<Law> law_;
  std::string mode_, stall_reason_;
  std::vector<int> term_of_;
  double period_ = 0.0;
  double last_t_ = 0.0, clock_ = 0.0, held_ = 0.0, ended_at_ = -1.0;
};

}  // namespace natmo
