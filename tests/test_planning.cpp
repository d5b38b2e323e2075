// The planning core: CollisionChecker against its brute-force rule, inverse
// kinematics goal regions, and OMPL planning with each of its outcomes.
#include <atomic>
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo/runtime/potentials.hpp"
#include "sim_test_tasks.hpp"

namespace {

using natmo::CollisionChecker;
using natmo::Contact;
using natmo::PlannerOptions;
using natmo::PlanResult;
using natmo::PlanStatus;
using sim_test::box;
using sim_test::cylinder;
using sim_test::sphere;

const natmo::ArmModel& panda() {
  static const natmo::ArmModel model = natmo::builtin_robot("panda");
  return model;
}

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

// Uniform in the limits widened by `widen` of their range on each side.
Eigen::VectorXd random_q(const natmo::ArmModel& model, std::mt19937& rng,
                         double widen = 0.0) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const double lo = model.joints[i].lower, hi = model.joints[i].upper;
    const double pad = widen * (hi - lo);
    std::uniform_real_distribution<double> u(lo - pad, hi + pad);
    q[i] = u(rng);
  }
  return q;
}

bool within_limits(const natmo::ArmModel& model, const Eigen::VectorXd& q) {
  for (int i = 0; i < model.dof(); ++i) {
    if (q[i] < model.joints[i].lower || q[i] > model.joints[i].upper)
      return false;
  }
  return true;
}

// Every segment checked at states no farther apart than `resolution`.
bool segment_valid(CollisionChecker& checker, const Eigen::VectorXd& a,
                   const Eigen::VectorXd& b, double resolution) {
  const int steps =
      std::max(1, static_cast<int>(std::ceil((b - a).norm() / resolution)));
  for (int k = 0; k <= steps; ++k) {
    const Eigen::VectorXd q = a + (b - a) * (static_cast<double>(k) / steps);
    if (!checker.valid(q)) return false;
  }
  return true;
}

// The panda reaching around a wall: start and goal on either side of it.
struct WallProblem {
  std::vector<natmo::ir::SceneObject> objects = {
      box("wall", {0.5, 0.0, 0.3}, {0.3, 0.06, 0.6})};
  Eigen::VectorXd start = vec({-0.9, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785});
  Eigen::VectorXd goal = vec({0.9, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785});
  Eigen::VectorXd blocked = vec({0.0, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785});
};

}  // namespace

TEST_CASE("valid() follows the brute-force rule on random panda states",
          "[planning][collision]") {
  const natmo::ArmModel& model = panda();
  REQUIRE(model.collisions.size() == 59);
  Eigen::Isometry3d cylinder_pose = Eigen::Isometry3d::Identity();
  cylinder_pose.translation() = Eigen::Vector3d(-0.3, 0.45, 0.4);
  cylinder_pose.linear() =
      Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const std::vector<natmo::ir::SceneObject> objects = {
      sphere("ball", {0.45, 0.2, 0.5}, 0.12),
      box("table", {0.5, -0.4, 0.15}, {0.4, 0.3, 0.3}),
      cylinder("post", cylinder_pose, 0.08, 0.7)};
  const double margin = 0.01;
  CollisionChecker checker(model, objects, {.margin = margin});

  std::mt19937 rng(20240611);
  int agree = 0, valid = 0, invalid = 0, limit = 0, object = 0, self = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::VectorXd q = random_q(model, rng, 0.03);
    const bool rule = within_limits(model, q) &&
                      checker.min_object_clearance(q) >= margin &&
                      checker.min_self_clearance(q) >= 0.0;
    const bool fast = checker.valid(q);
    const Contact contact = checker.first_contact(q);
    if (fast == rule && (contact.kind == Contact::Kind::kNone) == fast) ++agree;
    (fast ? valid : invalid) += 1;
    limit += contact.kind == Contact::Kind::kLimit;
    object += contact.kind == Contact::Kind::kObject;
    self += contact.kind == Contact::Kind::kSelf;
  }
  CHECK(agree == 2000);
  CHECK(valid > 100);
  CHECK(invalid > 100);
  CHECK(limit > 0);
  CHECK(object > 0);
  CHECK(self > 0);
  CHECK(checker.checks() == 2000);
}

