// The planning half of replanning on stall, as the simulator sees it: given
// the configuration where the task's law stalled, a path to the goal. The
// simulator follows it (path_following.hpp); natmo::planning implements the
// interface with OMPL (planning/replan.hpp: make_replanner). The runtime
// itself never plans, so it does not depend on the planner.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo {

using ir::PlanStatus;

// The planning half of one replan from the stalled configuration q.
struct ReplanPlan {
  PlanStatus status = PlanStatus::kError;
  std::vector<Eigen::VectorXd> path;  // start ... goal (solved only)
  // s, wall clock: IK included, the wait for another thread's plan not
  double planning_time = 0.0;
  double ik_time = 0.0;        // s, wall clock
  double simplify_time = 0.0;  // s, wall clock, of planning_time
  int ik_solutions = 0;
  double length = 0.0;  // rad, joint space
  double margin = 0.0;  // m, the clearance the planner kept
  // > 0 when the raised margin closed the way and the path was planned with
  // the plain margin (at least 1 mm). The attractor law that follows a path
  // caps the obstacle terms' influence at the larger of this and `margin`
  // (see attractor_task), else they would push the arm out of the corridor
  // the path runs through.
  double guard = 0.0;
  // > 0 when the stalled configuration itself was not valid (an arm folded
  // onto itself, or inside the raised margin): the plan starts at a valid
  // configuration this far away [rad], found by seeded sampling around it,
  // and its path begins with the step to it. `start_contact` says what
  // made the stalled configuration invalid.
  double start_offset = 0.0;
  std::string start_contact;
  // The first path failed the finer check of its segments (plan_from_stall)
  // and the path is one planned at the finer step.
  bool fine_replan = false;
  std::string message;  // one sentence when not solved
};

// Whether the straight joint-space segment q -> q_goal is valid for the
// planner (`on stall replan ahead` asks it at t = 0).
struct SegmentCheck {
  bool valid = true;
  int checked = 0;  // configurations checked (both ends included)
  // Not valid: the first invalid configuration along the segment, at
  // `fraction` of the way (0: q itself, 1: q_goal), and what makes it
  // invalid ("link link2 touches object ball (-3.1 mm)").
  double fraction = 0.0;
  Eigen::VectorXd q_blocked;
  std::string contact;
  double margin = 0.0;  // m, the clearance to the objects required
};

class Replanner {
 public:
  virtual ~Replanner() = default;
  // A path from q (the stalled configuration; path.front() is q) to the
  // task's goal, as waypoints to follow, for `on stall replan` with
  // task.replan's planner, time and attempts. Reproducible for the same
  // seeds. Called from several simulators (threads) at once: it must not
  // change shared state.
  virtual ReplanPlan plan(const ArmModel& model, const ir::Task& task,
                          const Eigen::VectorXd& q, std::uint64_t ik_seed,
                          std::uint64_t planner_seed) const = 0;
  // The straight joint-space segment from q to q_goal under the validity
  // plan() would use from q (limits, self-collision, the scene objects at
  // the planner's margin), checked at configurations at most the planner's
  // motion resolution apart; the first invalid one when it is not valid.
  // No planning: one collision checker. Same thread rules as plan().
  virtual SegmentCheck check_segment(const ArmModel& model,
                                     const ir::Task& task,
                                     const Eigen::VectorXd& q,
                                     const Eigen::VectorXd& q_goal) const = 0;
  // For each group of candidates, the index of the first candidate whose
  // configurations (no interpolation between them) are all valid for the
  // planner with clearance `margin` to the objects; -1 when none is. For the
  // rounded corners of a timed path (TimedPath::corner_points), one group
  // per corner, its roundings deepest first.
  using Candidates = std::vector<std::vector<Eigen::VectorXd>>;
  virtual std::vector<int> first_valid_each(
      const ArmModel& model, const ir::Task& task,
      const std::vector<Candidates>& groups, double margin) const = 0;
};

}  // namespace natmo
