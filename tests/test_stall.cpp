// Stall detection and classification: the window logic, and each class
// reproduced by a small scene on the planar 2R arm (and the panda).
#include <catch2/catch.hpp>
#include <cmath>

#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/simulation.hpp"
#include "natmo/runtime/stall.hpp"
#include "sim_test_tasks.hpp"

namespace {

using natmo::RunStatus;
using natmo::StallClass;

natmo::RunResult run_task(const natmo::ArmModel& model,
                          const natmo::ir::Task& task, double duration = 20.0) {
  natmo::SimulationOptions options;
  options.duration = duration;
  // The stall classes of the potentials as written: no influence caps.
  options.goal_influence_cap = 0.0;
  natmo::Simulator sim(model, task, options);
  return sim.run();
}

std::string describe(const natmo::RunResult& r) {
  std::string out = std::string(natmo::to_string(r.status)) + " at " +
                    std::to_string(r.end_time);
  for (const auto& s : r.stalls) {
    out += "; stall " + std::string(natmo::to_string(s.diagnosis.kind)) + ": " +
           s.diagnosis.reason;
  }
  return out;
}

}  // namespace

TEST_CASE("the stall window: slow, no progress, goal not met") {
  natmo::ir::StallSettings settings;
  settings.velocity = 1e-3;
  settings.window = 0.5;
  settings.progress = 1e-3;
  natmo::StallDetector detector(settings);
  const double dt = 1e-3;
  SECTION(
      "at rest with a constant potential: declared when the window closes") {
    int declared_at = -1;
    for (int k = 0; k <= 1000 && declared_at < 0; ++k) {
      if (detector.update(k * dt, 1e-4, 2.0, false)) declared_at = k;
    }
    CHECK(declared_at == 500);
    CHECK(detector.window_start() == 0.0);
    CHECK(detector.last_progress() == 0.0);
  }
  SECTION("slow but still making progress: not a stall") {
    bool declared = false;
    for (int k = 0; k <= 3000; ++k) {
      declared |=
          detector.update(k * dt, 5e-4, 2.0 * std::exp(-0.5 * k * dt), false);
    }
    CHECK_FALSE(declared);
  }
  SECTION("the goal met, or moving: not a stall") {
    bool declared = false;
    for (int k = 0; k <= 3000; ++k) {
      declared |= detector.update(k * dt, 1e-4, 2.0, true);
      declared |=
          detector.update(k * dt, k % 400 == 0 ? 1.0 : 1e-4, 2.0, false);
    }
    CHECK_FALSE(declared);
  }
}

TEST_CASE("goal errors and their tolerances") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 1.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.3, 0.4), 10));
  task.terms.push_back(
      sim_test::point_goal(model, Eigen::Vector3d(1.0, 1.0, 0.0), 10));
  task.terms.push_back(sim_test::barrier(model, 0.2, 0.1));  // not a goal
  natmo::GoalMonitor goals(model, task);
  REQUIRE(goals.errors().size() == 2);
  natmo::ArmData data(model);
  const Eigen::Vector2d q(0.0, 0.0);
  natmo::forward_kinematics(model, data, q);
  goals.update(data, q);
  CHECK(goals.errors()[0].error == Approx(0.5));  // ||(0.3, 0.4)||
  CHECK(goals.errors()[1].error ==
        Approx(std::sqrt(2.0)));  // tip (2,0) to (1,1)
  CHECK(goals.errors()[0].tolerance ==
        natmo::GoalMonitor::kDefaultAngleTolerance);
  CHECK(goals.errors()[1].tolerance ==
        natmo::GoalMonitor::kDefaultPointTolerance);
  CHECK(goals.errors()[1].unit() == "m");
  CHECK_FALSE(goals.all_met());

  natmo::ir::Expectation expect;
  expect.kind = natmo::ir::ExpectKind::kConverged;
  expect.tolerance = 0.6;
  task.expectations.push_back(expect);
  natmo::GoalMonitor loose(model, task);
  loose.update(data, q);
  CHECK(loose.errors()[0].met());
  CHECK_FALSE(loose.errors()[1].met());
}