TEST_CASE("valid() follows the brute-force rule for wide and negative margins",
          "[planning][collision]") {
  const natmo::ArmModel& model = panda();
  const std::vector<natmo::ir::SceneObject> objects = {
      sphere("ball", {0.45, 0.2, 0.5}, 0.12),
      box("table", {0.5, -0.4, 0.15}, {0.4, 0.3, 0.3})};
  const double margin = GENERATE(0.0, 0.06, -0.005);
  CollisionChecker checker(model, objects,
                           {.margin = margin, .self_collision = false});
  std::mt19937 rng(20251217);
  int agree = 0, object = 0;
  for (int k = 0; k < 800; ++k) {
    const Eigen::VectorXd q = random_q(model, rng, 0.0);
    const bool rule = checker.min_object_clearance(q) >= margin;
    const Contact contact = checker.first_contact(q);
    if (rule == (contact.kind == Contact::Kind::kNone)) ++agree;
    object += contact.kind == Contact::Kind::kObject;
  }
  INFO("margin " << margin);
  CHECK(agree == 800);
  CHECK(object > 20);
}

TEST_CASE("The panda's ready pose and the MotionBenchMaker start are free",
          "[planning][collision]") {
  const natmo::ArmModel& model = panda();
  CollisionChecker checker(model, std::vector<natmo::Solid>{});
  const Eigen::VectorXd ready =
      vec({0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4});
  const Eigen::VectorXd mbm_start =
      vec({0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785});
  for (const Eigen::VectorXd& q : {ready, mbm_start}) {
    const Contact contact = checker.first_contact(q);
    INFO(contact.describe(model, nullptr));
    CHECK(contact.kind == Contact::Kind::kNone);
    CHECK(checker.min_self_clearance(q) >= 0.0);
  }
}

TEST_CASE("Contacts describe themselves", "[planning][collision]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects);
  const Contact contact = checker.first_contact(problem.blocked);
  REQUIRE(contact.kind == Contact::Kind::kObject);
  const std::string text = contact.describe(model, &problem.objects);
  CHECK(text.find("wall") != std::string::npos);
  CHECK(text.find("link") != std::string::npos);
  CHECK(contact.distance < 0.0);

  Eigen::VectorXd out = problem.start;
  out[3] = 0.5;  // above the joint 4 limit of -0.07 rad
  const Contact limit = checker.first_contact(out);
  REQUIRE(limit.kind == Contact::Kind::kLimit);
  CHECK(limit.joint == 3);
  CHECK(limit.describe(model, nullptr).find("panda_joint4") !=
        std::string::npos);
}

namespace {

natmo::ir::Term point_goal(const natmo::ArmModel& model,
                           const Eigen::Vector3d& target) {
  natmo::ir::Term term;
  term.name = "reach";
  term.statement = "goal";
  term.map.kind = natmo::ir::MapKind::kPoint;
  term.map.frame = model.frames[model.tip_frame].name;
  term.map.frame_index = model.tip_frame;
  term.map.body = model.frames[model.tip_frame].body;
  term.map.point = model.frames[model.tip_frame].placement.translation();
  term.potential.kind = natmo::ir::PotentialKind::kQuadratic;
  term.potential.target = target;
  term.potential.stiffness = Eigen::Matrix3d::Identity() * 100.0;
  return term;
}

natmo::ir::Term orientation_goal(const natmo::ArmModel& model,
                                 const Eigen::Matrix3d& target) {
  natmo::ir::Term term;
  term.name = "align";
  term.statement = "orient";
  term.map.kind = natmo::ir::MapKind::kOrientation;
  term.map.frame = model.frames[model.tip_frame].name;
  term.map.frame_index = model.tip_frame;
  term.map.body = model.frames[model.tip_frame].body;
  term.potential.kind = natmo::ir::PotentialKind::kOrientation;
  term.potential.target_rotation = target;
  term.potential.rotation_stiffness = Eigen::Matrix3d::Identity() * 10.0;
  return term;
}

}  // namespace

