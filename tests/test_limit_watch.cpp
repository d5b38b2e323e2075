// The limit watch (runtime/limit_watch.hpp), the limit_exceeded status and
// `on limit`, `expect within limits`, and the analysis's joint-speed
// estimate against simulated peaks.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "analysis_fixture.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/limit_watch.hpp"
#include "natmo/runtime/simulation.hpp"
#include "sim_test_tasks.hpp"

namespace {

using natmo::LimitKind;
using natmo::RunStatus;
using natmo::SimulationOptions;
using natmo::Simulator;

// Every control sample's qd and tau.
struct Recorder : natmo::RunObserver {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> qd, tau;
  void on_sample(const natmo::Sample& s) override {
    t.push_back(s.t);
    qd.push_back(s.qd);
    tau.push_back(s.tau);
  }
};

// planar2r (velocity limits 2 rad/s) sent 0.8 rad on each joint by a stiff
// joint goal: its speed passes 2 rad/s.
natmo::ir::Task fast_task(const natmo::ArmModel& model) {
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.0, 0.0), 6.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.8, -0.8), 60.0));
  task.on_limit = natmo::ir::LimitAction::kStop;
  return task;
}

natmo::ArmModel planar_with_accelerations() {
  natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::set_acceleration_limits(model, {30.0, 40.0});
  return model;
}

}  // namespace

TEST_CASE(
    "limit watch: peaks are the maxima over the samples, ratios and the first violation") {
  natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::set_acceleration_limits(model, {10.0, 10.0});
  model.joints[1].effort_limit = 1e300;  // no effort limit on joint 2
  natmo::LimitWatch watch(model);
  watch.step(0.0, Eigen::Vector2d(4.0, -12.0));  // joint 2 beyond 10
  CHECK_FALSE(watch.sample(0.001, Eigen::Vector2d(1.0, -0.5),
                           Eigen::Vector2d(20.0, 5.0)));
  watch.step(0.001, Eigen::Vector2d(-6.0, 2.0));
  CHECK(watch.sample(0.002, Eigen::Vector2d(-2.5, 0.25),
                     Eigen::Vector2d(-40.0, 500.0)));
  CHECK(watch.last_velocity_violation().joint == 0);
  CHECK(watch.last_velocity_violation().value == 2.5);
  const natmo::LimitReport r = watch.report();
  CHECK(r.velocity.peak[0] == 2.5);
  CHECK(r.velocity.peak[1] == 0.5);
  CHECK(r.velocity.ratio[0] == Approx(1.25));
  CHECK(r.velocity.max_joint == 0);
  CHECK(r.velocity.violation_samples == 1);
  CHECK(r.acceleration.peak[0] == 6.0);
  CHECK(r.acceleration.peak[1] == 12.0);
  CHECK(r.acceleration.max_ratio == Approx(1.2));
  CHECK(r.acceleration.max_joint == 1);
  CHECK(r.acceleration.violation_samples == 1);
  CHECK(r.effort.peak[1] == 500.0);
  CHECK(r.effort.ratio[1] == 0.0);  // no limit: ratio 0
  CHECK(r.effort.max_joint == 0);
  CHECK(r.effort.max_ratio == Approx(0.4));
  CHECK(r.effort.within());
  CHECK_FALSE(r.within());
  REQUIRE(r.first_violation);
  CHECK(r.first_violation->kind == LimitKind::kAcceleration);
  CHECK(r.first_violation->t == 0.0);
  CHECK(r.first_violation->joint == 1);
  CHECK(r.first_violation->joint_name == "joint2");
  watch.reset();
  CHECK(watch.report().within());
  CHECK(watch.report().velocity.peak.isZero(0.0));
}

