// Replanning on stall: the waypoint funnels on their own, and stall ->
// replan -> converged runs and every failure status on the planar 2R arm.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo/planning/replan.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/simulation.hpp"
#include "natmo/runtime/stall.hpp"
#include "sim_test_tasks.hpp"

namespace {

using natmo::RunStatus;

std::string describe(const natmo::RunResult& r) {
  std::string out = std::string(natmo::to_string(r.status)) + " at " +
                    std::to_string(r.end_time);
  if (!r.failure.empty()) out += " (" + r.failure + ")";
  for (const auto& s : r.stalls) {
    out += "; stall " + std::string(natmo::to_string(s.diagnosis.kind));
  }
  for (const auto& p : r.replans) {
    out += "; replan " + std::to_string(p.index) + " " +
           std::string(natmo::to_string(p.status)) + " " +
           std::to_string(p.waypoints) + " waypoints -> " +
           std::string(p.outcome ? natmo::to_string(*p.outcome) : "") + ": " +
           p.message;
  }
  for (const auto& c : r.collisions) {
    out += "; collision " + c.link + " " + c.object_name;
  }
  return out;
}

// Link 2 of the planar 2R arm swings from q = (0, 0) towards q2 = 1.5 rad
// and meets a ball in its sweep (0.6 m past the elbow, at 0.75 rad): a
// spurious minimum in front of the ball. Swinging the shoulder back first
// takes link 2 around the ball, which the planner finds.
natmo::ir::Task link2_trap(const natmo::ArmModel& model) {
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 10);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.0, 1.5), 10));
  task.objects.push_back(sim_test::sphere(
      "ball", {1.0 + 0.6 * std::cos(0.75), 0.6 * std::sin(0.75), 0}, 0.1));
  sim_test::add_avoid(task, model, 0.05, 0.15);
  task.replan.enabled = true;
  task.replan.planner = natmo::ir::Planner::kRrtConnect;
  task.replan.time = 1.0;
  task.replan.attempts = 2;
  return task;
}

natmo::RunResult run(const natmo::ArmModel& model, const natmo::ir::Task& task,
                     const natmo::SimulationOptions& options,
                     std::vector<std::string>* modes = nullptr) {
  natmo::Simulator sim(model, task, options);
  return sim.run([&](const natmo::Sample& s) {
    if (modes && (modes->empty() || modes->back() != s.mode)) {
      modes->emplace_back(s.mode);
    }
    return true;
  });
}

natmo::SimulationOptions fast_options(double duration) {
  natmo::SimulationOptions options;
  options.duration = duration;
  options.replanner = natmo::make_replanner();
  return options;
}

}  // namespace

TEST_CASE("waypoint laws: the task's goals replaced by one joint attractor") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = link2_trap(model);
  std::vector<int> term_of;
  const Eigen::Vector2d waypoint(0.3, -0.2);
  const Eigen::MatrixXd k =
      natmo::waypoint_stiffness(model, task, Eigen::Vector2d(0.1, 0.2));
  // The task's own goal stiffness does not enter: the same rule as without
  // the goal (below).
  {
    natmo::ir::Task no_goal = task;
    no_goal.terms.erase(no_goal.terms.begin());
    CHECK((k -
           natmo::waypoint_stiffness(model, no_goal, Eigen::Vector2d(0.1, 0.2)))
              .norm() < 1e-12);
    CHECK((k - 10.0 * Eigen::Matrix2d::Identity()).norm() > 1e-6);
  }
  const natmo::ir::Task copy =
      natmo::waypoint_task(task, waypoint, k, &term_of);
  REQUIRE(copy.terms.size() == task.terms.size());  // goal out, waypoint in
  REQUIRE(term_of.size() == copy.terms.size());
  CHECK(term_of.back() == -1);
  CHECK(copy.terms.back().potential.target == waypoint);
  for (size_t i = 0; i + 1 < copy.terms.size(); ++i) {
    CHECK_FALSE(natmo::is_goal_term(copy.terms[i]));
    CHECK(copy.terms[i].name == task.terms[term_of[i]].name);
  }
  // Without a joint goal: critically damped per joint, frequency clamped.
  task.terms.erase(task.terms.begin());
  const Eigen::Vector2d q(0.4, 0.9);
  const Eigen::MatrixXd d = natmo::waypoint_stiffness(model, task, q);
  natmo::ArmData data(model);
  const Eigen::MatrixXd mass = natmo::mass_matrix(model, data, q);
  for (int j = 0; j < 2; ++j) {
    const double w = std::sqrt(d(j, j) / mass(j, j));
    CHECK(w >= natmo::kMinWaypointFrequency - 1e-9);
    CHECK(w <= natmo::kMaxWaypointFrequency + 1e-9);
    const double critical = 10.0 / (2.0 * mass(j, j));
    if (critical > natmo::kMinWaypointFrequency &&
        critical < natmo::kMaxWaypointFrequency) {
      CHECK(w == Approx(critical).epsilon(1e-12));
    }
  }
  CHECK(d(0, 1) == 0.0);
}

