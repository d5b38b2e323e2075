// Replanning on stall: the moving attractor on its own, and stall ->
// replan -> converged runs and every failure status on the planar 2R arm.
#include <algorithm>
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

TEST_CASE("attractor laws: the task's goals replaced by one joint attractor") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = link2_trap(model);
  std::vector<int> term_of;
  const Eigen::Vector2d target(0.3, -0.2);
  const Eigen::Matrix2d k = Eigen::Vector2d(40, 30).asDiagonal();
  const Eigen::Matrix2d d = Eigen::Vector2d(4, 3).asDiagonal();
  const natmo::ir::Task copy =
      natmo::attractor_task(task, target, k, d, &term_of, 0.03);
  REQUIRE(copy.terms.size() == task.terms.size());  // goal out, attractor in
  REQUIRE(term_of.size() == copy.terms.size());
  CHECK(term_of.back() == -1);
  CHECK(copy.terms.back().potential.target == target);
  CHECK(copy.terms.back().potential.stiffness == k);
  CHECK(copy.damping == d);
  for (size_t i = 0; i + 1 < copy.terms.size(); ++i) {
    CHECK_FALSE(natmo::is_goal_term(copy.terms[i]));
    CHECK(copy.terms[i].name == task.terms[term_of[i]].name);
    if (copy.terms[i].potential.kind == natmo::ir::PotentialKind::kFiras) {
      CHECK(copy.terms[i].potential.rho0 <= 0.03);  // guarded at the margin
    }
  }
}

TEST_CASE("motion limits: a fraction of the model's, defaults without") {
  natmo::ArmModel model = natmo::builtin_robot("planar2r");
  model.joints[0].acceleration_limit = 6.0;
  model.joints[1].velocity_limit = 1e300;  // none published
  const Eigen::Vector2d q(0.2, 0.4);
  Eigen::VectorXd v, a;
  natmo::motion_limits(model, q, 0.5, v, a);
  REQUIRE(v.size() == 2);
  CHECK(v[0] == Approx(0.5 * 2.0));  // the URDF's velocity limit
  CHECK(v[1] == Approx(0.5 * natmo::kUnlimitedVelocity));
  CHECK(a[0] == Approx(0.5 * 6.0));
  // No acceleration limit: half the effort over the inertia, capped.
  natmo::ArmData data(model);
  const double m = natmo::mass_matrix(model, data, q)(1, 1);
  CHECK(a[1] ==
        Approx(0.5 * std::min(natmo::kUnlimitedAcceleration, 0.5 * 100.0 / m)));
}

namespace {

struct Tracked {
  bool arrived = false;
  double arrival = 0.0;
  double max_lag = 0.0;  // ||q - r|| while the path runs
  Eigen::Vector2d peak_speed = Eigen::Vector2d::Zero();
  Eigen::Vector2d peak_acceleration = Eigen::Vector2d::Zero();
  Eigen::Vector2d final_q = Eigen::Vector2d::Zero();
};

// Semi-implicit Euler on the exact plant, control at every step, in the
// simulator's order: the command from the reference set at the last
// sample, then the follower's update for the next one.
Tracked track(const natmo::ArmModel& model, natmo::PathFollower& follower,
              Eigen::VectorXd q, double dt, int steps) {
  Tracked out;
  natmo::ArmData data(model);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(2);
  for (int step = 0; step <= steps; ++step) {
    const double t = step * dt;
    const Eigen::VectorXd tau = follower.law().torque(q, qd);
    if (follower.clock() < follower.timing().duration()) {
      out.max_lag = std::max(out.max_lag, (q - follower.reference()).norm());
    }
    const natmo::PathFollower::Step result = follower.update(t, q, qd);
    REQUIRE(result != natmo::PathFollower::Step::kStalled);
    if (result == natmo::PathFollower::Step::kArrived) {
      out.arrived = true;
      out.arrival = t;
      break;
    }
    const Eigen::VectorXd qdd =
        natmo::forward_dynamics(model, data, q, qd, tau);
    out.peak_acceleration = out.peak_acceleration.cwiseMax(qdd.cwiseAbs());
    qd += dt * qdd;
    q += dt * qd;
    out.peak_speed = out.peak_speed.cwiseMax(qd.cwiseAbs());
  }
  out.final_q = q;
  return out;
}

}  // namespace

