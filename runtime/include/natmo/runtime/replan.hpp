// Replanning on stall (`on stall replan`): the planning half (goal, collision
// checker, OMPL) and the execution half (a sequence of joint-space attractor
// laws, one per waypoint, switched in funnels). The Simulator drives both;
// they are public so that tests can exercise them without a stall.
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
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/runtime/arm_model.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/planning.hpp"
#include "natmo/runtime/simulation.hpp"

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

// The index of the task's joint goal term (quadratic on kJoints) when it
// selects every joint and is the task's only goal term, else -1.
int full_joint_goal_term(const ArmModel& model, const ir::Task& task);

// The configuration of the task's full joint goal (full_joint_goal_term),
// in joint order; empty when the task has none.
Eigen::VectorXd full_joint_goal(const ArmModel& model, const ir::Task& task);

// `path` with points added on each segment (evenly) so that consecutive
// points are at most `spacing` apart; spacing <= 0 returns it unchanged.
std::vector<Eigen::VectorXd> densify_path(
    const std::vector<Eigen::VectorXd>& path, double spacing);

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

// The planning half of one replan from the stalled configuration q.
struct ReplanPlan {
  PlanStatus status = PlanStatus::kError;
  std::vector<Eigen::VectorXd> path;  // start ... goal (solved only)
  double planning_time = 0.0;         // s, wall clock, IK included
  double ik_time = 0.0;               // s, wall clock
  double simplify_time = 0.0;         // s, wall clock, of planning_time
  int ik_solutions = 0;
  double length = 0.0;  // rad, joint space
  double margin = 0.0;  // m, the clearance the planner kept
  // > 0 when the raised margin closed the way and the path was planned with
  // the plain margin: the waypoint laws cap the obstacle terms' influence at
  // this clearance (see waypoint_task), else they would push the arm out of
  // the narrow corridor the path runs through.
  double guard = 0.0;
  // > 0 when the stalled configuration itself was not valid (an arm folded
  // onto itself, or inside the raised margin): the plan starts at a valid
  // configuration this far away [rad], found by seeded sampling around it,
  // and its path begins with the step to it. `start_contact` says what
  // made the stalled configuration invalid.
  double start_offset = 0.0;
  std::string start_contact;
  std::string message;  // one sentence when not solved
};

// Goal: the task's full joint goal if it has one, else a goal region from
// solve_goal_region (IK seeded with ik_seed, hint q). Validity: a
// CollisionChecker over the task's objects with a margin of options.margin,
// raised towards the clearance the arm had when it stalled (at most 80% of
// it, at most half the task's largest avoid influence distance): the path then
// keeps the arm at least as far from the objects as the stall did, where
// the obstacle terms push less than the attractors pull. Planner:
// settings.planner for settings.time s, OMPL seeded with planner_seed.
// A stalled configuration that is not valid is left by a short step: the
// nearest valid configuration among samples at growing radii (up to
// ReplanOptions::start_search_radius), seeded with planner_seed; none found
// is kStartInCollision.
ReplanPlan plan_from_stall(const ArmModel& model, const ir::Task& task,
                           const Eigen::VectorXd& q,
                           const ir::ReplanSettings& settings,
                           const ReplanOptions& options, std::uint64_t ik_seed,
                           std::uint64_t planner_seed);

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
                   const ReplanOptions& options, double t_start,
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
  const ReplanOptions& options_;
  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<std::unique_ptr<ir::Task>> tasks_;  // the laws refer to them
  std::vector<std::unique_ptr<Law>> laws_;
  std::vector<std::string> modes_;
  std::vector<int> term_of_;
  int current_ = 0;
  double since_ = 0.0;
};

}  // namespace natmo