TEST_CASE("IK goal regions reach point and orientation goals",
          "[planning][ik]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects);
  natmo::ArmData data(model);
  // A reachable target: the tip at the (valid) goal of the wall problem.
  natmo::forward_kinematics(model, data, problem.goal);
  const Eigen::Isometry3d tip = natmo::frame_pose(model, data, model.tip_frame);

  natmo::ir::Task task;
  task.name = "reach";
  task.objects = problem.objects;
  task.start = problem.start;
  task.terms.push_back(point_goal(model, tip.translation()));

  natmo::IkOptions options;
  options.seeds = 40;
  options.max_solutions = 4;
  options.seed = 7;

  auto check_solutions = [&](const natmo::IkResult& result, bool oriented) {
    INFO(result.message);
    REQUIRE(!result.solutions.empty());
    CHECK(result.converged >= static_cast<int>(result.solutions.size()));
    for (size_t s = 0; s < result.solutions.size(); ++s) {
      const Eigen::VectorXd& q = result.solutions[s];
      CHECK(checker.valid(q));
      natmo::forward_kinematics(model, data, q);
      const Eigen::Isometry3d pose =
          natmo::frame_pose(model, data, model.tip_frame);
      CHECK((pose.translation() - tip.translation()).norm() <=
            options.position_tolerance);
      if (oriented) {
        const Eigen::AngleAxisd error(tip.linear().transpose() * pose.linear());
        CHECK(std::abs(error.angle()) <= options.angle_tolerance);
      }
      for (size_t t = 0; t < s; ++t) {
        CHECK((result.solutions[t] - q).norm() > options.distinct);
      }
    }
  };

  SECTION("point goal") {
    const natmo::IkResult result =
        natmo::solve_goal_region(model, task, checker, problem.start, options);
    check_solutions(result, false);
    // A 7-dof arm has many configurations for one point.
    CHECK(result.solutions.size() >= 2);
  }
  SECTION("point and orientation goals") {
    task.terms.push_back(orientation_goal(model, tip.linear()));
    const natmo::IkResult result =
        natmo::solve_goal_region(model, task, checker, problem.start, options);
    check_solutions(result, true);
  }
  SECTION("the task's converged tolerance tightens the options'") {
    natmo::ir::Expectation expect;
    expect.kind = natmo::ir::ExpectKind::kConverged;
    expect.tolerance = 1e-4;
    task.expectations.push_back(expect);
    const natmo::IkResult result =
        natmo::solve_goal_region(model, task, checker, problem.start, options);
    REQUIRE(!result.solutions.empty());
    for (const Eigen::VectorXd& q : result.solutions) {
      natmo::forward_kinematics(model, data, q);
      CHECK((natmo::frame_pose(model, data, model.tip_frame).translation() -
             tip.translation())
                .norm() <= 1e-4);
    }
  }
  SECTION("an unreachable point has no solution and says why") {
    task.terms[0].potential.target = Eigen::Vector3d(3.0, 0.0, 0.5);
    options.seeds = 8;
    const natmo::IkResult result =
        natmo::solve_goal_region(model, task, checker, problem.start, options);
    CHECK(result.solutions.empty());
    CHECK(result.attempts == 9);
    CHECK(!result.message.empty());
  }
  SECTION("a joint goal") {
    natmo::ir::Term term;
    term.name = "pose";
    term.statement = "goal";
    term.map.kind = natmo::ir::MapKind::kJoints;
    term.map.joints = {0, 1, 2, 3, 4, 5, 6};
    term.potential.kind = natmo::ir::PotentialKind::kQuadratic;
    term.potential.target = problem.goal;
    term.potential.stiffness = Eigen::MatrixXd::Identity(7, 7);
    task.terms = {term};
    const natmo::IkResult result =
        natmo::solve_goal_region(model, task, checker, problem.start, options);
    REQUIRE(result.solutions.size() == 1);
    CHECK((result.solutions[0] - problem.goal).norm() <=
          options.angle_tolerance);
  }
}

TEST_CASE("plan_joint_path goes around a wall", "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  REQUIRE(checker.valid(problem.start));
  REQUIRE(checker.valid(problem.goal));
  REQUIRE(!checker.valid(problem.blocked));
  // The straight line is blocked: the planner has to go around.
  REQUIRE(!segment_valid(checker, problem.start, problem.goal, 0.01));

  for (const std::string planner : {"rrtconnect", "prm"}) {
    DYNAMIC_SECTION(planner) {
      PlannerOptions options;
      options.planner = planner;
      options.time = 5.0;
      options.seed = 3;
      const PlanResult plan = natmo::plan_joint_path(
          model, checker, problem.start, {problem.goal}, options);
      INFO(plan.message);
      REQUIRE(plan.status == PlanStatus::kSolved);
      CHECK(plan.planner == planner);
      REQUIRE(plan.path.size() >= 3);  // at least one detour waypoint
      CHECK(plan.path.front() == problem.start);
      CHECK((plan.path.back() - problem.goal).norm() < 1e-12);
      CHECK(plan.goal_index == 0);
      CHECK(plan.length == Approx(natmo::path_length(plan.path)));
      CHECK(plan.planning_time > 0.0);
      CHECK(plan.planning_time < options.time);
      for (const Eigen::VectorXd& q : plan.path) CHECK(checker.valid(q));
      for (size_t k = 1; k < plan.path.size(); ++k) {
        CHECK(segment_valid(checker, plan.path[k - 1], plan.path[k],
                            options.resolution));
      }
    }
  }
}