TEST_CASE("a moving attractor tracks a timed path within the limits") {
  natmo::ArmModel model = natmo::builtin_robot("planar2r");
  for (auto& joint : model.joints) joint.acceleration_limit = 8.0;
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 8);
  task.terms.push_back(sim_test::point_goal(model, {1.2, 1.2, 0}, 30));
  const std::vector<Eigen::VectorXd> path = {
      Eigen::Vector2d(0, 0), Eigen::Vector2d(0.6, 0.4),
      Eigen::Vector2d(1.0, -0.6), Eigen::Vector2d(0.2, 0.8),
      Eigen::Vector2d(-0.4, 1.2)};
  natmo::PathFollowOptions options;
  const double dt = 1e-3;
  natmo::PathFollower follower(model, task, path, 3, options, 0.0, dt);
  CHECK(follower.mode() == "plan 3");
  const double duration = follower.timing().duration();
  // The time-optimal time of the straight pieces alone bounds it below.
  double straight = 0.0;
  Eigen::VectorXd v, a;
  natmo::motion_limits(model, path[0], options.limit_fraction, v, a);
  for (size_t k = 1; k < path.size(); ++k)
    straight += natmo::straight_line_time(path[k - 1], path[k], v, a);
  CHECK(duration > 0.5 * straight);

  const Tracked run = track(model, follower, path[0], dt, 20000);
  REQUIRE(run.arrived);
  CHECK((run.final_q - path.back()).norm() < options.final_distance);
  // It arrives soon after the attractor does: the feedforward carries the
  // inertia, the feedback only the remainder.
  CHECK(run.arrival > duration);
  CHECK(run.arrival < duration + 1.0);
  CHECK(run.max_lag < options.lag_slow);
  // The path is timed at 95 % of the limits; the tracking stays inside them.
  for (int j = 0; j < 2; ++j) {
    CHECK(run.peak_speed[j] <= model.joints[j].velocity_limit);
    CHECK(run.peak_acceleration[j] <= model.joints[j].acceleration_limit);
    CHECK(run.peak_speed[j] > 0.5 * v[j]);  // and uses them
  }
}

TEST_CASE("a path the arm cannot follow stalls the plan") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 8);
  const std::vector<Eigen::VectorXd> path = {Eigen::Vector2d(0, 0),
                                             Eigen::Vector2d(1.0, 0.5)};
  natmo::PathFollowOptions options;
  options.hold_timeout = 0.5;
  natmo::PathFollower follower(model, task, path, 1, options, 0.0, 1e-3);
  // The arm held still at the start: the clock runs until the attractor is
  // lag_stop ahead, then waits; held that long, the plan has stalled.
  const Eigen::Vector2d q(0, 0), qd(0, 0);
  natmo::PathFollower::Step step = natmo::PathFollower::Step::kFollowing;
  double t = 0.0;
  for (; t < 5.0 && step == natmo::PathFollower::Step::kFollowing; t += 1e-3)
    step = follower.update(t, q, qd);
  REQUIRE(step == natmo::PathFollower::Step::kStalled);
  CHECK(t > options.hold_timeout);
  CHECK(t < options.hold_timeout + 1.0);
  CHECK(follower.clock() < follower.timing().duration());
  CHECK((follower.reference() - q).norm() <= options.lag_stop + 1e-3);
  CHECK(follower.stall_reason().find("held") != std::string::npos);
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
  // The modes: the task's law, the plan, and the task's law again unless the
  // run converged on the plan's last sample.
  REQUIRE(modes.size() >= 2);
  REQUIRE(modes.size() <= 3);
  CHECK(modes[0] == "law");
  CHECK(modes[1] == "plan 1");
  if (modes.size() == 3) CHECK(modes[2] == "law");
  CHECK(replan.path_duration > 0.0);
  CHECK((result.final_q - Eigen::Vector2d(0.0, 1.5)).norm() < 1e-2);
}

