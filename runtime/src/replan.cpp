// Replanning on stall: planning from the stalled state and following the
// plan with waypoint attractors (see replan.hpp).
#include "natmo/runtime/replan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "natmo/runtime/arm_data.hpp"
#include "natmo/runtime/dynamics.hpp"
#include "natmo/runtime/stall.hpp"

namespace natmo {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

int full_joint_goal_term(const ArmModel& model, const ir::Task& task) {
  int found = -1;
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    const ir::Term& term = task.terms[t];
    if (!is_goal_term(term)) continue;
    if (found >= 0 || term.map.kind != ir::MapKind::kJoints) return -1;
    found = t;
  }
  if (found < 0) return -1;
  std::vector<int> joints = task.terms[found].map.joints;
  std::sort(joints.begin(), joints.end());
  const int n = model.dof();
  if (static_cast<int>(joints.size()) != n) return -1;
  for (int j = 0; j < n; ++j) {
    if (joints[j] != j) return -1;
  }
  return found;
}

Eigen::VectorXd full_joint_goal(const ArmModel& model, const ir::Task& task) {
  const int term = full_joint_goal_term(model, task);
  if (term < 0) return {};
  const ir::Term& goal = task.terms[term];
  Eigen::VectorXd q(model.dof());
  for (size_t a = 0; a < goal.map.joints.size(); ++a) {
    q[goal.map.joints[a]] = goal.potential.target[a];
  }
  return q;
}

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

Eigen::MatrixXd waypoint_stiffness(const ArmModel& model, const ir::Task& task,
                                   const Eigen::VectorXd& q) {
  const int n = model.dof();
  ArmData data(model);
  const Eigen::MatrixXd& mass = mass_matrix(model, data, q);
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) {
    const double m = mass(j, j);
    const double d = task.damping.size() == 0 ? 0.0 : task.damping(j, j);
    const double critical = d > 0.0 ? d / (2.0 * m) : kMinWaypointFrequency;
    const double w =
        std::clamp(critical, kMinWaypointFrequency, kMaxWaypointFrequency);
    k(j, j) = m * w * w;
  }
  return k;
}

ir::Task waypoint_task(const ir::Task& task, const Eigen::VectorXd& waypoint,
                       const Eigen::MatrixXd& stiffness,
                       std::vector<int>* term_of, double guard) {
  ir::Task copy = task;
  copy.terms.clear();
  if (term_of) term_of->clear();
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    if (is_goal_term(task.terms[t])) continue;
    copy.terms.push_back(task.terms[t]);
    ir::Potential& potential = copy.terms.back().potential;
    if (guard > 0.0 && potential.kind == ir::PotentialKind::kFiras &&
        potential.rho0 > guard) {
      potential.rho0 = guard;
    }
    if (term_of) term_of->push_back(t);
  }
  ir::Term goal;
  goal.name = "waypoint";
  goal.statement = "replan";
  goal.map.kind = ir::MapKind::kJoints;
  for (int j = 0; j < waypoint.size(); ++j) goal.map.joints.push_back(j);
  goal.potential.kind = ir::PotentialKind::kQuadratic;
  goal.potential.target = waypoint;
  goal.potential.stiffness = stiffness;
  goal.loc = task.replan.loc;
  copy.terms.push_back(std::move(goal));
  if (term_of) term_of->push_back(-1);
  return copy;
}