TEST_CASE("plan_joint_path: a budget of state checks ends it, not the clock",
          "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  PlannerOptions options;
  options.seed = 11;
  options.time = 1000.0;  // never reached: the budget ends the solve
  options.check_budget = 20;
  const PlanResult starved = natmo::plan_joint_path(
      model, checker, problem.start, {problem.goal}, options);
  INFO(starved.message);
  CHECK(starved.status == PlanStatus::kTimeout);
  CHECK(starved.message ==
        "rrtconnect found no path within its budget of 20 state checks");
  CHECK(starved.planning_time < 10.0);
  // A budget the wall problem fits in: the same path twice.
  options.check_budget = 200000;
  const PlanResult first = natmo::plan_joint_path(model, checker, problem.start,
                                                  {problem.goal}, options);
  const PlanResult second = natmo::plan_joint_path(
      model, checker, problem.start, {problem.goal}, options);
  INFO(first.message);
  REQUIRE(first.status == PlanStatus::kSolved);
  REQUIRE(second.path.size() == first.path.size());
  for (size_t k = 0; k < first.path.size(); ++k)
    CHECK(second.path[k] == first.path[k]);
}

TEST_CASE("plan_joint_path stops at once when interrupted",
          "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  const std::atomic<bool> interrupt{true};
  PlannerOptions options;
  options.time = 1000.0;
  options.interrupt = &interrupt;
  const PlanResult plan = natmo::plan_joint_path(model, checker, problem.start,
                                                 {problem.goal}, options);
  CHECK(plan.status == PlanStatus::kInterrupted);
  CHECK(plan.message == "rrtconnect was interrupted");
  CHECK(plan.planning_time < 10.0);
}

TEST_CASE("plan_joint_path is reproducible for a seed", "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  PlannerOptions options;
  options.seed = 11;
  const PlanResult first = natmo::plan_joint_path(model, checker, problem.start,
                                                  {problem.goal}, options);
  const PlanResult second = natmo::plan_joint_path(
      model, checker, problem.start, {problem.goal}, options);
  REQUIRE(first.status == PlanStatus::kSolved);
  REQUIRE(second.status == PlanStatus::kSolved);
  REQUIRE(first.path.size() == second.path.size());
  for (size_t k = 0; k < first.path.size(); ++k) {
    CHECK(first.path[k] == second.path[k]);
  }
  // The seed matters (else the check above would say nothing).
  options.seed = 12;
  const PlanResult other = natmo::plan_joint_path(model, checker, problem.start,
                                                  {problem.goal}, options);
  REQUIRE(other.status == PlanStatus::kSolved);
  CHECK((other.path.size() != first.path.size() ||
         other.path[1] != first.path[1]));
}

TEST_CASE("plan_joint_path is reproducible on several threads at once",
          "[planning][ompl]") {
  // OMPL seeds its random number generators from one generator of the
  // process: plans on threads at once must not share its draws.
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  auto plan = [&](std::uint64_t seed) {
    CollisionChecker checker(model, problem.objects, {.margin = 0.005});
    PlannerOptions options;
    options.seed = seed;
    return natmo::plan_joint_path(model, checker, problem.start, {problem.goal},
                                  options);
  };
  constexpr int kThreads = 4;
  std::vector<PlanResult> alone;
  for (int k = 0; k < kThreads; ++k) alone.push_back(plan(21 + k % 2));
  for (int round = 0; round < 3; ++round) {
    std::vector<PlanResult> together(kThreads);
    std::vector<std::thread> threads;
    for (int k = 0; k < kThreads; ++k)
      threads.emplace_back([&, k] { together[k] = plan(21 + k % 2); });
    for (std::thread& thread : threads) thread.join();
    for (int k = 0; k < kThreads; ++k) {
      INFO("round " << round << ", thread " << k);
      REQUIRE(together[k].status == PlanStatus::kSolved);
      REQUIRE(together[k].path.size() == alone[k].path.size());
      for (std::size_t i = 0; i < alone[k].path.size(); ++i)
        CHECK(together[k].path[i] == alone[k].path[i]);
      CHECK(together[k].wait_time >= 0.0);
    }
  }
}