TEST_CASE("the row where the mode changes holds the new law's command") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  natmo::SimulationOptions options = fast_options(40);
  options.goal_influence_cap = 0.0;     // the task's law exactly as written
  options.stop_at_convergence = false;  // past the plan's end, to the law
  options.duration = 15.0;
  // The task's own law, to recompute the command of a logged row.
  natmo::Law task_law(model, task);
  task_law.set_scaled_saturation(options.scaled_saturation);
  struct Row {
    std::string mode;
    Eigen::VectorXd q, qd, tau;
    double potential;
  };
  std::vector<Row> switches;  // the first row of each mode
  std::string previous;
  natmo::Simulator sim(model, task, options);
  const natmo::RunResult result = sim.run([&](const natmo::Sample& s) {
    if (std::string(s.mode) != previous) {
      switches.push_back({std::string(s.mode), s.q, s.qd, s.tau, s.potential});
      previous = s.mode;
    }
    return true;
  });
  INFO(describe(result));
  REQUIRE(result.replans.size() == 1);
  REQUIRE(switches.size() == 3);
  CHECK(switches[1].mode == "plan 1");
  CHECK(switches[2].mode == "law");
  // Into the plan: the attractor law's potential (no goal term), not the
  // task's (at the stall both commands are about g(q)).
  const Row& into = switches[1];
  task_law.torque(into.q, into.qd);
  CHECK(into.potential < 0.5 * task_law.potential());
  // Back to the law: its command on that row already.
  const Row& back = switches[2];
  const Eigen::VectorXd back_tau = task_law.torque(back.q, back.qd);
  CHECK((back.tau - back_tau).norm() <= 1e-9 * (1.0 + back_tau.norm()));
  CHECK(back.potential == Approx(task_law.potential()).margin(1e-12));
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
  // No arm tracks this closely: each plan's clock is held, and it stalls.
  options.follow.lag_slow = 1e-6;
  options.follow.lag_stop = 2e-6;
  options.follow.hold_timeout = 0.02;
  const natmo::RunResult result = run(model, task, options);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kFailed);
  REQUIRE(result.replans.size() == 2);
  for (const natmo::ReplanEvent& p : result.replans) {
    CHECK(p.outcome == natmo::ir::ReplanOutcome::kStalled);
    CHECK(p.message.find("held") != std::string::npos);
  }
  CHECK(result.replans[1].cause == natmo::StallClass::kUnclassified);
  CHECK(result.failure.find("after 2 replans") != std::string::npos);
}

TEST_CASE("failed at once: the plan's end lies inside an obstacle's barrier") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // A tip goal at q = (0, 1.5) with a ball 0.23 m beside it: every
  // configuration at the goal has link 2 inside the ball's 15 cm influence,
  // so the task's law holds the arm off it. With 0.01 mm to converge, the
  // arm slides off the plan's end and stalls beside it.
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 10);
  task.terms.push_back(
      sim_test::point_goal(model, {1.0 + std::cos(1.5), std::sin(1.5), 0}, 10));
  task.objects.push_back(sim_test::sphere("ball", {1.30, 1.0, 0}, 0.1));
  sim_test::add_avoid(task, model, 2.0, 0.15);
  task.replan.enabled = true;
  task.replan.planner = natmo::ir::Planner::kRrtConnect;
  task.replan.attempts = 3;
  natmo::ir::Expectation converged;
  converged.kind = natmo::ir::ExpectKind::kConverged;
  converged.tolerance = 1e-5;
  task.expectations.push_back(converged);
  natmo::SimulationOptions options = fast_options(40);
  natmo::ReplanOptions budget;
  budget.check_budget = 100000;  // not the machine's load
  options.replanner = natmo::make_replanner(budget);
  const natmo::RunResult result = run(model, task, options);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kFailed);
  // One plan, not the same plan until the attempts run out.
  REQUIRE(result.replans.size() == 1);
  const natmo::ReplanEvent& plan = result.replans[0];
  CHECK(plan.outcome == natmo::ir::ReplanOutcome::kReached);
  CHECK(plan.end_barrier > 0.0);
  CHECK(plan.end_barrier_object == 0);
  CHECK(plan.message.find("inside the influence of object 'ball'") !=
        std::string::npos);
  CHECK(result.failure.find("lies inside the influence of object 'ball'") !=
        std::string::npos);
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

