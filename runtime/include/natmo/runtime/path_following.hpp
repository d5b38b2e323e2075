// Following a replanned path (`on stall replan`): the execution half of
// replanning, a sequence of joint-space attractor laws, one per waypoint,
// switched in funnels. The planning half is the Replanner (replanner.hpp,
// implemented by natmo::planning). The Simulator drives both; they are
// public so that tests can exercise them without a stall.
//
// Sequential composition of feedback laws (Burridge, Rizzi, Koditschek 1999):
// each waypoint q_k is the minimum of its own potential, the task's terms
// with its goals replaced by 1/2 (q - q_k)^T K (q - q_k); the obstacle,
// limit and expression terms and the task's damping stay. Each law is
// stable on its own, and the arm enters the next law's basin when it is in
// the funnel of the current one: ||q - q_k|| < funnel_distance and
// ||qd|| < funnel_speed. After the last waypoint the task's own law takes
// over again.
//
// The waypoint stiffness K, diagonal and independent of the task's own goal
// stiffness (a task may use a soft goal to move slowly in clutter, and its
// waypoints must still be reached): K_jj = M_jj(q) w_j^2, with w_j =
// D_jj / (2 M_jj) the frequency at which the task's damping D makes joint j
// critically damped, clamped to [kMinFrequency, kMaxFrequency]. Critical
// damping means the arm does not overshoot a waypoint (the planner checked
// the straight segments, not an overshoot past their ends); the clamp keeps
// each stretch between about 0.15 s and 1.5 s and the explicit integrator's
// w dt small.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/runtime/law.hpp"

namespace natmo {

// A waypoint law that came to rest (||qd|| below kRestSpeed, at least
// kRestTime after it took over) within kRestDistance of its waypoint also
// counts as arrived: near an obstacle the obstacle terms hold the arm a
// little off the waypoint, and the waypoint's only role is to lead the arm
// past the obstacle.
inline constexpr double kRestSpeed = 0.02;     // rad/s
inline constexpr double kRestDistance = 0.25;  // rad
inline constexpr double kRestTime = 0.5;       // s

// Frequency clamp of the default waypoint stiffness [rad/s].
inline constexpr double kMinWaypointFrequency = 3.0;
inline constexpr double kMaxWaypointFrequency = 20.0;

// How a replanned path is executed: one joint-space attractor per waypoint
// (stiffness from waypoint_stiffness), switched to the next when the arm is
// inside the waypoint's funnel; the task's own law takes over after the last
// waypoint.
struct PathFollowOptions {
  // Intermediate waypoints switch early (about one waypoint spacing ahead),
  // so that the arm flows along the path instead of stopping at each one.
  double funnel_distance = 0.2;   // rad: ||q - q_k|| to switch
  double funnel_speed = 3.0;      // rad/s: ||qd|| to switch
  double final_distance = 0.02;   // rad: at the last waypoint
  double waypoint_timeout = 5.0;  // s at one waypoint counts as a stall
  // Plan from task.start at t = 0, as if the arm had stalled there, and
  // follow that path (the `plan` mode of `natmo bench mbm`: plan first, then
  // execute). Needs the task's `on stall replan`; counts as replan 1.
  bool plan_at_start = false;
};

// The attractor stiffness (dof x dof) of the waypoint laws, see above.
Eigen::MatrixXd waypoint_stiffness(const ArmModel& model, const ir::Task& task,
                                   const Eigen::VectorXd& q);

// A copy of `task` whose goal terms (is_goal_term) are replaced by one
// quadratic joint goal at `waypoint` with `stiffness`, appended last; the
// other terms keep their order. `term_of` (if given) receives, for each term
// of the copy, its index in task.terms (-1 for the waypoint goal).
// `guard` > 0 caps the obstacle terms' influence distance at that clearance
// (the planner's margin): the planned path keeps at least that clearance, so
// the obstacle terms then guard against leaving the planned corridor instead
// of pushing the arm off the path the planner validated.
ir::Task waypoint_task(const ir::Task& task, const Eigen::VectorXd& waypoint,
                       const Eigen::MatrixXd& stiffness,
                       std::vector<int>* term_of = nullptr, double guard = 0.0);

// Executes waypoints with one Law each (all built in the constructor: the
// step loop does not allocate).
class WaypointFollower {
 public:
  enum class Step {
    kFollowing,  // still on the current waypoint
    kSwitched,   // entered the funnel: now on the next waypoint
    kArrived,    // inside the last waypoint's funnel: hand back to the task
    kTimedOut,   // the current waypoint not reached within waypoint_timeout
  };

  // `waypoints` excludes the start; `plan` is the 1-based replan index used
  // in mode(). Keeps references to model and options.
  WaypointFollower(const ArmModel& model, const ir::Task& task,
                   const std::vector<Eigen::VectorXd>& waypoints,
                   const Eigen::MatrixXd& stiffness, int plan,
                   const PathFollowOptions& options, double t_start,
                   double guard = 0.0);

  // The law driving the arm now (the current waypoint's).
  Law& law() { return *laws_[current_]; }
  // Law::cap_influence_at for each waypoint's law, at both ends of its
  // segment: waypoint k and the one before it (`start` for the first).
  void cap_influence(const Eigen::VectorXd& start, double fraction);
  // Law::set_scaled_saturation for each waypoint's law.
  void set_scaled_saturation(bool scaled) {
    for (auto& law : laws_) law->set_scaled_saturation(scaled);
  }
  int current() const { return current_; }  // 0-based waypoint index
  int size() const { return static_cast<int>(laws_.size()); }
  const Eigen::VectorXd& waypoint(int k) const { return waypoints_[k]; }
  // "plan k waypoint j" (both 1-based).
  std::string_view mode() const { return modes_[current_]; }
  // Index in the task's terms of each term of the waypoint laws (-1: the
  // waypoint attractor).
  const std::vector<int>& term_of() const { return term_of_; }

  // One control sample at time t and the true state. Does not allocate.
  Step update(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& qd);
  // When the current waypoint became the target.
  double since() const { return since_; }

 private:
  const PathFollowOptions& options_;
  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<std::unique_ptr<ir::Task>> tasks_;  // the laws refer to them
  std::vector<std::unique_ptr<Law>> laws_;
  std::vector<std::string> modes_;
  std::vector<int> term_of_;
  int current_ = 0;
  double since_ = 0.0;
};

}  // namespace natmo