TEST_CASE(
    "plan_joint_path: a check budget ends the solve, a range bounds the edges",
    "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  PlannerOptions options;
  options.seed = 5;
  options.max_checks = 20;
  const PlanResult stopped = natmo::plan_joint_path(
      model, checker, problem.start, {problem.goal}, options);
  INFO(stopped.message);
  CHECK(stopped.status == PlanStatus::kTimeout);
  CHECK(stopped.message.find("within 20 collision checks") !=
        std::string::npos);
  CHECK(stopped.checks >= 20);
  // Soon after: the planner looks at the budget between its extensions (one
  // extension checks its motion at every resolution step), not at the time
  // limit.
  CHECK(stopped.checks < 2000);

  // Unsimplified, RRTConnect's path is made of its edges: none longer than
  // the range, and with OMPL's default range some are.
  options.max_checks = 0;
  options.simplify = false;
  double extent = 0.0;
  for (const natmo::Joint& joint : model.joints)
    extent += (joint.upper - joint.lower) * (joint.upper - joint.lower);
  extent = std::sqrt(extent);
  auto longest_edge = [&](double fraction) {
    options.range_fraction = fraction;
    const PlanResult plan = natmo::plan_joint_path(
        model, checker, problem.start, {problem.goal}, options);
    REQUIRE(plan.status == PlanStatus::kSolved);
    double longest = 0.0;
    for (std::size_t k = 1; k < plan.path.size(); ++k)
      longest = std::max(longest, (plan.path[k] - plan.path[k - 1]).norm());
    return longest;
  };
  CHECK(longest_edge(0.04) <= 0.04 * extent + 1e-9);
  CHECK(longest_edge(0.0) > 0.04 * extent);
}

TEST_CASE("plan_joint_path picks a reachable goal of several",
          "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  PlannerOptions options;
  const PlanResult plan = natmo::plan_joint_path(
      model, checker, problem.start, {problem.blocked, problem.goal}, options);
  REQUIRE(plan.status == PlanStatus::kSolved);
  CHECK(plan.goal_index == 1);
  CHECK((plan.path.back() - problem.goal).norm() < 1e-12);
}

namespace {

// A planar two-link arm with spheres along its links, and a post that
// link 1 hits for joint 1 near 0 whatever joint 2 does: with joint 1 limited
// to [-pi, pi] (no wrap-around), its configuration space falls apart into
// joint 1 < 0 and joint 1 > 0.
natmo::ArmModel planar_arm_with_spheres() {
  using Builder = natmo::ArmModelBuilder;
  Builder builder("planar2r_spheres");
  auto link = [](const std::string& name, bool spheres) {
    Builder::LinkSpec spec;
    spec.name = name;
    natmo::Inertial inertial;
    inertial.mass = 1.0;
    inertial.com = Eigen::Vector3d(0.5, 0, 0);
    inertial.inertia = Eigen::Matrix3d::Identity() * 0.01;
    spec.inertial = inertial;
    if (spheres) {
      for (int k = 0; k <= 4; ++k) {
        natmo::CollisionShape shape;
        shape.kind = natmo::ShapeKind::kSphere;
        shape.radius = 0.08;
        shape.origin.translation() = Eigen::Vector3d(0.25 * k, 0, 0);
        spec.collisions.push_back(shape);
      }
    }
    return spec;
  };
  builder.add_link(link("base", false));
  builder.add_link(link("link1", true));
  builder.add_link(link("link2", true));
  for (int j = 1; j <= 2; ++j) {
    Builder::JointSpec joint;
    joint.name = "joint" + std::to_string(j);
    joint.parent = j == 1 ? "base" : "link1";
    joint.child = "link" + std::to_string(j);
    joint.origin.translation() = Eigen::Vector3d(j == 1 ? 0.0 : 1.0, 0, 0);
    joint.lower = -M_PI;
    joint.upper = M_PI;
    builder.add_joint(joint);
  }
  return builder.build("base", "link2");
}

}  // namespace