// ---- `on stall replan ahead` ----

TEST_CASE(
    "plan_from_stall: a path that skips the ball between two checks is planned again") {
  // At a coarse motion check step the planner can step link 2 across the
  // ball; the finer check of the path (a third of the step, half the
  // margin) finds that, and the path is planned again at the finer step.
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  natmo::ReplanOptions options;
  options.resolution = 0.9;
  const double step = options.resolution / 3.0;
  int planned_again = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const natmo::ReplanPlan plan =
        natmo::plan_from_stall(model, task, Eigen::Vector2d(0.0, 0.0),
                               task.replan, options, seed, seed);
    INFO("seed " << seed << ": " << plan.message);
    REQUIRE(plan.status == natmo::PlanStatus::kSolved);
    natmo::CollisionCheckOptions half;
    half.margin = 0.5 * plan.margin;
    natmo::CollisionChecker checker(model, task.objects, half);
    for (std::size_t k = 1; k < plan.path.size(); ++k) {
      const Eigen::VectorXd& a = plan.path[k - 1];
      const Eigen::VectorXd& b = plan.path[k];
      const int pieces =
          std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
      for (int i = 0; i <= pieces; ++i)
        CHECK(checker.valid(a + (static_cast<double>(i) / pieces) * (b - a)));
    }
    if (plan.fine_replan) ++planned_again;
  }
  CHECK(planned_again > 0);  // the coarse step did skip the ball
}

TEST_CASE("check_segment: a blocked and a clear straight segment") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = link2_trap(model);
  natmo::ReplanOptions options;
  const auto replanner = natmo::make_replanner(options);
  const Eigen::VectorXd start = Eigen::Vector2d(0.0, 0.0);
  // Link 2 swings through the ball on the way to q2 = 1.5 rad.
  const natmo::SegmentCheck blocked =
      replanner->check_segment(model, task, start, Eigen::Vector2d(0.0, 1.5));
  CHECK_FALSE(blocked.valid);
  CHECK(blocked.fraction > 0.0);
  CHECK(blocked.fraction < 0.75 / 1.5);  // before the ball's centre
  REQUIRE(blocked.q_blocked.size() == 2);
  CHECK(blocked.q_blocked[0] == Approx(0.0));
  CHECK(blocked.q_blocked[1] == Approx(1.5 * blocked.fraction));
  CHECK(blocked.contact.find("ball") != std::string::npos);
  CHECK(blocked.margin > 0.0);  // raised towards the start's clearance
  CHECK(blocked.margin <= 0.5 * 0.15 + 1e-12);
  // The checked configurations stop at the first invalid one.
  CHECK(blocked.checked ==
        1 + static_cast<int>(std::lround(blocked.fraction * 50)));
  // Swinging the other way: clear, every configuration checked (1.5 rad at
  // 0.03 rad steps, both ends).
  const natmo::SegmentCheck clear =
      replanner->check_segment(model, task, start, Eigen::Vector2d(0.0, -1.5));
  CHECK(clear.valid);
  CHECK(clear.checked == 51);
  CHECK(clear.contact.empty());
  // The same validity as the planner's: a margin wider than the ball's
  // distance from the clear segment blocks it too.
  natmo::ReplanOptions wide = options;
  wide.margin = 2.0;
  const natmo::SegmentCheck inside = natmo::check_straight_segment(
      model, task, start, Eigen::Vector2d(0.0, -1.5), wide);
  CHECK_FALSE(inside.valid);
  CHECK(inside.contact.find("ball") != std::string::npos);
  CHECK(natmo::check_straight_segment(model, task, start,
                                      Eigen::Vector2d(0.0, -1.5), options)
            .valid);
  // Outside the joint limits (+-pi): not valid for the planner either.
  natmo::ir::Task free = sim_test::make_task(model, Eigen::Vector2d(0, 0), 10);
  free.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.0, 1.5), 10));
  const natmo::SegmentCheck beyond = replanner->check_segment(
      model, free, Eigen::Vector2d(3.0, 0.0), Eigen::Vector2d(3.5, 0.0));
  CHECK_FALSE(beyond.valid);
  CHECK(beyond.fraction > 0.0);
  CHECK(beyond.q_blocked[0] > M_PI);
}