TEST_CASE("a target out of reach: the arm ends stretched at the singularity") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.4, 0.9), 10.0);
  task.terms.push_back(
      sim_test::point_goal(model, Eigen::Vector3d(3.0, 0.5, 0.0), 50));
  const natmo::RunResult result = run_task(model, task);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  REQUIRE(result.stalls.size() == 1);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kSingularity);
  CHECK(d.goal == "tip_goal");
  CHECK(std::abs(result.final_q[1]) < 1e-2);  // stretched
  CHECK(std::atan2(std::sin(result.final_q[0]), std::cos(result.final_q[0])) ==
        Approx(std::atan2(0.5, 3.0)).margin(1e-2));  // pointing at the target
  CHECK(d.pull_ratio < 1e-2);
  CHECK(d.jacobian_min_singular_value < 1e-2);
  CHECK(d.task_gradient_norm ==
        Approx(50 * (std::hypot(3.0, 0.5) - 2.0)).epsilon(0.02));
  CHECK(d.hessian_min_eigenvalue > 0.0);
  CHECK(std::string(natmo::to_string(d.kind)) == "singularity");
}

TEST_CASE(
    "planar3r, redundant for a point: out of reach is still a singularity") {
  const natmo::ArmModel model = natmo::builtin_robot("planar3r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector3d(0.3, 0.6, -0.4), 10.0);
  task.terms.push_back(
      sim_test::point_goal(model, Eigen::Vector3d(-2.0, 3.0, 0.0), 30));
  const natmo::RunResult result = run_task(model, task, 30.0);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kSingularity);
  CHECK(std::abs(result.final_q[1]) + std::abs(result.final_q[2]) <
        2e-2);  // stretched
}

TEST_CASE("a goal behind an obstacle in line: a spurious local minimum") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // Joint 1 must swing to 1.5 rad, through a ball in the sweep of link 1
  // (the ball sits at 0.5 m from the base, at 0.75 rad).
  natmo::ir::Task task = sim_test::swing_through_ball(model);
  sim_test::add_avoid(task, model, 0.05, 0.15);
  const natmo::RunResult result = run_task(model, task);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  CHECK(result.collisions.empty());
  REQUIRE(result.stalls.size() == 1);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kLocalMinimum);
  CHECK(d.goal_gradient_norm > 1.0);  // the goal still pulls hard
  CHECK(d.total_gradient_norm < 0.05 * d.goal_gradient_norm);  // balanced
  CHECK(d.hessian_min_eigenvalue > 0.0);
  CHECK(result.final_q[0] < 0.75);  // in front of the ball
  CHECK(result.stalls[0].t > result.stalls[0].window_start);
}

TEST_CASE(
    "a task-space goal behind an obstacle in line: a spurious local minimum") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // The tip must swing from (2, 0) to 1.5 m at 1.4 rad; a ball at 0.45 m,
  // 0.7 rad lies on the way of link 1, which cannot go around it.
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0, 0.3), 10.0);
  task.terms.push_back(sim_test::point_goal(
      model, Eigen::Vector3d(1.5 * std::cos(1.4), 1.5 * std::sin(1.4), 0.0),
      30));
  task.objects.push_back(sim_test::sphere(
      "ball", {0.45 * std::cos(0.7), 0.45 * std::sin(0.7), 0}, 0.1));
  sim_test::add_avoid(task, model, 0.05, 0.15);
  const natmo::RunResult result = run_task(model, task);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  CHECK(result.collisions.empty());
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kLocalMinimum);
  CHECK(d.pull_ratio >
        0.1);  // not a singularity: the goal's pull reaches the joints
  CHECK(result.final_errors[0].error > 0.5);
}