TEST_CASE("plan_joint_path reports every failure with a message",
          "[planning][ompl]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  PlannerOptions options;

  SECTION("start in collision") {
    const PlanResult plan = natmo::plan_joint_path(
        model, checker, problem.blocked, {problem.goal}, options);
    CHECK(plan.status == PlanStatus::kStartInCollision);
    CHECK(plan.message.find("link") != std::string::npos);
    CHECK(plan.message.find("wall") != std::string::npos);
  }
  SECTION("goal in collision") {
    const PlanResult plan = natmo::plan_joint_path(
        model, checker, problem.start, {problem.blocked}, options);
    CHECK(plan.status == PlanStatus::kGoalInCollision);
    CHECK(!plan.message.empty());
  }
  SECTION("a start of the wrong size is an error") {
    const PlanResult plan = natmo::plan_joint_path(
        model, checker, vec({0.0, 0.0}), {problem.goal}, options);
    CHECK(plan.status == PlanStatus::kError);
    CHECK(plan.message.find("7 joints") != std::string::npos);
  }
  SECTION("unknown planner") {
    options.planner = "rrtfast";
    const PlanResult plan = natmo::plan_joint_path(
        model, checker, problem.start, {problem.goal}, options);
    CHECK(plan.status == PlanStatus::kUnknownPlanner);
    CHECK(plan.message.find("rrtconnect") != std::string::npos);
  }
  SECTION("timeout: the goal lies in another free region") {
    const natmo::ArmModel arm = planar_arm_with_spheres();
    const std::vector<natmo::Solid> post = {
        natmo::Solid::sphere(Eigen::Vector3d(0.6, 0.0, 0.0), 0.1)};
    CollisionChecker planar(arm, post);
    const Eigen::VectorXd start = vec({-1.5, 0.5});
    const Eigen::VectorXd goal = vec({1.5, -0.5});
    REQUIRE(planar.valid(start));
    REQUIRE(planar.valid(goal));
    for (double q1 : {-0.1, 0.0, 0.1}) {
      for (double q2 = -M_PI; q2 <= M_PI; q2 += 0.1) {
        REQUIRE(!planar.valid(vec({q1, q2})));
      }
    }
    options.time = 0.05;
    const PlanResult plan =
        natmo::plan_joint_path(arm, planar, start, {goal}, options);
    CHECK(plan.status == PlanStatus::kTimeout);
    CHECK(plan.message == "rrtconnect found no path within 0.05 s");
    CHECK(plan.path.empty());
  }
}

TEST_CASE("Every planner name makes a planner", "[planning][ompl]") {
  // The 2-dof arm keeps this quick; each planner must at least run and
  // return one of the planning outcomes.
  const natmo::ArmModel arm = planar_arm_with_spheres();
  CollisionChecker checker(arm, std::vector<natmo::Solid>{});
  for (const std::string& name : natmo::enum_names<natmo::ir::Planner>()) {
    PlannerOptions options;
    options.planner = name;
    options.time = 0.2;
    PlanResult plan = natmo::plan_joint_path(arm, checker, vec({-1.0, 0.5}),
                                             {vec({1.0, -0.5})}, options);
    if (plan.status == PlanStatus::kTimeout) {
      // The budget is wall time and CI shares its two cores with other
      // tests: one retry with a longer budget before calling it a failure.
      options.time = 2.0;
      plan = natmo::plan_joint_path(arm, checker, vec({-1.0, 0.5}),
                                    {vec({1.0, -0.5})}, options);
    }
    INFO(name << ": " << plan.message);
    CHECK(plan.status == PlanStatus::kSolved);
    CHECK(plan.planner == name);
  }
}