TEST_CASE("replan ahead: a blocked straight path plans at t = 0") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = link2_trap(model);
  task.replan.ahead = true;
  std::vector<std::string> modes;
  const natmo::RunResult result = run(model, task, fast_options(40), &modes);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kConverged);
  CHECK(result.stalls.empty());  // no stall: planned before any
  REQUIRE(result.replans.size() == 1);
  const natmo::ReplanEvent& replan = result.replans[0];
  CHECK(replan.index == 1);
  CHECK(replan.t == 0.0);
  CHECK(replan.cause == natmo::StallClass::kBlocked);
  CHECK(replan.status == natmo::PlanStatus::kSolved);
  CHECK(replan.outcome == natmo::ir::ReplanOutcome::kReached);
  CHECK(replan.message.find("the straight path to the goal is blocked") !=
        std::string::npos);
  CHECK(replan.message.find("ball") != std::string::npos);
  REQUIRE_FALSE(modes.empty());
  CHECK(modes[0] == "plan 1");
  CHECK(result.collisions.empty());
  CHECK((result.final_q - Eigen::Vector2d(0.0, 1.5)).norm() < 1e-2);
  // Sooner than stalling first and then replanning.
  const natmo::RunResult late = run(model, link2_trap(model), fast_options(40));
  INFO(describe(late));
  REQUIRE(late.status == RunStatus::kConverged);
  REQUIRE(result.time_to_converge);
  REQUIRE(late.time_to_converge);
  CHECK(*result.time_to_converge < *late.time_to_converge);
}

TEST_CASE("replan ahead: a clear straight path runs as without") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  SECTION("no ball") {
    natmo::ir::Task task =
        sim_test::make_task(model, Eigen::Vector2d(0, 0), 10);
    task.terms.push_back(
        sim_test::joint_goal(model, Eigen::Vector2d(0.0, 1.5), 10));
    task.replan.enabled = true;
    task.replan.ahead = true;
    const natmo::RunResult result = run(model, task, fast_options(20));
    INFO(describe(result));
    CHECK(result.status == RunStatus::kConverged);
    CHECK(result.replans.empty());
    CHECK(result.stalls.empty());
  }
  SECTION("the ball out of the way") {
    natmo::ir::Task task = link2_trap(model);
    task.replan.ahead = true;
    task.objects[0] = sim_test::sphere(
        "ball", {1.0 + 0.6 * std::cos(-0.75), 0.6 * std::sin(-0.75), 0}, 0.1);
    const natmo::RunResult result = run(model, task, fast_options(20));
    INFO(describe(result));
    CHECK(result.status == RunStatus::kConverged);
    CHECK(result.replans.empty());
    CHECK(result.collisions.empty());
  }
  SECTION("a task-space goal: nothing to check, natural motion first") {
    natmo::ir::Task task = link2_trap(model);
    task.replan.ahead = true;
    const Eigen::Vector3d tip(1.0 + std::cos(1.5), std::sin(1.5), 0.0);
    task.terms.erase(std::remove_if(task.terms.begin(), task.terms.end(),
                                    natmo::is_goal_term),
                     task.terms.end());
    task.terms.push_back(sim_test::point_goal(model, tip, 10));
    const natmo::RunResult result = run(model, task, fast_options(40));
    INFO(describe(result));
    for (const natmo::ReplanEvent& p : result.replans) {
      CHECK(p.t > 0.0);
      CHECK(p.cause != natmo::StallClass::kBlocked);
    }
  }
}