TEST_CASE(
    "limit watch in a run: the peaks are the maxima of the logged samples") {
  const natmo::ArmModel model = planar_with_accelerations();
  natmo::ir::Task task = fast_task(model);
  task.on_limit = natmo::ir::LimitAction::kReport;
  Recorder recorder;
  Simulator sim(model, task);
  const natmo::RunResult r = sim.run(&recorder);
  CHECK(r.status == RunStatus::kConverged);
  REQUIRE(!recorder.qd.empty());
  Eigen::Vector2d peak_qd = Eigen::Vector2d::Zero(),
                  peak_tau = Eigen::Vector2d::Zero();
  long beyond = 0;
  double first = -1.0;
  for (std::size_t k = 0; k < recorder.qd.size(); ++k) {
    peak_qd = peak_qd.cwiseMax(recorder.qd[k].cwiseAbs());
    peak_tau = peak_tau.cwiseMax(recorder.tau[k].cwiseAbs());
    if ((recorder.qd[k].cwiseAbs().array() > 2.0).any()) {
      ++beyond;
      if (first < 0) first = recorder.t[k];
    }
  }
  CHECK(r.limits.velocity.peak[0] == peak_qd[0]);
  CHECK(r.limits.velocity.peak[1] == peak_qd[1]);
  CHECK(r.limits.effort.peak[0] == peak_tau[0]);
  CHECK(r.limits.effort.peak[1] == peak_tau[1]);
  CHECK(r.limits.velocity.violation_samples == beyond);
  REQUIRE(beyond > 0);  // the task is written to exceed 2 rad/s
  CHECK(r.limits.velocity.max_ratio == Approx(peak_qd.maxCoeff() / 2.0));
  // The acceleration is the plant's, never a finite difference: at rest at
  // t = 0 under the first command it is M^-1 (tau - g + ...) != 0.
  CHECK(r.limits.acceleration.peak.maxCoeff() > 0.0);
  CHECK(r.limits.acceleration.limit[1] == 40.0);
  // Within the effort limits: the law saturates at them.
  CHECK(r.limits.effort.within());
  CHECK((r.limits.effort.peak.array() <= 100.0 + 1e-9).all());
}

TEST_CASE(
    "on limit stop: a run ends limit_exceeded at the first sample beyond") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = fast_task(model);
  Recorder recorder;
  Simulator sim(model, task);
  const natmo::RunResult r = sim.run(&recorder);
  REQUIRE(r.status == RunStatus::kLimitExceeded);
  REQUIRE(r.limits.first_violation);
  const natmo::LimitViolation& v = *r.limits.first_violation;
  CHECK(v.kind == LimitKind::kVelocity);
  CHECK(v.limit == 2.0);
  CHECK(v.value > 2.0);
  CHECK(r.end_time == v.t);
  CHECK(r.limits.velocity.violation_samples == 1);
  CHECK_THAT(r.failure, Catch::Contains("beyond its velocity limit 2 rad/s"));
  // Every logged sample before the last is within the limit, the last not.
  REQUIRE(recorder.qd.size() >= 2);
  for (std::size_t k = 0; k + 1 < recorder.qd.size(); ++k)
    CHECK((recorder.qd[k].cwiseAbs().array() <= 2.0).all());
  CHECK((recorder.qd.back().cwiseAbs().array() > 2.0).any());
  CHECK(recorder.t.back() == v.t);

  // Switched off, by the options or by the task: it converges, and the
  // violation is reported.
  SimulationOptions report;
  report.on_limit = natmo::ir::LimitAction::kReport;
  const natmo::RunResult off = Simulator(model, task, report).run();
  CHECK(off.status == RunStatus::kConverged);
  CHECK(off.limits.velocity.violation_samples > 0);
  REQUIRE(off.limits.first_violation);
  CHECK(off.limits.first_violation->t == v.t);
  natmo::ir::Task reporting = task;
  reporting.on_limit = natmo::ir::LimitAction::kReport;
  CHECK(Simulator(model, reporting).run().status == RunStatus::kConverged);
  // And the options can switch it on for a task that reports.
  SimulationOptions stop;
  stop.on_limit = natmo::ir::LimitAction::kStop;
  CHECK(Simulator(model, reporting, stop).run().status ==
        RunStatus::kLimitExceeded);
}