TEST_CASE("funnel sequencing reaches each waypoint of a hand-made path") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 8);
  task.terms.push_back(sim_test::point_goal(model, {1.2, 1.2, 0}, 30));
  task.terms.push_back(sim_test::barrier(model, 0.2, 0.5));
  const std::vector<Eigen::VectorXd> waypoints = {
      Eigen::Vector2d(0.6, 0.4), Eigen::Vector2d(1.0, -0.6),
      Eigen::Vector2d(0.2, 0.8), Eigen::Vector2d(-0.4, 1.2)};
  natmo::PathFollowOptions options;
  const Eigen::MatrixXd k = natmo::waypoint_stiffness(model, task, task.start);
  natmo::WaypointFollower follower(model, task, waypoints, k, 3, options, 0);
  REQUIRE(follower.size() == 4);
  CHECK(follower.mode() == "plan 3 waypoint 1");

  // Semi-implicit Euler on the exact plant, control at every step.
  natmo::ArmData data(model);
  Eigen::VectorXd q = task.start, qd = Eigen::VectorXd::Zero(2);
  const double dt = 1e-3;
  std::vector<double> reached_at;
  std::vector<double> distance_at_switch;
  bool arrived = false;
  for (int step = 0; step < 20000 && !arrived; ++step) {
    const double t = step * dt;
    const int before = follower.current();
    const natmo::WaypointFollower::Step result = follower.update(t, q, qd);
    REQUIRE(result != natmo::WaypointFollower::Step::kTimedOut);
    if (result == natmo::WaypointFollower::Step::kSwitched ||
        result == natmo::WaypointFollower::Step::kArrived) {
      reached_at.push_back(t);
      distance_at_switch.push_back((q - waypoints[before]).norm());
      CHECK(qd.norm() < options.funnel_speed);
      arrived = result == natmo::WaypointFollower::Step::kArrived;
      if (!arrived) {
        CHECK(follower.current() == before + 1);
        CHECK(follower.mode() ==
              "plan 3 waypoint " + std::to_string(before + 2));
      }
    }
    const Eigen::VectorXd tau = follower.law().torque(q, qd);
    const Eigen::VectorXd qdd =
        natmo::forward_dynamics(model, data, q, qd, tau);
    qd += dt * qdd;
    q += dt * qd;
  }
  REQUIRE(arrived);
  REQUIRE(reached_at.size() == waypoints.size());
  for (size_t k = 0; k + 1 < distance_at_switch.size(); ++k) {
    CHECK(distance_at_switch[k] < options.funnel_distance);
  }
  CHECK(distance_at_switch.back() < options.final_distance);
  // Each stretch takes a time of the order of the attractor's time
  // constant, well inside the timeout.
  for (size_t k = 1; k < reached_at.size(); ++k) {
    CHECK(reached_at[k] - reached_at[k - 1] < options.waypoint_timeout);
  }
}