ReplanPlan plan_from_stall(const ArmModel& model, const ir::Task& task,
                           const Eigen::VectorXd& q,
                           const ir::ReplanSettings& settings,
                           const ReplanOptions& options, std::uint64_t ik_seed,
                           std::uint64_t planner_seed) {
  const auto start = std::chrono::steady_clock::now();
  ReplanPlan plan;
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
      check.margin =
          std::max(check.margin, std::min(0.5 * influence, 0.8 * clearance));
    }
  }
  // A joint goal closer to the objects than the raised margin must still be
  // a valid goal: the margin is capped at 80% of the goal's own clearance.
  std::vector<Eigen::VectorXd> goals;
  const int joint_goal = full_joint_goal_term(model, task);
  if (joint_goal >= 0) {
    const ir::Term& term = task.terms[joint_goal];
    Eigen::VectorXd goal = q;
    for (size_t a = 0; a < term.map.joints.size(); ++a) {
      goal[term.map.joints[a]] = term.potential.target[a];
    }
    goals.push_back(goal);
    if (check.margin > 0.0 && !task.objects.empty()) {
      CollisionCheckOptions bare = check;
      bare.margin = 0.0;
      CollisionChecker probe(model, task.objects, bare);
      const double clearance = probe.min_object_clearance(goal);
      if (std::isfinite(clearance) && clearance > 0.0) {
        check.margin = std::min(check.margin, 0.8 * clearance);
      }
    }
  }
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
          "cannot plan from the stalled configuration: {} (planner margin {} "
          "m), and no valid configuration within {} rad of it",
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
                    "inverse kinematics found no valid configuration "
                    "that meets the goals ({} seeds, {} reached the "
                    "target but were invalid)",
                    region.attempts, region.converged)
              : region.message;
      plan.planning_time = seconds_since(start);
      return plan;
    }
    goals = std::move(region.solutions);
  }

  PlannerOptions planner;
  planner.planner = settings.planner;
  planner.time = settings.time;
  planner.seed = planner_seed;
  planner.resolution = options.resolution;
  PlanResult result = plan_joint_path(model, *checker, from, goals, planner);
  // The raised margin can close a narrow passage: plan once more with the
  // plain margin before reporting a time-out.
  if (result.status == PlanStatus::kTimeout && check.margin > options.margin) {
    check.margin = options.margin;
    plan.margin = check.margin;
    plan.guard = std::max(check.margin, 1e-3);
    checker = std::make_unique<CollisionChecker>(model, task.objects, check);
    result = plan_joint_path(model, *checker, from, goals, planner);
  }
  plan.status = result.status;
  plan.message = result.message;
  plan.simplify_time = result.simplify_time;
  if (result.status == PlanStatus::kSolved) {
    plan.path = std::move(result.path);
    if (plan.start_offset > 0.0) plan.path.insert(plan.path.begin(), q);
    plan.length = path_length(plan.path);
  } else if (plan.message.empty()) {
    plan.message = fmt::format("the planner {} ended with {}", settings.planner,
                               to_string(result.status));
  }
  plan.planning_time = seconds_since(start);
  return plan;
}

WaypointFollower::WaypointFollower(
    const ArmModel& model, const ir::Task& task,
    const std::vector<Eigen::VectorXd>& waypoints,
    const Eigen::MatrixXd& stiffness, int plan, const ReplanOptions& options,
    double t_start, double guard)
    : options_(options), waypoints_(waypoints), since_(t_start) {
  if (waypoints_.empty()) {
    throw SimulationError("replan: a plan needs at least one waypoint");
  }
  for (size_t k = 0; k < waypoints_.size(); ++k) {
    tasks_.push_back(std::make_unique<ir::Task>(
        waypoint_task(task, waypoints_[k], stiffness, &term_of_, guard)));
    laws_.push_back(std::make_unique<Law>(model, *tasks_.back()));
    modes_.push_back(fmt::format("plan {} waypoint {}", plan, k + 1));
  }
}

void WaypointFollower::cap_influence(const Eigen::VectorXd& start,
                                     double fraction) {
  for (size_t k = 0; k < laws_.size(); ++k) {
    laws_[k]->cap_influence_at(waypoints_[k], fraction);
    laws_[k]->cap_influence_at(k == 0 ? start : waypoints_[k - 1], fraction);
  }
}

WaypointFollower::Step WaypointFollower::update(
    double t, const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const bool last = current_ + 1 == size();
  const double distance = (q - waypoints_[current_]).norm();
  const double reach =
      last ? options_.final_distance : options_.funnel_distance;
  const double speed = qd.norm();
  if ((distance < reach && speed < options_.funnel_speed) ||
      (distance < kRestDistance && speed < kRestSpeed &&
       t - since_ > kRestTime)) {
    if (last) return Step::kArrived;
    ++current_;
    since_ = t;
    return Step::kSwitched;
  }
  if (t - since_ > options_.waypoint_timeout) return Step::kTimedOut;
  return Step::kFollowing;
}

}  // namespace natmo