TEST_CASE(
    "on limit govern: a task too fast for the limits stays within them and converges") {
  const natmo::ArmModel model = planar_with_accelerations();
  natmo::ir::Task task = fast_task(model);
  SimulationOptions o;
  o.duration = 15.0;
  task.on_limit = natmo::ir::LimitAction::kReport;
  const natmo::RunResult reported = Simulator(model, task, o).run();
  INFO("reported: velocity " << reported.limits.velocity.max_ratio
                             << ", acceleration "
                             << reported.limits.acceleration.max_ratio);
  REQUIRE_FALSE(reported.limits.within());  // the task is too fast
  CHECK(reported.governed_samples == 0);

  task.on_limit = natmo::ir::LimitAction::kGovern;
  const natmo::RunResult governed = Simulator(model, task, o).run();
  INFO("governed: velocity " << governed.limits.velocity.max_ratio
                             << ", acceleration "
                             << governed.limits.acceleration.max_ratio);
  CHECK(governed.status == RunStatus::kConverged);
  CHECK(governed.limits.within());
  CHECK(governed.governed_samples > 0);
  // At the governor's fraction of each limit, and the limits are used.
  const double fraction = o.governor_fraction;
  // (up to the change of the dynamics within one step)
  CHECK(governed.limits.velocity.max_ratio <= fraction + 1e-4);
  CHECK(governed.limits.acceleration.max_ratio <= fraction + 1e-4);
  CHECK(governed.limits.velocity.max_ratio > 0.9 * fraction);
}

TEST_CASE(
    "on limit govern: a joint driven at its position limit brakes within the limits") {
  // The goal lies 0.5 rad beyond the shoulder's upper limit: ungoverned the
  // joint hits its hard stop at speed (the impact throws the elbow past its
  // velocity limit); governed it brakes within its limits and comes to rest
  // on the stop.
  natmo::ArmModel model = planar_with_accelerations();
  model.joints[0].upper = 0.6;
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.0, 0.0), 8.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(1.1, 0.3), 40.0));
  SimulationOptions o;
  o.duration = 4.0;
  o.stop_at_convergence = false;
  o.stop_on_stall = false;
  o.plant.joint_stops = true;
  task.on_limit = natmo::ir::LimitAction::kReport;
  const natmo::RunResult hit = Simulator(model, task, o).run();
  INFO("ungoverned: stop hits " << hit.stop_hits << ", peak speed ratio "
                                << hit.limits.velocity.max_ratio);
  REQUIRE(hit.stop_hits > 0);
  task.on_limit = natmo::ir::LimitAction::kGovern;
  const natmo::RunResult braked = Simulator(model, task, o).run();
  INFO("governed: stop hits "
       << braked.stop_hits << ", peak acceleration ratio "
       << braked.limits.acceleration.max_ratio << ", peak speed ratio "
       << braked.limits.velocity.max_ratio << ", status "
       << natmo::to_string(braked.status) << ", failure " << braked.failure
       << ", final q " << braked.final_q.transpose());
  CHECK(braked.limits.within());
  CHECK(braked.final_q[0] <= 0.6 + 1e-9);
  CHECK(braked.final_q[0] > 0.6 - 1e-3);
  // The elbow settles near its goal (a 0.03 rad offset remains while the
  // shoulder is pressed on its stop).
  CHECK(std::abs(braked.final_q[1] - 0.3) < 0.05);
}

TEST_CASE(
    "on limit govern: a barrier met at speed at the effort limits names them") {
  // planar2r (velocity limits 2 rad/s, effort 100 N m) swings at its speed
  // limit into a stiff barrier: the push saturates both joints, and what the
  // effort leaves cannot brake the shoulder, which the elbow's braking throws
  // past its limit. The message blames the effort, not a model mismatch
  // (the plant here is the model).
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.0, 0.0), 10.0);
  task.terms.push_back(sim_test::point_goal(
      model, {1.0 + std::cos(1.5), std::sin(1.5), 0}, 50.0));
  task.objects.push_back(sim_test::sphere("ball", {1.30, 1.0, 0}, 0.1));
  sim_test::add_avoid(task, model, 2.0, 0.15);
  task.on_limit = natmo::ir::LimitAction::kGovern;
  SimulationOptions o;
  o.duration = 2.0;
  const natmo::RunResult r = Simulator(model, task, o).run();
  INFO(natmo::to_string(r.status) << ": " << r.failure);
  REQUIRE(r.status == RunStatus::kLimitExceeded);
  CHECK(r.saturated_samples > 0);
  CHECK_THAT(r.failure, Catch::Contains("the command is at the effort limits"));
  CHECK_THAT(r.failure, !Catch::Contains("not the plant's"));
}