TEST_CASE("waypoint timeout: a waypoint the arm cannot reach stalls the plan") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 8);
  const std::vector<Eigen::VectorXd> waypoints = {Eigen::Vector2d(1.0, 0.5)};
  natmo::PathFollowOptions options;
  options.waypoint_timeout = 0.5;
  natmo::WaypointFollower follower(
      model, task, waypoints, Eigen::Matrix2d::Identity() * 20, 1, options, 0);
  // The arm held still at the start: never inside the funnel.
  const Eigen::Vector2d q(0, 0), qd(0, 0);
  CHECK(follower.update(0.25, q, qd) ==
        natmo::WaypointFollower::Step::kFollowing);
  CHECK(follower.update(0.6, q, qd) ==
        natmo::WaypointFollower::Step::kTimedOut);
}

TEST_CASE("stall, replan around the ball, converged") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  // Without replanning: a local minimum in front of the ball.
  natmo::ir::Task plain = task;
  plain.replan.enabled = false;
  const natmo::RunResult stalled = run(model, plain, fast_options(10));
  INFO(describe(stalled));
  REQUIRE(stalled.status == RunStatus::kStalled);
  CHECK(stalled.stalls[0].diagnosis.kind == natmo::StallClass::kLocalMinimum);

  std::vector<std::string> modes;
  const natmo::RunResult result = run(model, task, fast_options(40), &modes);
  INFO(describe(result));
  std::string mode_list;
  for (const std::string& m : modes) mode_list += m + "; ";
  INFO(mode_list);
  REQUIRE(result.status == RunStatus::kConverged);
  REQUIRE(result.replans.size() == 1);
  const natmo::ReplanEvent& replan = result.replans[0];
  CHECK(replan.index == 1);
  CHECK(replan.cause == natmo::StallClass::kLocalMinimum);
  CHECK(replan.status == natmo::PlanStatus::kSolved);
  CHECK(replan.outcome == natmo::ir::ReplanOutcome::kReached);
  CHECK(replan.waypoints >= 1);
  CHECK(replan.path_length > 0.0);
  CHECK(replan.end_time > replan.t);
  CHECK(result.collisions.empty());
  CHECK(result.failure.empty());
  // The modes: the task's law, each waypoint in turn, the task's law again.
  REQUIRE(modes.size() == static_cast<size_t>(replan.waypoints) + 2);
  CHECK(modes.front() == "law");
  for (int j = 1; j <= replan.waypoints; ++j) {
    CHECK(modes[j] == "plan 1 waypoint " + std::to_string(j));
  }
  CHECK(modes.back() == "law");
  CHECK((result.final_q - Eigen::Vector2d(0.0, 1.5)).norm() < 1e-2);
}

TEST_CASE("a seeded replanning run is reproducible") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  natmo::SimulationOptions options = fast_options(40);
  options.seed = 7;
  const natmo::RunResult a = run(model, task, options);
  const natmo::RunResult b = run(model, task, options);
  INFO(describe(a));
  INFO(describe(b));
  REQUIRE(a.replans.size() == b.replans.size());
  REQUIRE_FALSE(a.replans.empty());
  for (size_t i = 0; i < a.replans.size(); ++i) {
    CHECK(a.replans[i].t == b.replans[i].t);
    CHECK(a.replans[i].waypoints == b.replans[i].waypoints);
    CHECK(a.replans[i].path_length == b.replans[i].path_length);
    CHECK(a.replans[i].outcome == b.replans[i].outcome);
  }
  CHECK(a.status == b.status);
  CHECK(a.end_time == b.end_time);
  CHECK((a.final_q - b.final_q).norm() <= 1e-12);
}