namespace {

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

// The speed figures (a hidden test: test_planning "[.speed]"). Medians and
// minimums over many runs, since the machine may be shared.
TEST_CASE("Planning speed on the wall problem", "[.speed]") {
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});

  // valid() with culling against its brute-force peer, same states.
  std::mt19937 rng(99);
  std::vector<Eigen::VectorXd> states;
  for (int k = 0; k < 2000; ++k) states.push_back(random_q(model, rng));
  std::vector<double> culled, brute;
  int valid = 0;
  double sink = 0.0;
  for (int rep = 0; rep < 21; ++rep) {
    auto start = std::chrono::steady_clock::now();
    for (const Eigen::VectorXd& q : states) valid += checker.valid(q);
    culled.push_back(seconds_since(start) / states.size());
    start = std::chrono::steady_clock::now();
    for (const Eigen::VectorXd& q : states) {
      sink += checker.min_object_clearance(q) + checker.min_self_clearance(q);
    }
    brute.push_back(seconds_since(start) / states.size());
  }
  std::printf(
      "valid(): median %.2f us, min %.2f us; brute force median %.2f us, min %.2f us; ratio of medians %.1f (%d valid, %g)\n",
      1e6 * median(culled),
      1e6 * *std::min_element(culled.begin(), culled.end()),
      1e6 * median(brute), 1e6 * *std::min_element(brute.begin(), brute.end()),
      median(brute) / median(culled), valid, sink);

  for (const std::string planner : {"rrtconnect", "prm", "lazyprm", "kpiece"}) {
    std::vector<double> solve, simplify, total, length;
    std::vector<double> checks;
    int solved = 0;
    for (int seed = 1; seed <= 101; ++seed) {
      PlannerOptions options;
      options.planner = planner;
      options.seed = seed;
      const long checks_before = checker.checks();
      const auto start = std::chrono::steady_clock::now();
      const PlanResult plan = natmo::plan_joint_path(
          model, checker, problem.start, {problem.goal}, options);
      total.push_back(seconds_since(start));
      if (plan.status != PlanStatus::kSolved) continue;
      ++solved;
      solve.push_back(plan.planning_time);
      simplify.push_back(plan.simplify_time);
      length.push_back(plan.length);
      checks.push_back(static_cast<double>(checker.checks() - checks_before));
    }
    REQUIRE(solved > 0);
    std::printf(
        "%s: %d/101 solved; solve median %.2f ms (min %.2f), simplify median %.2f ms, whole call median %.2f ms (min %.2f); %.0f checks; length median %.2f rad\n",
        planner.c_str(), solved, 1e3 * median(solve),
        1e3 * *std::min_element(solve.begin(), solve.end()),
        1e3 * median(simplify), 1e3 * median(total),
        1e3 * *std::min_element(total.begin(), total.end()), median(checks),
        median(length));
  }
}

TEST_CASE("Planning to an IK goal region", "[planning][ik][ompl]") {
  // The stall fallback's sequence: IK solutions for a point goal behind the
  // wall, then a path to any of them.
  const natmo::ArmModel& model = panda();
  const WallProblem problem;
  CollisionChecker checker(model, problem.objects, {.margin = 0.005});
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, problem.goal);
  natmo::ir::Task task;
  task.name = "reach";
  task.objects = problem.objects;
  task.terms.push_back(point_goal(
      model, natmo::frame_pose(model, data, model.tip_frame).translation()));
  const natmo::IkResult region =
      natmo::solve_goal_region(model, task, checker, problem.start);
  INFO(region.message);
  REQUIRE(region.solutions.size() >= 2);
  const PlanResult plan = natmo::plan_joint_path(
      model, checker, problem.start, region.solutions, PlannerOptions{});
  INFO(plan.message);
  REQUIRE(plan.status == PlanStatus::kSolved);
  REQUIRE(plan.goal_index >= 0);
  REQUIRE(plan.goal_index < static_cast<int>(region.solutions.size()));
  CHECK((plan.path.back() - region.solutions[plan.goal_index]).norm() < 1e-9);
  for (size_t k = 1; k < plan.path.size(); ++k) {
    CHECK(segment_valid(checker, plan.path[k - 1], plan.path[k], 0.01));
  }
}

namespace {

// One frame of at least 512 bytes per level, kept by the work after the call.
int deep_recursion(int depth) {
  volatile char frame[512];
  frame[0] = static_cast<char>(depth);
  if (depth == 0) return 0;
  const int below = deep_recursion(depth - 1);
  return below + (frame[0] == static_cast<char>(depth) ? 1 : 0);
}

}  // namespace

TEST_CASE("the planner's thread has a deep stack, and passes exceptions on") {
  // 100,000 frames of 512+ bytes: over 50 MB, six times a main thread's
  // 8 MiB, as OMPL's LBKPIECE1 recursion needed after a second in 7-D.
  int levels = -1;
  natmo::run_with_stack(natmo::kPlannerStackBytes,
                        [&] { levels = deep_recursion(100000); });
  CHECK(levels == 100000);
  CHECK_THROWS_WITH(natmo::run_with_stack(
                        natmo::kPlannerStackBytes,
                        [] { throw std::runtime_error("from the planner"); }),
                    "from the planner");
}