TEST_CASE("expect within limits passes and fails") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Expectation e;
  e.kind = natmo::ir::ExpectKind::kWithinLimits;
  natmo::ir::Task fast = fast_task(model);
  fast.expectations = {e};
  const auto failed = natmo::evaluate_expectations(model, fast);
  REQUIRE(failed.size() == 1);
  INFO(failed[0].message);
  CHECK(failed[0].verdict == natmo::Verdict::kFail);
  CHECK(failed[0].measured > 1.0);
  CHECK(failed[0].bound == 1.0);
  CHECK_THAT(failed[0].message, Catch::Contains("first beyond: velocity"));
  // Slower: more damping, less stiffness.
  natmo::ir::Task slow =
      sim_test::make_task(model, Eigen::Vector2d(0, 0), 20.0);
  slow.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.8, -0.8), 10.0));
  slow.on_limit = natmo::ir::LimitAction::kStop;
  slow.expectations = {e};
  const auto passed = natmo::evaluate_expectations(model, slow);
  REQUIRE(passed.size() == 1);
  INFO(passed[0].message);
  CHECK(passed[0].verdict == natmo::Verdict::kPass);
  CHECK(passed[0].measured < 1.0);
  CHECK(passed[0].measured > 0.0);
}

TEST_CASE("the analysis's joint-speed bound is above the simulated peak") {
  // Seeded joint goals on planar2r and planar3r; continuous control, so that
  // the energy never rises (the bound's premise).
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const char* robot : {"planar2r", "planar3r"}) {
    const natmo::ArmModel model = natmo::builtin_robot(robot);
    const int n = model.dof();
    for (int trial = 0; trial < 4; ++trial) {
      INFO(robot << " trial " << trial);
      Eigen::VectorXd start(n), goal(n);
      for (int j = 0; j < n; ++j) {
        start[j] = unit(rng);
        goal[j] = unit(rng);
      }
      natmo::ir::Task task =
          sim_test::make_task(model, start, 3.0 + 2.0 * (trial + 1));
      task.terms.push_back(
          sim_test::joint_goal(model, goal, 20.0 * (trial + 1)));
      task.on_limit = natmo::ir::LimitAction::kReport;
      const natmo::compiler::JointSpeedEstimate estimate =
          natmo::compiler::estimate_joint_speeds(
              task, model, natmo::evaluate_task_potential);
      REQUIRE(estimate.energy.size() == n);
      REQUIRE(estimate.damped.size() == n);
      SimulationOptions o;
      o.continuous_control = true;
      o.duration = 3.0;
      const natmo::RunResult r = Simulator(model, task, o).run();
      // M varies along the motion: the bound at M(q0) holds with a margin
      // for that on these arms (10 %).
      for (int j = 0; j < n; ++j) {
        CHECK(r.limits.velocity.peak[j] <= 1.1 * estimate.energy[j]);
      }
    }
  }
}

TEST_CASE("Theorem 1 from seeded starts: the limit report is consistent") {
  // planar3r joint goals from uniform random starts (seed 5): the report's
  // ratios are peak / limit, a kind is within exactly when no peak passes
  // its limit, and a goal slow enough for the limits stays within them.
  const natmo::ArmModel model = natmo::builtin_robot("planar3r");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d goal(0.5, 0.3, -0.2);
  for (int trial = 0; trial < 6; ++trial) {
    INFO("trial " << trial);
    Eigen::Vector3d start(unit(rng), unit(rng), unit(rng));
    const bool slow = trial % 2 == 0;
    natmo::ir::Task task =
        sim_test::make_task(model, start, slow ? 30.0 : 10.0);
    task.terms.push_back(sim_test::joint_goal(model, goal, slow ? 10.0 : 80.0));
    SimulationOptions o;
    o.duration = 40.0;
    const natmo::RunResult r = Simulator(model, task, o).run();
    CHECK(r.status == RunStatus::kConverged);
    for (const LimitKind kind : natmo::enum_values<LimitKind>()) {
      const natmo::LimitPeaks& p = r.limits.of(kind);
      bool beyond = false;
      for (int j = 0; j < 3; ++j) {
        const bool limited = p.limit[j] < 1e299;
        CHECK(p.ratio[j] == (limited ? p.peak[j] / p.limit[j] : 0.0));
        beyond = beyond || (limited && p.peak[j] > p.limit[j]);
        CHECK(p.ratio[j] <= p.max_ratio);
      }
      CHECK(p.within() == !beyond);
    }
    if (slow) {
      CHECK(r.limits.within());
      CHECK((r.limits.velocity.peak.array() <= r.limits.velocity.limit.array())
                .all());
    }
  }
}