TEST_CASE("failed: every plan stalls and the attempts run out") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);  // 2 attempts
  natmo::SimulationOptions options = fast_options(40);
  // No waypoint can be reached this fast: each plan stalls.
  options.follow.waypoint_timeout = 0.02;
  const natmo::RunResult result = run(model, task, options);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kFailed);
  REQUIRE(result.replans.size() == 2);
  for (const natmo::ReplanEvent& p : result.replans) {
    CHECK(p.outcome == natmo::ir::ReplanOutcome::kStalled);
    CHECK(p.message.find("not reached within") != std::string::npos);
  }
  CHECK(result.replans[1].cause == natmo::StallClass::kUnclassified);
  CHECK(result.failure.find("after 2 replans") != std::string::npos);
}

TEST_CASE("planner_timeout: no path exists around the ball") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // The ball sits in the sweep of link 1 and the shoulder cannot turn the
  // other way round (limits +-pi): the goal is valid but out of reach.
  natmo::ir::Task task = sim_test::swing_through_ball(model);
  sim_test::add_avoid(task, model, 0.05, 0.15);
  task.replan.enabled = true;
  task.replan.time = 0.2;
  const natmo::RunResult result = run(model, task, fast_options(10));
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kPlannerTimeout);
  // Each attempt draws a new seed; when all of them time out, so does the
  // run.
  REQUIRE(static_cast<int>(result.replans.size()) == task.replan.attempts);
  for (const natmo::ReplanEvent& e : result.replans) {
    CHECK(e.outcome == natmo::ir::ReplanOutcome::kPlannerTimeout);
    CHECK(e.status == natmo::PlanStatus::kTimeout);
  }
  CHECK(result.failure.find("(all 3 attempts timed out)") != std::string::npos);
}

TEST_CASE("densify_path: evenly spaced points on each segment, ends kept") {
  const std::vector<Eigen::VectorXd> path = {Eigen::Vector2d(0, 0),
                                             Eigen::Vector2d(1.0, 0.0),
                                             Eigen::Vector2d(1.0, 0.05)};
  const std::vector<Eigen::VectorXd> dense = natmo::densify_path(path, 0.3);
  // 1.0 rad needs 4 pieces of 0.25; 0.05 rad stays one piece.
  REQUIRE(dense.size() == 6);
  CHECK(dense.front() == path.front());
  CHECK(dense.back() == path.back());
  CHECK(dense[4] == path[1]);
  for (size_t k = 1; k < dense.size(); ++k) {
    CHECK((dense[k] - dense[k - 1]).norm() <= 0.3 + 1e-12);
  }
  CHECK(dense[2].isApprox(Eigen::Vector2d(0.5, 0.0), 1e-12));
  CHECK(natmo::densify_path(path, 0.0).size() == path.size());
}

TEST_CASE(
    "the goal influence cap keeps a joint goal near an obstacle the minimum") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // The goal puts the tip 2 cm (surface to surface) from a ball, well
  // inside the 15 cm influence: uncapped, the barrier pushes at the goal.
  const Eigen::Vector2d goal(0.4, 0.3);
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, goal);
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 5);
  task.terms.push_back(sim_test::joint_goal(model, goal, 10));
  // Link 2's capsule (radius 5 cm) ends 1.05 m along its x axis.
  const Eigen::Vector3d ball = data.body_pose[1] * Eigen::Vector3d(1.17, 0, 0);
  task.objects.push_back(
      sim_test::sphere("ball", {ball.x(), ball.y(), ball.z()}, 0.1));
  sim_test::add_avoid(task, model, 1e-3, 0.15);
  natmo::CollisionChecker checker(model, task.objects);
  const double clearance = checker.min_object_clearance(goal);
  INFO("goal clearance " << clearance);
  REQUIRE(clearance > 0.0);
  REQUIRE(clearance < 0.15);

  natmo::Law law(model, task);
  law.evaluate(goal);
  const double pushed = law.gradient().norm();
  CHECK(pushed > 1e-6);  // the uncapped barrier acts at the goal
  const Eigen::Vector2d far(-0.5, -0.4);
  const double far_before = law.evaluate(far);

  const int narrowed = law.cap_influence_at(goal, 0.5);
  CHECK(narrowed > 0);
  law.evaluate(goal);
  CHECK(law.potential() == 0.0);
  CHECK(law.gradient().norm() == 0.0);  // every obstacle term is off there
  // Far from the ball nothing changed.
  CHECK(law.evaluate(far) == Approx(far_before).epsilon(1e-12));

  // And the runs: capped, the arm settles on the goal itself.
  natmo::SimulationOptions options = fast_options(20);
  options.goal_influence_cap = 0.5;
  const natmo::RunResult capped = run(model, task, options);
  INFO(describe(capped));
  CHECK(capped.status == RunStatus::kConverged);
  CHECK((capped.final_q - goal).norm() < 0.02);
  options.goal_influence_cap = 0.0;
  const natmo::RunResult uncapped = run(model, task, options);
  INFO(describe(uncapped));
  CHECK(uncapped.status != RunStatus::kConverged);
}