TEST_CASE("a joint goal beyond the limit barrier: a joint-limit trap") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(2.0, 0.0), 10.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(3.5, 0.2), 10));
  task.terms.push_back(sim_test::barrier(model, 0.3, 0.2));
  const natmo::RunResult result = run_task(model, task);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  REQUIRE(result.stalls.size() == 1);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kJointLimit);
  CHECK(d.joint == 0);
  CHECK(d.joint_name == "joint1");
  CHECK(d.limit_distance > 0.0);
  CHECK(d.limit_distance < 0.3);
  CHECK(d.limit_distance == Approx(M_PI - result.final_q[0]).margin(1e-9));
  CHECK(d.goal_push == Approx(10 * (3.5 - result.final_q[0])).epsilon(1e-3));
  CHECK(result.final_q[1] ==
        Approx(0.2).margin(2e-3));  // the free joint converged
}

TEST_CASE("a joint goal beyond a hard stop: the stop holds it, a joint limit") {
  // No barrier: the plant's stop holds joint 1 at pi while the goal pulls it
  // on, so grad phi is not ~0 at rest. That is the stop, not a mismatch.
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(2.0, 0.0), 10.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(3.5, 0.2), 10));
  natmo::SimulationOptions options;
  options.duration = 20.0;
  options.goal_influence_cap = 0.0;
  options.plant.joint_stops = true;
  natmo::Simulator sim(model, task, options);
  const natmo::RunResult result = sim.run();
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  REQUIRE(result.stalls.size() == 1);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kJointLimit);
  CHECK(d.joint == 0);
  CHECK(d.limit_distance == Approx(0.0).margin(1e-12));
  CHECK(d.reason.find("rests on its upper limit") != std::string::npos);
  CHECK(result.final_q[0] == model.joints[0].upper);
  CHECK(result.final_q[1] == Approx(0.2).margin(2e-3));
}

TEST_CASE("stretched away from a target between base and tip: a saddle") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // At q = 0 the tip is at (2, 0); the target (1, 0) pulls straight along the
  // arm, so J^T f = 0, but bending either way lowers phi.
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0, 0), 10.0);
  task.terms.push_back(
      sim_test::point_goal(model, Eigen::Vector3d(1.0, 0.0, 0.0), 50));
  const natmo::RunResult result = run_task(model, task, 5.0);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kSaddle);
  CHECK(d.hessian_min_eigenvalue < 0.0);
  CHECK(d.hessian_max_eigenvalue > 0.0);
  // Analytically H = k [[2, 1], [1, 0]]: eigenvalues k (1 -+ sqrt 2).
  CHECK(d.hessian_min_eigenvalue ==
        Approx(50 * (1 - std::sqrt(2.0))).epsilon(1e-4));
  CHECK(d.hessian_max_eigenvalue ==
        Approx(50 * (1 + std::sqrt(2.0))).epsilon(1e-4));
  CHECK(result.stalls[0].t == Approx(0.5));
}

TEST_CASE("an unknown payload holds the arm off its goal: plant mismatch") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const Eigen::VectorXd start = sim_test::panda_start();
  natmo::ir::Task task = sim_test::make_task(model, start, 5.0);
  const Eigen::Vector3d tip = sim_test::tip_pose(model, start).translation();
  task.terms.push_back(
      sim_test::point_goal(model, tip + Eigen::Vector3d(0.1, 0, 0), 200));
  task.terms.push_back(sim_test::joint_goal(model, start, 1.0));
  task.terms.back().name = "posture";
  natmo::SimulationOptions options;
  options.duration = 20.0;
  options.plant.payload.mass = 2.0;
  natmo::Simulator sim(model, task, options);
  const natmo::RunResult result = sim.run();
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kPlantMismatch);
  CHECK(d.total_gradient_norm > 1.0);
}

TEST_CASE(
    "gravity the task does not compensate is named as what holds the arm") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(1.0, 0.0), 20.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.5, -0.5), 100));
  task.gravity = natmo::ir::GravityMode::kNone;
  const natmo::RunResult result = run_task(model, task, 10.0);
  INFO(describe(result));
  REQUIRE(result.status == RunStatus::kStalled);
  const natmo::StallDiagnosis& d = result.stalls[0].diagnosis;
  CHECK(d.kind == StallClass::kPlantMismatch);
  CHECK_THAT(d.reason, Catch::Contains("gravity holds it") &&
                           Catch::Contains("`gravity none`") &&
                           !Catch::Contains("an unknown payload"));
}

