// Replanning on stall: planning from the stalled state and following the
// plan with waypoint attractors (see replan.hpp).
#include "natmo/planning/replan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

std::vector<Eigen::VectorXd> densify_path(
    const std::vector<Eigen::VectorXd>& path, double spacing) {
  if (!(spacing > 0.0) || path.size() < 2) return path;
  std::vector<Eigen::VectorXd> out;
  out.push_back(path.front());
  for (size_t k = 1; k < path.size(); ++k) {
    const Eigen::VectorXd& a = path[k - 1];
    const Eigen::VectorXd& b = path[k];
    const int pieces =
        std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    for (int i = 1; i < pieces; ++i) {
      const double s = static_cast<double>(i) / pieces;
      out.push_back(a + s * (b - a));
    }
    out.push_back(b);
  }
  return out;
}

CollisionCheckOptions planner_validity(const ArmModel& model,
                                       const ir::Task& task,
                                       const Eigen::VectorXd& q,
                                       const Eigen::VectorXd* joint_goal,
                                       const ReplanOptions& options) {
  CollisionCheckOptions check;
  check.margin = options.margin;
  double influence = 0.0;
  for (const ir::Term& term : task.terms) {
    if (term.potential.kind == ir::PotentialKind::kFiras)
      influence = std::max(influence, term.potential.rho0);
  }
  if (influence > check.margin && !task.objects.empty()) {
    CollisionChecker probe(model, task.objects, check);
    const double clearance = probe.min_object_clearance(q);
    if (std::isfinite(clearance)) {
      check.margin = std::max(
          check.margin, std::min(options.raised_margin_fraction * influence,
                                 0.8 * clearance));
    }
  }
  // A joint goal closer to the objects than the raised margin must still be
  // a valid goal: the margin is capped at 80% of the goal's own clearance.
  if (joint_goal && check.margin > 0.0 && !task.objects.empty()) {
    CollisionCheckOptions bare = check;
    bare.margin = 0.0;
    CollisionChecker probe(model, task.objects, bare);
    const double clearance = probe.min_object_clearance(*joint_goal);
    if (std::isfinite(clearance) && clearance > 0.0) {
      check.margin = std::min(check.margin, 0.8 * clearance);
    }
  }
  return check;
}

namespace {

// The first of `points` that `checker` finds invalid; fraction: its index
// over the last index (0 for a single point).
SegmentCheck first_invalid(CollisionChecker& checker,
                           const std::vector<Eigen::VectorXd>& points) {
  SegmentCheck out;
  for (std::size_t k = 0; k < points.size(); ++k) {
    ++out.checked;
    if (checker.valid(points[k])) continue;
    out.valid = false;
    out.fraction =
        points.size() > 1
            ? static_cast<double>(k) / static_cast<double>(points.size() - 1)
            : 0.0;
    out.q_blocked = points[k];
    out.contact = checker.describe(checker.first_contact(points[k]));
    break;
  }
  return out;
}

// Whether every configuration on the segments of `path`, at most `step`
// apart, is valid for `checker` (the waypoints themselves are not checked
// again).
bool segments_valid(CollisionChecker& checker,
                    const std::vector<Eigen::VectorXd>& path, double step) {
  for (std::size_t k = 1; k < path.size(); ++k) {
    const Eigen::VectorXd& a = path[k - 1];
    const Eigen::VectorXd& b = path[k];
    const int pieces =
        std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int i = 1; i < pieces; ++i) {
      if (!checker.valid(a + (static_cast<double>(i) / pieces) * (b - a)))
        return false;
    }
  }
  return true;
}

}  // namespace

SegmentCheck check_straight_segment(const ArmModel& model, const ir::Task& task,
                                    const Eigen::VectorXd& q,
                                    const Eigen::VectorXd& q_goal,
                                    const ReplanOptions& options) {
  const CollisionCheckOptions check =
      planner_validity(model, task, q, &q_goal, options);
  CollisionChecker checker(model, task.objects, check);
  const double length = (q_goal - q).norm();
  const int pieces = std::max(
      1,
      static_cast<int>(std::ceil(length / std::max(options.resolution, 1e-9))));
  std::vector<Eigen::VectorXd> points;
  points.reserve(pieces + 1);
  for (int k = 0; k <= pieces; ++k) {
    points.push_back(q + (static_cast<double>(k) / pieces) * (q_goal - q));
  }
  SegmentCheck out = first_invalid(checker, points);
  out.margin = check.margin;
  return out;
}