TEST_CASE("no_ik_solution: a tip target out of reach") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.3, 0.2), 10);
  task.terms.push_back(sim_test::point_goal(model, {2.5, 0.5, 0}, 30));
  task.replan.enabled = true;
  natmo::SimulationOptions options = fast_options(10);
  natmo::ReplanOptions replan;
  replan.ik.seeds = 16;
  options.replanner = natmo::make_replanner(replan);
  const natmo::RunResult result = run(model, task, options);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kNoIkSolution);
  REQUIRE(result.stalls.size() == 1);
  CHECK(result.stalls[0].diagnosis.kind == natmo::StallClass::kSingularity);
  REQUIRE(result.replans.size() == 1);
  CHECK(result.replans[0].outcome == natmo::ir::ReplanOutcome::kNoIkSolution);
  CHECK(result.replans[0].ik_solutions == 0);
  CHECK_FALSE(result.failure.empty());
}

TEST_CASE("start_in_collision: the stalled state is inside the margin") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  natmo::SimulationOptions options = fast_options(10);
  // The arm rests a few cm from the ball: a 30 cm clearance cannot hold,
  // and no step away from the stalled configuration is allowed.
  natmo::ReplanOptions replan;
  replan.margin = 0.3;
  replan.start_search_radius = 0.0;
  options.replanner = natmo::make_replanner(replan);
  const natmo::RunResult result = run(model, task, options);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStartInCollision);
  REQUIRE(result.replans.size() == 1);
  CHECK(result.replans[0].outcome ==
        natmo::ir::ReplanOutcome::kStartInCollision);
  CHECK(result.failure.find("ball") != std::string::npos);
  CHECK(result.failure.find("no valid configuration within 0 rad") !=
        std::string::npos);
}

TEST_CASE("an invalid stalled state: the plan starts a short step away") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  natmo::SimulationOptions options = fast_options(10);
  natmo::ReplanOptions replan;
  replan.margin = 0.3;  // as above, with the default search radius
  options.replanner = natmo::make_replanner(replan);
  const natmo::RunResult result = run(model, task, options);
  INFO(describe(result));
  REQUIRE_FALSE(result.replans.empty());
  const natmo::ReplanEvent& event = result.replans[0];
  CHECK(event.status == natmo::PlanStatus::kSolved);
  CHECK(event.start_offset > 0.0);
  CHECK(event.start_offset <= 0.2 * std::sqrt(2.0) + 1e-12);
  CHECK(event.message.find("is not valid") != std::string::npos);
  // The search is seeded: the same run finds the same start.
  const natmo::RunResult again = run(model, task, options);
  REQUIRE_FALSE(again.replans.empty());
  CHECK(again.replans[0].start_offset == event.start_offset);
}