TEST_CASE("classifying a state at the goal says goal reached") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 1.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.3, 0.4), 10));
  natmo::Law law(model, task);
  natmo::GoalMonitor goals(model, task);
  const Eigen::Vector2d q(0.3, 0.4);
  law.evaluate(q);
  goals.update(law.data(), q);
  const natmo::StallDiagnosis d = natmo::classify_stall(law, goals, q);
  CHECK(d.kind == StallClass::kGoalReached);
  CHECK(d.hessian_min_eigenvalue == Approx(10).epsilon(1e-6));
}

TEST_CASE("a run with no goal converges when it settles") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(2.0, 0.0), 5.0);
  task.terms.push_back(
      sim_test::barrier(model, 1.5, 50.0));  // pushes away from the limit
  const natmo::RunResult result = run_task(model, task);
  INFO(describe(result));
  CHECK(result.status == RunStatus::kConverged);
  CHECK(result.stalls.empty());
  CHECK(result.final_q[0] < M_PI - 1.5 + 1e-2);
}

TEST_CASE("no-progress watch: a moving arm that gets nowhere has stalled") {
  natmo::ir::StallSettings settings;  // progress 1e-3, at rest below 1e-3
  const double dt = 1e-3;
  // Chattering: fast (1 rad/s), phi oscillating about a level it never
  // goes below.
  natmo::StallDetector chatter(settings, 3.0);
  double declared = -1.0;
  for (int k = 0; k <= 10000 && declared < 0; ++k) {
    const double t = k * dt;
    const double phi = 2.0 + 0.01 * std::abs(std::sin(40.0 * t));
    if (chatter.update(t, 1.0, phi, false)) declared = t;
  }
  CHECK(declared == Approx(3.0).margin(0.01));
  CHECK(chatter.last_was_no_progress());
  // Slow but steady progress (1% per 0.1 s): never a stall.
  natmo::StallDetector steady(settings, 3.0);
  bool stalled = false;
  for (int k = 0; k <= 10000; ++k) {
    const double t = k * dt;
    stalled = stalled || steady.update(t, 0.5, 5.0 * std::exp(-0.1 * t), false);
  }
  CHECK_FALSE(stalled);
  // Creeping (0.05 % of phi per second): a new low by the task's 0.1 %
  // every 2 s, so the no-progress watch is content, but no 1 % fall in 10 s:
  // the slow-progress watch declares a stall 10 s after its first low.
  natmo::StallDetector creep(settings, 3.0, 10.0, 0.01);
  declared = -1.0;
  for (int k = 0; k <= 30000 && declared < 0; ++k) {
    const double t = k * dt;
    if (creep.update(t, 0.01, 1.0 - 5e-4 * t, false)) declared = t;
  }
  CHECK(declared == Approx(10.0).margin(0.01));
  CHECK(creep.last_was_no_progress());
  natmo::StallDetector creep_unwatched(settings, 3.0, 0.0);
  for (int k = 0; k <= 30000; ++k) {
    stalled = stalled ||
              creep_unwatched.update(k * dt, 0.01, 1.0 - 5e-4 * k * dt, false);
  }
  CHECK_FALSE(stalled);  // without the slow-progress watch it creeps on
  // Steady exponential progress (time constant 10 s): never slow.
  natmo::StallDetector decay(settings, 3.0, 10.0, 0.01);
  for (int k = 0; k <= 30000; ++k) {
    stalled = stalled ||
              decay.update(k * dt, 0.5, 5.0 * std::exp(-0.1 * k * dt), false);
  }
  CHECK_FALSE(stalled);
  // Off (0 s): only the at-rest window declares stalls.
  natmo::StallDetector off(settings, 0.0);
  for (int k = 0; k <= 10000; ++k) {
    stalled = stalled || off.update(k * dt, 1.0, 2.0, false);
  }
  CHECK_FALSE(stalled);
  // Goals met: no stall, however long.
  natmo::StallDetector done(settings, 3.0);
  for (int k = 0; k <= 10000; ++k) {
    stalled = stalled || done.update(k * dt, 1.0, 2.0, true);
  }
  CHECK_FALSE(stalled);
}
