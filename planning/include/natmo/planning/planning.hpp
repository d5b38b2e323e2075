// The stall fallback's planning side: collision checking of whole arm
// configurations, joint-space planning with OMPL (behind one adapter,
// planning/src/ompl_adapter.cpp: no OMPL header leaves it), and goal regions
// for task-space goals from our own inverse kinematics.
//
//   CollisionChecker checker(model, objects, {.margin = 0.01});
//   PlannerOptions options;            // rrtconnect, 1 s, seed 1
//   PlanResult plan = plan_joint_path(model, checker, q_start, {q_goal},
//                                     options);
//   if (plan.status == PlanStatus::kSolved) ... plan.path ...
//
// Validity of a configuration: inside the joint position limits, no robot
// collision primitive (on a moving body) closer than `margin` to any scene
// object, and, with self_collision, no two primitives of bodies whose pair is
// not in ArmModel::allowed_collisions closer than zero (touching counts).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/broad_phase.hpp"
#include "natmo/model/geometry.hpp"

namespace natmo {

struct CollisionCheckOptions {
  double margin = 0.0;  // m: required clearance to scene objects
  bool self_collision = true;
  bool check_limits = true;
};

// Why a configuration is invalid (for messages: "link panda_link5 touches
// object shelf_board (-3.1 mm)").
struct Contact {
  enum class Kind { kNone, kLimit, kObject, kSelf };
  Kind kind = Kind::kNone;
  int joint = -1;       // kLimit
  int collision = -1;   // ArmModel::collisions index (kObject, kSelf)
  int other = -1;       // kObject: objects index; kSelf: collisions index
  double distance = 0;  // signed clearance [m] (kObject, kSelf)
  std::string describe(const ArmModel& model,
                       const std::vector<ir::SceneObject>* objects) const;
};

// Checks configurations of one model against fixed objects. Not thread-safe
// (owns a workspace); make one per thread. Does not allocate in valid().
class CollisionChecker {
 public:
  CollisionChecker(const ArmModel& model, std::vector<Solid> objects,
                   CollisionCheckOptions options = {});
  // From the IR's scene objects (natmo::scene_solid).
  CollisionChecker(const ArmModel& model,
                   const std::vector<ir::SceneObject>& objects,
                   CollisionCheckOptions options = {});

  // Fast test with bounding-sphere culling.
  bool valid(const Eigen::Ref<const Eigen::VectorXd>& q);
  // The first reason q is invalid (kind kNone when valid), same rules.
  Contact first_contact(const Eigen::Ref<const Eigen::VectorXd>& q);
  // Brute force, no culling: the smallest signed clearance over every
  // checked (primitive, object) pair and, with self_collision, every
  // non-allowed primitive pair (+inf when there is none). The reference
  // valid() is tested against: valid(q) == within limits &&
  // min_object_clearance(q) >= margin && min_self_clearance(q) >= 0.
  double min_object_clearance(const Eigen::Ref<const Eigen::VectorXd>& q);
  double min_self_clearance(const Eigen::Ref<const Eigen::VectorXd>& q);

  // contact.describe() with the object names of the IR constructor.
  std::string describe(const Contact& contact) const;

  const ArmModel& model() const { return model_; }
  const CollisionCheckOptions& options() const { return options_; }
  long checks() const { return checks_; }  // valid() calls so far