std::vector<int> first_valid_each_set(
    const ArmModel& model, const ir::Task& task,
    const std::vector<Replanner::Candidates>& groups, double margin) {
  CollisionCheckOptions check;
  check.margin = margin;
  CollisionChecker checker(model, task.objects, check);
  std::vector<int> first(groups.size(), -1);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (std::size_t c = 0; c < groups[g].size(); ++c) {
      const std::vector<Eigen::VectorXd>& points = groups[g][c];
      if (std::all_of(
              points.begin(), points.end(),
              [&](const Eigen::VectorXd& q) { return checker.valid(q); })) {
        first[g] = static_cast<int>(c);
        break;
      }
    }
  }
  return first;
}

ReplanPlan plan_from_stall(const ArmModel& model, const ir::Task& task,
                           const Eigen::VectorXd& q,
                           const ir::ReplanSettings& settings,
                           const ReplanOptions& options, std::uint64_t ik_seed,
                           std::uint64_t planner_seed) {
  const auto start = std::chrono::steady_clock::now();
  ReplanPlan plan;
  std::vector<Eigen::VectorXd> goals;
  const int joint_goal = full_joint_goal_term(model, task);
  if (joint_goal >= 0) {
    const ir::Term& term = task.terms[joint_goal];
    Eigen::VectorXd goal = q;
    for (size_t a = 0; a < term.map.joints.size(); ++a) {
      goal[term.map.joints[a]] = term.potential.target[a];
    }
    goals.push_back(goal);
  }
  CollisionCheckOptions check = planner_validity(
      model, task, q, goals.empty() ? nullptr : &goals.front(), options);
  plan.margin = check.margin;
  auto checker = std::make_unique<CollisionChecker>(model, task.objects, check);

  // A stalled state that is not valid cannot be planned from: step to the
  // nearest valid configuration sampled around it (the arm is already
  // there, so the step only has to be short), else say why.
  Eigen::VectorXd from = q;
  const Contact contact = checker->first_contact(q);
  if (contact.kind != Contact::Kind::kNone) {
    plan.start_contact = contact.describe(model, &task.objects);
    std::mt19937_64 rng(planner_seed * 6364136223846793005ull + 1442695ull);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const double radius_max = options.start_search_radius;
    Eigen::VectorXd candidate = q;
    bool found = false;
    // Radii 0.01, 0.02, 0.04, ... rad, the last one radius_max itself.
    for (double radius = std::min(0.01, radius_max); radius > 0.0 && !found;
         radius = radius >= radius_max ? 0.0
                                       : std::min(2.0 * radius, radius_max)) {
      double best = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 64; ++k) {
        for (int j = 0; j < q.size(); ++j) {
          const Joint& joint = model.joints[j];
          candidate[j] =
              std::clamp(q[j] + radius * unit(rng), joint.lower, joint.upper);
        }
        const double step = (candidate - q).norm();
        if (step < best && checker->valid(candidate)) {
          best = step;
          from = candidate;
          found = true;
        }
      }
    }
    if (!found) {
      plan.status = PlanStatus::kStartInCollision;
      plan.message = fmt::format(
          "cannot plan from the stalled configuration: {} (planner margin {} m), and no valid configuration within {} rad of it",
          plan.start_contact, check.margin, radius_max);
      plan.planning_time = seconds_since(start);
      return plan;
    }
    plan.start_offset = (from - q).norm();
  }

  if (joint_goal < 0) {
    const auto ik_start = std::chrono::steady_clock::now();
    IkOptions ik = options.ik;
    ik.seed = ik_seed;
    IkResult region = solve_goal_region(model, task, *checker, q, ik);
    // A goal region inside the raised margin: retry with the plain margin.
    if (region.solutions.empty() && check.margin > options.margin) {
      check.margin = options.margin;
      plan.margin = check.margin;
      checker = std::make_unique<CollisionChecker>(model, task.objects, check);
      region = solve_goal_region(model, task, *checker, q, ik);
    }
    plan.ik_time = seconds_since(ik_start);
    plan.ik_solutions = static_cast<int>(region.solutions.size());
    if (region.solutions.empty()) {
      plan.status = PlanStatus::kNoIkSolution;
      plan.message =
          region.message.empty()
              ? fmt::format(
                    "inverse kinematics found no valid configuration that meets the goals ({} seeds, {} reached the target but were invalid)",
                    region.attempts, region.converged)
              : region.message;
      plan.planning_time = seconds_since(start);
      return plan;
    }
    goals = std::move(region.solutions);
  }

  PlannerOptions planner;
  planner.planner = std::string(to_string(settings.planner));
  planner.time = settings.time;
  planner.seed = planner_seed;
  planner.resolution = options.resolution;
  planner.interrupt = options.interrupt;
  planner.check_budget = options.check_budget;
  planner.range_fraction = options.range_fraction;
  const bool raised = check.margin > options.margin;
  if (raised) {
    planner.time = std::min(settings.time, options.raised_margin_time);
    planner.max_checks = options.raised_margin_checks;
    // The raised margin's share of a budget is its share of the time.
    if (options.check_budget > 0) {
      planner.check_budget =
          std::max(1L, static_cast<long>(options.check_budget * planner.time /
                                         std::max(settings.time, 1e-9)));
    }
  }
  // Plans wait for one another (plan_joint_path makes one at a time); the
  // wait is not planning time.
  double waited = 0.0;
  auto elapsed = [&] { return seconds_since(start) - waited; };
  auto solve = [&] {
    PlanResult solved = plan_joint_path(model, *checker, from, goals, planner);
    waited += solved.wait_time;
    return solved;
  };
  PlanResult result = solve();
  // The raised margin can close a narrow passage: plan once more with the
  // plain margin, for the rest of the time, before reporting a time-out.
  if (result.status == PlanStatus::kTimeout && raised) {
    planner.time = std::max(settings.time - elapsed(), 1e-3);
    planner.max_checks = 0;
    if (options.check_budget > 0) {
      planner.check_budget =
          std::max(1L, options.check_budget - planner.check_budget);
    }
    check.margin = options.margin;
    plan.margin = check.margin;
    plan.guard = std::max(check.margin, 1e-3);
    checker = std::make_unique<CollisionChecker>(model, task.objects, check);
    result = solve();
  }
  // The planner checks its motions at `resolution` steps at the margin, and
  // a thin edge between two checks (a table top's, at a finger swept at 0.03
  // rad a step) is then hit at speed. The path is checked again at a third
  // of the step, for half the margin; one that fails is planned again at
  // that step, with the same seed.
  if (result.status == PlanStatus::kSolved) {
    constexpr double kRecheckStep = 1.0 / 3.0;  // of the resolution
    CollisionCheckOptions recheck = check;
    recheck.margin = 0.5 * check.margin;
    CollisionChecker fine(model, task.objects, recheck);
    const double step = kRecheckStep * options.resolution;
    if (!segments_valid(fine, result.path, step)) {
      planner.resolution = step;
      planner.time = std::max(settings.time - elapsed(), 1e-3);
      result = solve();
      plan.fine_replan = true;
    }
  }
  plan.status = result.status;
  plan.message = result.message;
  plan.simplify_time = result.simplify_time;
  if (result.status == PlanStatus::kSolved) {
    plan.path = std::move(result.path);
    if (plan.start_offset > 0.0) plan.path.insert(plan.path.begin(), q);
    plan.length = path_length(plan.path);
  } else if (plan.message.empty()) {
    plan.message =
        fmt::format("the planner {} ended with {}", to_string(settings.planner),
                    to_string(result.status));
  }
  plan.planning_time = elapsed();
  return plan;
}

