// Replanning on stall (`on stall replan`), the planning half: a goal (the
// task's joint goal or a goal region from inverse kinematics), a collision
// checker with a margin raised towards the stall's clearance, and OMPL. The
// runtime's simulator calls it through the Replanner interface
// (runtime/replanner.hpp) and follows the path (runtime/path_following.hpp).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo/runtime/replanner.hpp"

namespace natmo {

// How the planner plans from a stall.
struct ReplanOptions {
  // How far [rad, per joint] plan_from_stall looks for a valid start when
  // the stalled configuration is not valid (0: not at all).
  double start_search_radius = 0.2;
  // The planner's clearance to scene objects; it is raised towards the
  // stall's clearance (see plan_from_stall). Touching is valid at 0.
  double margin = 0.003;  // m
  // The planner's effort with the raised margin: a raised margin that
  // closes a narrow passage is given up after this many collision checks
  // (about 20 ms on one core of the machine of docs/benchmarks.md), or
  // after raised_margin_time [s] (at most the task's `within`) on a machine
  // so slow or loaded that the time runs out first, and the rest of the
  // time goes to the plain margin. The count comes first so that which
  // margin a plan keeps does not depend on the load.
  long raised_margin_checks = 15000;
  double raised_margin_time = 0.25;
  // The raised margin: this fraction of the largest obstacle influence, at
  // most 80 % of the clearance where the plan starts (0: never raised).
  double raised_margin_fraction = 0.5;
  double resolution = 0.03;  // rad: motion check step
  // The planner's range as a fraction of the joint space's extent
  // (PlannerOptions::range_fraction; 0.52 rad for the Panda, against OMPL's
  // 2.6). Short edges make RRTConnect's trees feel their way through a
  // narrow entry such as the cage's instead of wasting long extensions that
  // collide, and give the simplifier (whose shortcut attempts per pass are
  // as many as the path's states) more places to cut: on the
  // MotionBenchMaker problems cage planning went from 124 to 24 ms (median)
  // and the paths became about 18 % faster to follow (docs/benchmarks.md).
  double range_fraction = 0.04;
  // > 0: waypoints are added on the planned segments so that consecutive
  // waypoints are at most this far apart [rad]. 0 (the default): the
  // simplified path as is; the runtime times and tracks the path itself, so
  // points on its straight segments change nothing.
  double waypoint_spacing = 0.0;
  IkOptions ik;
  // > 0: each replan's planner stops after this many state validity checks
  // instead of the task's `within` time (PlannerOptions::check_budget): a
  // result that does not depend on the machine's load. 0: the time.
  long check_budget = 0;
  // When set and true, planning stops at once (PlanStatus::kInterrupted).
  const std::atomic<bool>* interrupt = nullptr;
};

// `path` with points added on each segment (evenly) so that consecutive
// points are at most `spacing` apart; spacing <= 0 returns it unchanged.
std::vector<Eigen::VectorXd> densify_path(
    const std::vector<Eigen::VectorXd>& path, double spacing);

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

// The validity plan_from_stall plans with from q (see there): options.margin
// raised towards q's clearance, capped at 80% of `joint_goal`'s clearance
// when there is one (nullptr: a task-space goal); limits and self-collision
// checked.
CollisionCheckOptions planner_validity(const ArmModel& model,
                                       const ir::Task& task,
                                       const Eigen::VectorXd& q,
                                       const Eigen::VectorXd* joint_goal,
                                       const ReplanOptions& options);

// Replanner::check_segment of natmo::planning: the straight segment q ->
// q_goal at ceil(|q_goal - q| / options.resolution) + 1 evenly spaced
// configurations (both ends included), each checked by one CollisionChecker
// with planner_validity(model, task, q, &q_goal, options).
SegmentCheck check_straight_segment(const ArmModel& model, const ir::Task& task,
                                    const Eigen::VectorXd& q,
                                    const Eigen::VectorXd& q_goal,
                                    const ReplanOptions& options);

// Replanner::first_valid_each of natmo::planning: one CollisionChecker with
// the default validity and `margin` for every group.
std::vector<int> first_valid_each_set(
    const ArmModel& model, const ir::Task& task,
    const std::vector<Replanner::Candidates>& groups, double margin);

// The Replanner of natmo::planning: plan_from_stall with `options`, its
// path densified to options.waypoint_spacing.
std::shared_ptr<const Replanner> make_replanner(ReplanOptions options = {});

}  // namespace natmo