 private:
  void place(const Eigen::Ref<const Eigen::VectorXd>& q);
  // Culling data: a primitive's bounding sphere (centre in its body frame),
  // the primitives of one link (on a moving body or the base, -1) with the
  // sphere that bounds them all, and the primitive pairs of two such groups.
  struct Primitive {
    int collision = -1;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double bound = 0.0;
  };
  struct BodyGroup {
    int body = -1;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  // in the body frame
    double bound = 0.0;
    int begin = 0, end = 0;  // range in primitives_
  };
  struct GroupPair {
    int a = 0, b = 0;        // groups_ indices
    int begin = 0, end = 0;  // range in self_pairs_
  };
  const ArmModel& model_;
  std::vector<Solid> objects_;
  CollisionCheckOptions options_;
  ArmData data_;
  std::vector<Solid> placed_;  // collision primitives at the current q
  std::vector<std::pair<int, int>> self_pairs_;  // collision index pairs
  std::vector<Primitive> primitives_;            // grouped by body
  std::vector<BodyGroup> groups_;
  std::vector<GroupPair> group_pairs_;
  std::vector<Eigen::Vector3d> group_center_;  // world, at the current q
  // The moving primitives against the objects, clustered per link.
  BroadPhase object_phase_;
  std::vector<double> primitive_bound_;    // per collision index
  std::vector<std::string> object_names_;  // IR constructor only
  long checks_ = 0;
};

// ---- Planning ----

// As OMPL's PlannerStatus, plus our own outcomes around it (the list is
// natmo/ir/enums/plan_status.def).
using ir::PlanStatus;

// PlannerOptions::planner names one of OMPL's geometric planners natmo
// offers, by the word of the language's ir::Planner
// (natmo/ir/enums/planner.def: parse_enum<ir::Planner>, enum_names<...>).
struct PlannerOptions {
  std::string planner = "rrtconnect";
  double time = 1.0;         // s, solve time limit
  std::uint64_t seed = 1;    // OMPL's RNG (set before each solve)
  double resolution = 0.01;  // rad: motion validity step
  // The longest edge a tree planner adds in one step (OMPL's "range"
  // parameter, for the planners that have one), as a fraction of the joint
  // space's extent (the diagonal of its bounds); 0 keeps OMPL's default,
  // 0.2 (2.6 rad for the Panda).
  double range_fraction = 0.0;
  // > 0: the solve also ends (a time-out) after this many validity checks,
  // a limit that, unlike `time`, does not depend on the machine's load.
  long max_checks = 0;
  bool simplify = true;              // OMPL's path simplifier
  double simplify_time = 0.2;        // s, at most
  double optimizing_time_share = 1;  // optimizing planners use all of `time`
  // > 0: the solve ends after this many state validity checks instead of
  // after `time`: the same work, so the same result for the same seed, on a
  // loaded machine too (tests and the conformance suite); `time` then only
  // names the budget in messages. The lazy planners (lazyprm, lazyprmstar)
  // check few states while their roadmap grows, so for them each sample
  // drawn counts against the budget too.
  long check_budget = 0;
  // When set and true, the solve ends at once as PlanStatus::kInterrupted.
  const std::atomic<bool>* interrupt = nullptr;
};

struct PlanResult {
  PlanStatus status = PlanStatus::kError;
  std::vector<Eigen::VectorXd> path;  // start ... goal (solved only)
  int goal_index = -1;                // which of the goals was reached
  double planning_time = 0.0;         // s, wall clock, solve only
  // s, wall clock: waiting for a plan on another thread to finish (plans
  // are made one at a time, for reproducible seeds; see ompl_adapter.cpp).
  double wait_time = 0.0;
  double simplify_time = 0.0;  // s
  long checks = 0;             // validity checks of the solve
  double length = 0.0;         // joint-space length (sum of ||dq||)
  std::string planner;
  std::string message;  // one sentence for users when not solved
};

// Plans from `start` to any of `goals` (a goal region of configurations).
// Limits from the model; validity from `checker`. Never throws for a
// planning failure (the status says it).
PlanResult plan_joint_path(const ArmModel& model, CollisionChecker& checker,
                           const Eigen::VectorXd& start,
                           const std::vector<Eigen::VectorXd>& goals,
                           const PlannerOptions& options);

// Joint-space length of a path: sum of ||q_{k+1} - q_k||.
double path_length(const std::vector<Eigen::VectorXd>& path);

// Runs `work` on a thread of its own with a stack of `stack_bytes` (reserved,
// committed only as it is used) and waits for it; an exception `work` throws
// is rethrown here. plan_joint_path solves on such a thread: OMPL's
// LBKPIECE1 frees an invalid motion's subtree by recursion, one frame per
// motion of a chain, tens of thousands deep after a second of planning in 7
// dimensions, which overflows the 8 MiB of a main thread.
inline constexpr std::size_t kPlannerStackBytes = std::size_t{512} << 20;
void run_with_stack(std::size_t stack_bytes, const std::function<void()>& work);

// ---- Goal regions from inverse kinematics ----

struct IkOptions {
  int seeds = 64;          // random starting configurations (plus the hint)
  int max_solutions = 8;   // stop after this many distinct valid solutions
  std::uint64_t seed = 1;  // std::mt19937_64
  int max_iterations = 300;
  double damping = 1e-2;             // damped least squares lambda
  double position_tolerance = 1e-3;  // m
  double angle_tolerance = 1e-2;     // rad
  double distinct = 1e-2;            // rad: solutions closer are the same
};

struct IkResult {
  std::vector<Eigen::VectorXd> solutions;  // valid (checker) and in limits
  int attempts = 0;                        // seeds tried
  int converged = 0;    // seeds that reached the target (valid or not)
  std::string message;  // why there is none, when empty
};

// Configurations that meet every goal term of `task` (joint goals, point
// goals, orientation goals, each within its tolerance) and pass `checker`.
// The first seed is `hint` (e.g. the stalled configuration).
IkResult solve_goal_region(const ArmModel& model, const ir::Task& task,
                           CollisionChecker& checker,
                           const Eigen::VectorXd& hint,
                           const IkOptions& options = {});

}  // namespace natmo