namespace {

class StallReplanner final : public Replanner {
 public:
  explicit StallReplanner(ReplanOptions options) : options_(options) {}
  ReplanPlan plan(const ArmModel& model, const ir::Task& task,
                  const Eigen::VectorXd& q, std::uint64_t ik_seed,
                  std::uint64_t planner_seed) const override {
    ReplanPlan plan = plan_from_stall(model, task, q, task.replan, options_,
                                      ik_seed, planner_seed);
    if (plan.status == PlanStatus::kSolved)
      plan.path = densify_path(plan.path, options_.waypoint_spacing);
    return plan;
  }
  SegmentCheck check_segment(const ArmModel& model, const ir::Task& task,
                             const Eigen::VectorXd& q,
                             const Eigen::VectorXd& q_goal) const override {
    return check_straight_segment(model, task, q, q_goal, options_);
  }
  std::vector<int> first_valid_each(const ArmModel& model, const ir::Task& task,
                                    const std::vector<Candidates>& groups,
                                    double margin) const override {
    return first_valid_each_set(model, task, groups, margin);
  }

 private:
  ReplanOptions options_;
};

}  // namespace

std::shared_ptr<const Replanner> make_replanner(ReplanOptions options) {
  if (!(options.resolution > 0.0) || !(options.margin >= 0.0) ||
      !(options.start_search_radius >= 0.0) ||
      !(options.waypoint_spacing >= 0.0) ||
      !(options.raised_margin_time > 0.0) ||
      !(options.raised_margin_checks > 0) || !(options.range_fraction >= 0.0)) {
    throw SimulationError(
        "replan options: the resolution and the raised margin's time and checks must be positive, the margin, start search radius, waypoint spacing and range fraction >= 0");
  }
  return std::make_shared<const StallReplanner>(options);
}

}  // namespace natmo
