// The simulation's step loop does not allocate: the allocations of a run do
// not grow with its length. Global operator new and (on glibc) malloc are
// replaced by counting versions, so this test has its own executable.
#include <catch2/catch.hpp>
#include <cmath>

#include "counting_allocator.hpp"

#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/simulation.hpp"
#include "sim_test_tasks.hpp"

namespace {

long allocations_of_run(const natmo::ArmModel& model,
                        const natmo::ir::Task& task,
                        natmo::SimulationOptions options, double duration,
                        long* stop_hits = nullptr) {
  options.duration = duration;
  natmo::Simulator sim(model, task, options);
  g_allocations = 0;
  g_counting = true;
  const natmo::RunResult result = sim.run();
  g_counting = false;
  REQUIRE(result.status == natmo::RunStatus::kTimeout);
  if (stop_hits) *stop_hits = result.stop_hits;
  return g_allocations.load();
}

}  // namespace

TEST_CASE("the step loop does not allocate") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const Eigen::VectorXd start = sim_test::panda_start();
  natmo::ir::Task task = sim_test::make_task(model, start, 5.0);
  const Eigen::Isometry3d tip = sim_test::tip_pose(model, start);
  task.terms.push_back(sim_test::point_goal(
      model, tip.translation() + Eigen::Vector3d(0.1, 0, 0), 100));
  task.terms.push_back(sim_test::orientation_goal(model, tip.linear(), 5));
  task.terms.push_back(sim_test::barrier(model, 0.1, 0.5));
  // Spheres near the path, so that pairs are measured, not only culled.
  task.objects.push_back(sim_test::sphere(
      "ball", tip.translation() + Eigen::Vector3d(0.05, 0.2, 0), 0.05));
  task.objects.push_back(sim_test::sphere("far", {3, 0, 0}, 0.1));
  sim_test::add_avoid(task, model, 0.02, 0.1);

  natmo::SimulationOptions options;
  options.stop_at_convergence = false;
  options.stop_on_stall = false;
  SECTION("exact plant, RK4, zero-order hold") {}
  SECTION("friction, payload, noise, quantisation, delay") {
    options.plant.friction = true;
    options.plant.payload.mass = 0.5;
    options.plant.velocity_noise = 1e-3;
    options.plant.encoder_resolution = 1e-4;
    options.plant.delay = true;
  }
  SECTION("the limit governor") {
    task.on_limit = natmo::ir::LimitAction::kGovern;
  }
  SECTION("adaptive gravity under the governor, an unknown payload") {
    // The observer, the estimated model and the prediction-error fit.
    task.gravity = natmo::ir::GravityMode::kAdaptive;
    task.on_limit = natmo::ir::LimitAction::kGovern;
    options.plant.payload.mass = 2.0;
    options.plant.payload.com = Eigen::Vector3d(0.0, 0.01, 0.05);
  }
  SECTION("continuous control, semi-implicit Euler") {
    options.continuous_control = true;
    options.integrator = natmo::Integrator::kSemiImplicitEuler;
  }
  const long short_run = allocations_of_run(model, task, options, 0.2);
  const long long_run = allocations_of_run(model, task, options, 1.0);
  INFO("allocations: 0.2 s run " << short_run << ", 1 s run " << long_run);
  CHECK(short_run > 0);  // the counter counts (setup and the result allocate)
  CHECK(long_run == short_run);
}

TEST_CASE("the plant's hard stops do not allocate either") {
  // A goal beyond the shoulder's upper limit: the joint reaches its stop
  // at about 0.12 s (an impact) and is held there for the rest of the run.
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const double upper = model.joints[0].upper;
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(upper - 0.01, 0.0), 5.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(upper + 0.5, 0.3), 50));
  natmo::SimulationOptions options;
  options.stop_at_convergence = false;
  options.stop_on_stall = false;
  options.plant.joint_stops = true;
  long short_hits = 0, long_hits = 0;
  const long short_run =
      allocations_of_run(model, task, options, 0.2, &short_hits);
  const long long_run =
      allocations_of_run(model, task, options, 1.0, &long_hits);
  INFO("allocations: 0.2 s run " << short_run << ", 1 s run " << long_run
                                 << "; stop hits " << short_hits << ", "
                                 << long_hits);
  CHECK(short_hits > 50);                // it arrives at about 0.12 s
  CHECK(long_hits == short_hits + 800);  // and stays held at every step
  CHECK(short_run > 0);
  CHECK(long_run == short_run);
}

TEST_CASE("the law's online updates do not allocate") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const Eigen::VectorXd start = sim_test::panda_start();
  natmo::ir::Task task = sim_test::make_task(model, start, 5.0);
  const Eigen::Isometry3d tip = sim_test::tip_pose(model, start);
  task.terms.push_back(sim_test::joint_goal(model, start, 10));
  task.terms.push_back(sim_test::point_goal(model, tip.translation(), 100));
  task.terms.push_back(sim_test::orientation_goal(model, tip.linear(), 5));
  task.objects.push_back(sim_test::sphere(
      "ball", tip.translation() + Eigen::Vector3d(0.05, 0.2, 0), 0.05));
  sim_test::add_avoid(task, model, 0.02, 0.1);
  natmo::Law law(model, task);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(model.dof());
  Eigen::VectorXd joint_target = start;
  Eigen::Isometry3d pose = task.objects[0].pose;
  const int joint_goal = law.term_index("joint_goal");
  const int point_goal = law.term_index("tip_goal");
  const int orientation = law.term_index("tip_orientation");
  REQUIRE(joint_goal >= 0);
  REQUIRE(point_goal >= 0);
  REQUIRE(orientation >= 0);
  law.torque(start, qd);
  g_allocations = 0;
  g_counting = true;
  double sum = 0.0;
  for (int step = 0; step < 100; ++step) {
    pose.translation().y() -= 1e-3;  // the ball comes closer
    law.set_object_pose(0, pose);
    joint_target[0] += 1e-3;
    law.set_goal_target(joint_goal, joint_target);
    law.set_goal_target(point_goal, tip.translation());
    law.set_goal_rotation(orientation, tip.linear());
    sum += law.torque(start, qd).sum();
  }
  g_counting = false;
  CHECK(g_allocations.load() == 0);
  CHECK(std::isfinite(sum));
  CHECK(law.measured_pairs() > 0);  // the ball is in reach: pairs measured
}
