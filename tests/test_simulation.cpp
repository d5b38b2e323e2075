// The simulated plant: energy watch (conservation, dissipation, dE/dt),
// convergence, sampling, plant options, penetration, divergence, interrupt.
#include <catch2/catch.hpp>
#include <cmath>
#include <ctime>
#include <ios>
#include <random>
#include <vector>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/joint_stops.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/simulation.hpp"
#include "sim_test_tasks.hpp"

namespace {

using natmo::RunStatus;
using natmo::SimulationOptions;
using natmo::Simulator;

using sim_test::panda_start;
using sim_test::tip_pose;

// Panda: reach 10-15 cm away, turn the hand a little, hold the null space.
natmo::ir::Task panda_reach(const natmo::ArmModel& model, double damping,
                            bool posture = true) {
  const Eigen::VectorXd start = panda_start();
  natmo::ir::Task task = sim_test::make_task(model, start, damping);
  const Eigen::Isometry3d tip = tip_pose(model, start);
  task.terms.push_back(sim_test::point_goal(
      model, tip.translation() + Eigen::Vector3d(0.1, 0.08, -0.05), 150));
  task.terms.push_back(sim_test::orientation_goal(
      model,
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
          tip.linear(),
      4));
  if (posture) {  // keeps the null space in place (a goal it cannot meet
                  // exactly)
    task.terms.push_back(sim_test::joint_goal(model, start, 0.5));
    task.terms.back().name = "posture";
  }
  return task;
}

// Records every sample.
struct Recorder : natmo::RunObserver {
  std::vector<double> t, energy, potential, kinetic;
  std::vector<Eigen::VectorXd> q, qd, tau;
  bool all_finite = true;
  void on_sample(const natmo::Sample& s) override {
    t.push_back(s.t);
    energy.push_back(s.energy);
    potential.push_back(s.potential);
    kinetic.push_back(s.kinetic);
    q.push_back(s.q);
    qd.push_back(s.qd);
    tau.push_back(s.tau);
    all_finite = all_finite && s.q.allFinite() && s.qd.allFinite() &&
                 s.tau.allFinite() && std::isfinite(s.energy);
    CHECK(s.term_values.size() > 0);
    CHECK(s.mode == "law");
  }
};

}  // namespace

TEST_CASE("without damping, continuous control and RK4 conserve the energy") {
  SECTION("panda, gravity compensated: E = kinetic + phi") {
    const natmo::ArmModel model = natmo::builtin_robot("panda");
    const natmo::ir::Task task = panda_reach(model, 0.0);
    SimulationOptions options;
    options.duration = 2.0;
    options.dt = 2e-4;
    options.continuous_control = true;
    Simulator sim(model, task, options);
    Recorder recorder;
    const natmo::RunResult result = sim.run(&recorder);
    CHECK(result.status == RunStatus::kTimeout);  // it never settles
    CHECK(result.saturated_samples == 0);
    CHECK(result.energy.exact);
    CHECK_FALSE(result.energy.gravity_included);
    // The arm moved a lot: kinetic energy took a good share of E.
    const double peak_kinetic =
        *std::max_element(recorder.kinetic.begin(), recorder.kinetic.end());
    CHECK(peak_kinetic > 0.3 * result.energy.initial);
    INFO("relative drift " << result.energy.max_deviation_relative);
    CHECK(result.energy.max_deviation_relative < 1e-6);
    CHECK(result.energy.initial == Approx(recorder.energy.front()));
  }
  SECTION(
      "planar2r without gravity compensation: E includes the gravity potential") {
    const natmo::ArmModel model = natmo::builtin_robot("planar2r");
    natmo::ir::Task task =
        sim_test::make_task(model, Eigen::Vector2d(0.3, -0.4), 0.0);
    task.gravity = natmo::ir::GravityMode::kNone;
    task.terms.push_back(
        sim_test::joint_goal(model, Eigen::Vector2d(1.2, 0.8), 20));
    SimulationOptions options;
    options.duration = 3.0;
    options.dt = 5e-4;
    options.continuous_control = true;
    Simulator sim(model, task, options);
    Recorder r;
    const natmo::RunResult result = sim.run(&r);
    CHECK(result.energy.gravity_included);
    CHECK(result.energy.exact);
    INFO("relative drift " << result.energy.max_deviation_relative);
    CHECK(result.energy.max_deviation_relative < 1e-6);
    // Without the gravity potential, kinetic + phi is far from conserved.
    double spread = 0.0;
    for (size_t k = 0; k < r.t.size(); ++k) {
      spread = std::max(spread, std::abs(r.kinetic[k] + r.potential[k] -
                                         (r.kinetic[0] + r.potential[0])));
    }
    CHECK(spread > 1e-2 * std::abs(result.energy.initial));
  }
}

TEST_CASE("with damping the energy never increases, and dE/dt = -qd^T K2 qd") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const double k2 = 2.0;
  const natmo::ir::Task task = panda_reach(model, k2);
  SimulationOptions options;
  options.duration = 2.0;
  options.dt = 5e-4;
  options.continuous_control = true;
  options.stop_at_convergence = false;
  Simulator sim(model, task, options);
  Recorder r;
  const natmo::RunResult result = sim.run(&r);
  REQUIRE(result.energy.exact);
  const double scale = std::abs(result.energy.initial);
  INFO("largest increase " << result.energy.max_increase << " of " << scale);
  CHECK(result.energy.max_increase <= 1e-12 * scale);
  CHECK(result.energy.final < 0.5 * result.energy.initial);  // it did dissipate

  // E(t_{k+1}) - E(t_{k-1}) against the integral of the dissipation rate
  // -qd^T K2 qd over those two steps (Simpson's rule), where it is not tiny.
  const double dt = options.dt;
  auto rate = [&](size_t k) { return -k2 * r.qd[k].squaredNorm(); };
  double max_rate = 0.0, worst = 0.0;
  int checked = 0;
  size_t worst_k = 0;
  for (size_t k = 1; k + 1 < r.t.size(); ++k) {
    const double measured = r.energy[k + 1] - r.energy[k - 1];
    const double expected =
        (2 * dt / 6) * (rate(k - 1) + 4 * rate(k) + rate(k + 1));
    max_rate = std::max(max_rate, std::abs(rate(k)));
    if (std::abs(rate(k)) < 1e-3) continue;
    const double error = std::abs(measured - expected) / std::abs(expected);
    if (error > worst) {
      worst = error;
      worst_k = k;
    }
    ++checked;
  }
  CHECK(checked > 1000);
  CHECK(max_rate > 0.1);
  INFO("worst relative error of dE/dt " << worst << " at t = " << r.t[worst_k]);
  CHECK(worst < 1e-3);
}

TEST_CASE("a held command (zero-order hold) is reported as not exact") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const natmo::ir::Task task = panda_reach(model, 2.0);
  SimulationOptions options;
  options.duration = 0.5;
  Simulator sim(model, task, options);
  const natmo::RunResult result = sim.run();
  CHECK_FALSE(result.energy.exact);
  CHECK_THAT(result.energy.note, Catch::Contains("zero-order hold"));
  // Still small against the energy scale at 1 kHz.
  CHECK(result.energy.max_increase_relative < 1e-3);
}

TEST_CASE(
    "from rest the held first period raises E by T^4/8 a^T S a, as predicted") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const natmo::ir::Task task = panda_reach(model, 2.0);
  auto first_period = [&](double control_period) {
    SimulationOptions options;
    options.duration = 0.05;
    options.dt = 2.5e-4;
    options.control_period = control_period;
    Simulator sim(model, task, options);
    return sim.run().energy;
  };
  const natmo::EnergyWatch coarse = first_period(2e-3);
  const natmo::EnergyWatch fine = first_period(1e-3);
  INFO("rise " << coarse.first_increase << " J, predicted "
               << coarse.hold_allowance << " J; at half the period "
               << fine.first_increase << " J, predicted " << fine.hold_allowance
               << " J");
  REQUIRE(coarse.hold_allowance > 0.0);
  CHECK(coarse.first_increase > 0.0);  // the hold does raise E from rest
  CHECK(std::abs(coarse.first_increase - coarse.hold_allowance) <
        0.05 * coarse.hold_allowance);
  CHECK(std::abs(fine.first_increase - fine.hold_allowance) <
        0.05 * fine.hold_allowance);
  // T^4: half the period, a sixteenth of the rise.
  CHECK(std::abs(coarse.hold_allowance / fine.hold_allowance - 16.0) < 0.32);
  // Beyond the allowance the energy fell at every sample.
  CHECK(coarse.max_excess <= 0.0);
  CHECK(fine.max_excess <= 0.0);

  // Continuous control holds nothing: no allowance.
  SimulationOptions continuous;
  continuous.duration = 0.05;
  continuous.continuous_control = true;
  Simulator sim(model, task, continuous);
  CHECK(sim.run().energy.hold_allowance == 0.0);
}

TEST_CASE(
    "a joint-space and a task-space goal converge, with the time recorded") {
  SECTION("puma560 joint goal from a far start") {
    const natmo::ArmModel model = natmo::builtin_robot("puma560");
    Eigen::VectorXd start = Eigen::VectorXd::Zero(6), goal(6);
    goal << 1.0, -0.6, 0.8, -1.0, 0.7, 1.2;
    natmo::ir::Task task = sim_test::make_task(model, start, 0.0);
    task.damping = Eigen::VectorXd::Constant(6, 8.0).asDiagonal();
    task.terms.push_back(sim_test::joint_goal(model, goal, 40));
    natmo::ir::Expectation expect;
    expect.kind = natmo::ir::ExpectKind::kConverged;
    expect.tolerance = 2e-3;
    task.expectations.push_back(expect);
    SimulationOptions options;
    options.duration = 30.0;
    Simulator sim(model, task, options);
    const natmo::RunResult result = sim.run();
    INFO("end " << result.end_time << " status "
                << natmo::to_string(result.status));
    REQUIRE(result.status == RunStatus::kConverged);
    REQUIRE(result.time_to_converge);
    CHECK(*result.time_to_converge == Approx(result.end_time));
    CHECK(*result.time_to_converge > 0.5);
    REQUIRE(result.final_errors.size() == 1);
    CHECK(result.final_errors[0].tolerance == 2e-3);
    CHECK(result.final_errors[0].error <= 2e-3);
    CHECK((result.final_q - goal).norm() <= 2e-3);
    CHECK(result.final_speed < options.convergence_speed);
  }
  SECTION("panda reach with orientation, default tolerances") {
    const natmo::ArmModel model = natmo::builtin_robot("panda");
    const natmo::ir::Task task = panda_reach(model, 5.0, false);
    SimulationOptions options;
    options.duration = 20;
    Simulator sim(model, task, options);
    const natmo::RunResult result = sim.run();
    INFO("status " << natmo::to_string(result.status) << " at "
                   << result.end_time << ", errors "
                   << result.final_errors[0].error << " "
                   << result.final_errors[1].error << " speed "
                   << result.final_speed);
    REQUIRE(result.status == RunStatus::kConverged);
    // Two goals, both within 1 mm / 1e-3 rad.
    REQUIRE(result.final_errors.size() == 2);
    for (const natmo::GoalError& e : result.final_errors) {
      CHECK(e.error <= 1e-3);
    }
    const Eigen::Vector3d tip = tip_pose(model, result.final_q).translation();
    CHECK((tip - task.terms[0].potential.target).norm() < 1e-3);
  }
}

TEST_CASE("the controller samples at its period, the observer at its rate") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 5.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.5, 0.5), 10));
  SimulationOptions options;
  options.duration = 1.0;
  options.dt = 5e-4;
  options.control_period = 2e-3;
  options.log_every = 5;
  Simulator sim(model, task, options);
  Recorder r;
  const natmo::RunResult result = sim.run(&r);
  CHECK(result.steps == 2000);
  CHECK(result.control_samples == 501);  // t = 0, 2 ms, ..., 1 s
  REQUIRE(r.t.size() >= 2);
  CHECK(r.t[1] - r.t[0] == Approx(0.01));
  CHECK(r.t.back() == Approx(1.0));
  // The command is held: constant over the samples between controller updates.
  CHECK(result.logged_samples == static_cast<long>(r.t.size()));

  options.control_period = 1.5 * options.dt;
  CHECK_THROWS_WITH(Simulator(model, task, options),
                    Catch::Contains("whole multiple of dt"));
  options.control_period = 2e-3;
  options.continuous_control = true;
  options.plant.delay = true;
  CHECK_THROWS_WITH(Simulator(model, task, options),
                    Catch::Contains("continuous control"));
}

TEST_CASE(
    "semi-implicit Euler is an option and agrees with RK4 at small steps") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 3.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.7, -0.4), 10));
  SimulationOptions options;
  options.duration = 1.0;
  options.dt = 1e-4;
  options.control_period = 1e-4;
  options.stop_at_convergence = false;
  Simulator rk4(model, task, options);
  options.integrator = natmo::Integrator::kSemiImplicitEuler;
  Simulator euler(model, task, options);
  const auto a = rk4.run(), b = euler.run();
  CHECK((a.final_q - b.final_q).norm() < 1e-3);
  CHECK((a.final_q - task.start).norm() > 0.1);  // it moved
  CHECK(natmo::parse_integrator("euler") ==
        natmo::Integrator::kSemiImplicitEuler);
  CHECK(natmo::parse_integrator("rk4") == natmo::Integrator::kRk4);
  CHECK_FALSE(natmo::parse_integrator("rk45"));
}

TEST_CASE("the plant's hard stops hold a joint at its limit") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // A lightly damped swing to 0.1 rad inside the shoulder's upper limit
  // overshoots it by far.
  const double upper = model.joints[0].upper;
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.0, 0.0), 0.5);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(upper - 0.1, 0.0), 20));
  natmo::SimulationOptions options;
  options.duration = 3.0;
  options.stop_at_convergence = false;
  options.stop_on_stall = false;
  double highest = -1e9, highest_free = -1e9;
  options.plant.joint_stops = true;
  natmo::Simulator stopped(model, task, options);
  const natmo::RunResult with_stops = stopped.run([&](const natmo::Sample& s) {
    highest = std::max(highest, s.q[0]);
    return true;
  });
  options.plant.joint_stops = false;
  natmo::Simulator free(model, task, options);
  const natmo::RunResult without = free.run([&](const natmo::Sample& s) {
    highest_free = std::max(highest_free, s.q[0]);
    return true;
  });
  CHECK(highest_free > upper + 0.05);  // the swing does pass the limit
  CHECK(without.stop_hits == 0);
  CHECK(highest <= upper);
  CHECK(with_stops.stop_hits > 0);
  CHECK_FALSE(with_stops.energy.exact);
  CHECK(with_stops.energy.note.find("hard stop") != std::string::npos);
  // A stop only takes energy away.
  CHECK(with_stops.energy.final < with_stops.energy.initial);
}

TEST_CASE("hard stops: the reaction acts through the mass matrix") {
  const natmo::ArmModel model = natmo::builtin_robot("panda_arm");
  const int n = model.dof();
  natmo::ArmData data(model);
  natmo::JointStops stops(model);
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(n), qd(n), a(n);
    for (int j = 0; j < n; ++j) {
      const natmo::Joint& joint = model.joints[j];
      q[j] = 0.5 * (joint.lower + joint.upper) +
             0.4 * (joint.upper - joint.lower) * unit(rng);
      qd[j] = unit(rng);
      a[j] = 3.0 * unit(rng);
    }
    // Joint 1 rests on its lower stop and the free dynamics drive it into
    // it; joint 3 rests on its upper stop, driven into it or away at random.
    // The torque is chosen through inverse dynamics so that the free
    // acceleration is `a`.
    q[1] = model.joints[1].lower;
    qd[1] = 0.0;
    a[1] = -2.0 - std::abs(a[1]);
    q[3] = model.joints[3].upper;
    qd[3] = 0.0;
    Eigen::VectorXd tau = natmo::rnea(model, data, q, qd, a);
    const Eigen::VectorXd free =
        natmo::forward_dynamics(model, data, q, qd, tau);
    Eigen::VectorXd qdd = free;
    REQUIRE(stops.constrain_acceleration(model, data, q, qd, qdd));
    // M qdd + C qd + g - tau is the stops' reaction: zero on the free joints,
    // pushing out of the stop on the held ones, which do not accelerate.
    const Eigen::VectorXd reaction = natmo::rnea(model, data, q, qd, qdd) - tau;
    std::vector<bool> held(n, false);
    for (size_t k = 0; k < stops.held().size(); ++k) {
      const int j = stops.held()[k];
      held[j] = true;
      CHECK(qdd[j] == 0.0);
      CHECK(reaction[j] == Approx(stops.reaction(k)).margin(1e-8));
    }
    CHECK(held[1]);
    CHECK(reaction[1] > 0.0);
    for (int j = 0; j < n; ++j) {
      if (!held[j]) CHECK(std::abs(reaction[j]) < 1e-8);
    }
    // Complementarity on joint 3: held with a reaction that pushes down, or
    // free and accelerating away from its stop.
    if (held[3]) {
      CHECK(reaction[3] < 0.0);
    } else {
      CHECK(qdd[3] <= 0.0);
    }
    // Driven away from both stops: nothing is held, nothing changes.
    a[1] = 1.0;
    a[3] = -1.0;
    tau = natmo::rnea(model, data, q, qd, a);
    const Eigen::VectorXd away =
        natmo::forward_dynamics(model, data, q, qd, tau);
    Eigen::VectorXd unchanged = away;
    CHECK_FALSE(stops.constrain_acceleration(model, data, q, qd, unchanged));
    CHECK(unchanged == away);
  }
}

TEST_CASE(
    "hard stops: an impact is inelastic and acts through the mass matrix") {
  const natmo::ArmModel model = natmo::builtin_robot("panda_arm");
  const int n = model.dof();
  natmo::ArmData data(model);
  natmo::JointStops stops(model);
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(n), qd(n);
    for (int j = 0; j < n; ++j) {
      const natmo::Joint& joint = model.joints[j];
      q[j] = 0.5 * (joint.lower + joint.upper) +
             0.4 * (joint.upper - joint.lower) * unit(rng);
      qd[j] = unit(rng);
    }
    // Joint 2 arrives past its lower limit.
    q[2] = model.joints[2].lower - 1e-4;
    qd[2] = -1.5;
    const Eigen::VectorXd before = qd;
    const double kinetic_before = natmo::kinetic_energy(model, data, q, before);
    REQUIRE(stops.clamp_and_impact(model, data, q, qd));
    CHECK(q[2] == model.joints[2].lower);
    CHECK(qd[2] == 0.0);
    REQUIRE(stops.held().size() == 1);
    CHECK(stops.held()[0] == 2);
    CHECK(stops.reaction(0) > 0.0);  // the impulse pushes out of the stop
    // The impulse M (qd+ - qd-) acts on joint 2 alone.
    const Eigen::MatrixXd mass = natmo::mass_matrix(model, data, q);
    const Eigen::VectorXd impulse = mass * (qd - before);
    for (int j = 0; j < n; ++j) {
      if (j == 2) {
        CHECK(impulse[j] == Approx(stops.reaction(0)).epsilon(1e-9));
      } else {
        CHECK(std::abs(impulse[j]) < 1e-9);
      }
    }
    CHECK(natmo::kinetic_energy(model, data, q, qd) < kinetic_before);
  }
  // A joint leaving its stop keeps its velocity.
  Eigen::VectorXd q(n), qd = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    q[j] = 0.5 * (model.joints[j].lower + model.joints[j].upper);
  }
  q[2] = model.joints[2].lower;
  qd[2] = 0.5;
  qd[4] = -0.3;
  const Eigen::VectorXd before = qd;
  CHECK(stops.clamp_and_impact(model, data, q, qd));
  CHECK(stops.held().empty());
  CHECK(qd == before);
}

TEST_CASE("plant options: payload, friction, quantisation, noise, delay") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const natmo::ir::Task task = panda_reach(model, 5.0);

  SECTION("with no option the plant is the model") {
    Simulator sim(model, task, {});
    for (int j = 0; j < model.dof(); ++j) {
      CHECK(sim.plant_model().joints[j].inertial.mass ==
            model.joints[j].inertial.mass);
    }
  }
  SECTION("an unknown payload sags the arm: steady error ~ m g / K") {
    SimulationOptions options;
    options.duration = 6.0;
    options.stop_on_stall = false;
    options.plant.payload.mass = 2.0;
    options.plant.payload.com = Eigen::Vector3d(0, 0, 0.02);
    Simulator sim(model, task, options);
    const natmo::ArmModel& plant = sim.plant_model();
    const int tip_body = model.frames[model.tip_frame].body;
    CHECK(plant.joints[tip_body].inertial.mass ==
          Approx(model.joints[tip_body].inertial.mass + 2.0));
    const natmo::RunResult result = sim.run();
    CHECK(result.status != RunStatus::kConverged);
    CHECK_FALSE(result.energy.exact);
    CHECK_THAT(result.energy.note, Catch::Contains("payload"));
    const Eigen::Vector3d tip = tip_pose(model, result.final_q).translation();
    const Eigen::Vector3d error = tip - task.terms[0].potential.target;
    // The tip sits below the target: 2 kg * 9.81 / 150 N/m = 13 cm if the
    // point goal alone held the payload; the posture and orientation terms
    // help a little.
    CHECK(error.z() < -0.03);
    CHECK(error.z() > -0.14);
  }
  SECTION("adaptive gravity weighs an unknown payload at rest") {
    // Holding its pose, the arm sags under 2 kg the law does not know; the
    // prediction error shows the estimate's error, e = W theta~ (Y theta~,
    // the weight error, where the arm is slow), which the estimate fits at
    // the identification rate (20 /s): within
    // 1.5 s the estimate's gravity torque is the payload's within 1 %.
    // The gradient law alone (identification rate 0) at the same rate has
    // barely started.
    natmo::ir::Task hold = task;
    hold.gravity = natmo::ir::GravityMode::kAdaptive;
    SimulationOptions options;
    options.duration = 1.5;
    options.stop_at_convergence = false;
    options.stop_on_stall = false;
    options.plant.payload.mass = 2.0;
    options.plant.payload.com = Eigen::Vector3d(0.0, 0.02, 0.05);
    auto torque_error = [&](double identification_rate) {
      hold.adaptation.identification_rate = identification_rate;
      Simulator sim(model, hold, options);
      const natmo::RunResult result = sim.run();
      REQUIRE(result.adaptation.has_value());
      return result.adaptation->torque_error_relative;
    };
    const double fitted = torque_error(20.0);
    const double gradient_only = torque_error(0.0);
    INFO("relative gravity torque error: fitted "
         << fitted << ", gradient law only " << gradient_only);
    CHECK(fitted < 0.01);
    CHECK(gradient_only > 0.5);
  }
  SECTION("friction from the model leaves a dead band; the watch says so") {
    SimulationOptions options;
    options.duration = 6.0;
    options.stop_on_stall = false;
    options.plant.friction = true;
    Simulator sim(model, task, options);
    const natmo::RunResult result = sim.run();
    REQUIRE(result.friction_smoothing.size() == model.dof());
    CHECK(result.friction_smoothing.minCoeff() >= 1e-3);
    CHECK(result.status != RunStatus::kDiverged);
    CHECK_FALSE(result.energy.exact);
    CHECK_THAT(result.energy.note, Catch::Contains("friction"));
    // Coulomb friction holds the arm short of the goal the exact plant reaches.
    options.plant.friction = false;
    Simulator exact(model, task, options);
    const natmo::RunResult reference = exact.run();
    const auto tip_error = [&](const natmo::RunResult& r) {
      return (tip_pose(model, r.final_q).translation() -
              task.terms[0].potential.target)
          .norm();
    };
    INFO("tip error with friction " << tip_error(result) << ", without "
                                    << tip_error(reference));
    CHECK(tip_error(result) > 2 * tip_error(reference));
  }
  SECTION("quantisation, noise and delay: seeded, repeatable, still reaching") {
    SimulationOptions options;
    options.duration = 4.0;
    options.stop_at_convergence = false;
    options.stop_on_stall = false;
    options.plant.encoder_resolution = 2 * M_PI / (1 << 16);
    options.plant.velocity_noise = 1e-3;
    options.plant.delay = true;
    options.seed = 7;
    Simulator a(model, task, options), b(model, task, options);
    const auto ra = a.run(), rb = b.run();
    CHECK(ra.final_q == rb.final_q);
    options.seed = 8;
    Simulator c(model, task, options);
    const auto rc = c.run();
    CHECK(ra.final_q != rc.final_q);
    const Eigen::Vector3d tip = tip_pose(model, ra.final_q).translation();
    CHECK((tip - task.terms[0].potential.target).norm() < 5e-3);
    CHECK_THAT(ra.energy.note, Catch::Contains("senses"));
  }
}

TEST_CASE("penetration of a scene object is detected and reported") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  // A ball in the sweep of link 1, no avoid terms.
  natmo::ir::Task task = sim_test::swing_through_ball(model);
  task.objects.push_back(sim_test::box("far_box", {5, 5, 0}, {0.2, 0.2, 0.2}));
  SECTION("the run ends collided at the first contact") {
    Simulator sim(model, task, {});
    const natmo::RunResult result = sim.run();
    REQUIRE(result.status == RunStatus::kCollided);
    REQUIRE(result.collisions.size() >= 1);
    const natmo::CollisionEvent& e = result.collisions.front();
    CHECK(e.link == "link1");
    CHECK(e.object_name == "ball");
    CHECK(e.object == 0);
    CHECK(e.depth > 0.0);
    CHECK(e.depth < 0.01);  // found within a step of contact
    CHECK(e.t > 0.05);
    CHECK(result.end_time == Approx(e.t));
    // Link 1 at the contact angle: its axis passes 0.15 m from the ball centre.
    const double angle = result.final_q[0];
    CHECK(0.5 * std::sin(0.75 - angle) == Approx(0.15).margin(0.01));
  }
  SECTION("or carries on and records when the contact ended") {
    SimulationOptions options;
    options.stop_on_collision = false;
    options.duration = 8.0;
    Simulator sim(model, task, options);
    const natmo::RunResult result = sim.run();
    REQUIRE_FALSE(result.collisions.empty());
    for (const auto& e : result.collisions) {
      CHECK(e.object_name == "ball");
      CHECK(e.depth > 0.0);
      CHECK((e.end_time < 0 || e.end_time > e.t));
    }
    const double deepest =
        std::max_element(
            result.collisions.begin(), result.collisions.end(),
            [](const auto& a, const auto& b) { return a.depth < b.depth; })
            ->depth;
    CHECK(deepest > 0.05);  // it swept right through the ball
  }
}

TEST_CASE(
    "numerical trouble ends the run as diverged, never with NaN samples") {
  SECTION("a blow-up: stiffness far beyond what RK4 can integrate at 1 ms") {
    natmo::ArmModel model = natmo::builtin_robot("planar2r");
    for (auto& joint : model.joints) joint.effort_limit = 1e300;
    natmo::ir::Task task =
        sim_test::make_task(model, Eigen::Vector2d(0, 0), 0.0);
    task.terms.push_back(
        sim_test::joint_goal(model, Eigen::Vector2d(0.5, 0.5), 1e8));
    Simulator sim(model, task, {});
    Recorder r;
    const natmo::RunResult result = sim.run(&r);
    REQUIRE(result.status == RunStatus::kDiverged);
    REQUIRE(result.divergence);
    CHECK(result.divergence->t > 0.0);
    CHECK(result.divergence->t < 1.0);
    CHECK_THAT(result.divergence->reason,
               Catch::Contains("blow-up") || Catch::Contains("non-finite"));
    CHECK(result.divergence->q.size() == 2);
    CHECK(r.all_finite);
    CHECK(std::string(natmo::to_string(result.status)) == "diverged");
  }
  SECTION("a singular mass matrix") {
    natmo::DhTable table;
    natmo::DhRow row;
    row.a = 1.0;
    row.inertial.mass = 1.0;
    row.inertial.com = Eigen::Vector3d(-0.5, 0, 0);
    row.inertial.inertia = Eigen::Matrix3d::Identity() * 1e-2;
    table.rows.push_back(row);
    natmo::DhRow massless;
    massless.a = 0.5;
    table.rows.push_back(massless);  // no inertia, no armature
    const natmo::ArmModel model = natmo::build_dh_model(table);
    natmo::ir::Task task =
        sim_test::make_task(model, Eigen::Vector2d(0, 0), 1.0);
    task.terms.push_back(
        sim_test::joint_goal(model, Eigen::Vector2d(0.5, 0.5), 1));
    Simulator sim(model, task, {});
    const natmo::RunResult result = sim.run();
    REQUIRE(result.status == RunStatus::kDiverged);
    CHECK_THAT(result.divergence->reason, Catch::Contains("singular"));
    CHECK(result.divergence->t == 0.0);
  }
  SECTION("a start that is not finite is refused up front") {
    const natmo::ArmModel model = natmo::builtin_robot("planar2r");
    natmo::ir::Task task =
        sim_test::make_task(model, Eigen::Vector2d(0, NAN), 1.0);
    CHECK_THROWS_AS(Simulator(model, task, {}), natmo::SimulationError);
  }
}

TEST_CASE("the observer can interrupt a run") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = sim_test::make_task(model, Eigen::Vector2d(0, 0), 5.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.5, 0.5), 10));
  Simulator sim(model, task, {});
  int seen = 0;
  const natmo::RunResult result =
      sim.run([&](const natmo::Sample&) { return ++seen < 100; });
  CHECK(result.status == RunStatus::kInterrupted);
  CHECK(result.end_time == Approx(0.099));
  CHECK(seen == 100);
  CHECK(std::string(natmo::to_string(result.status)) == "interrupted");

  // An observer that fails is not numerical trouble: its exception comes back.
  struct Failing : natmo::RunObserver {
    void on_sample(const natmo::Sample& s) override {
      if (s.t > 0.01) throw std::ios_base::failure("disk full");
    }
  } failing;
  CHECK_THROWS_WITH(sim.run(&failing), Catch::Contains("disk full"));
}

// The speed figure of issue 4: 10 s of a panda task (goal, orientation,
// limits, gravity, 10 scene primitives vs collision spheres), 1 kHz control,
// RK4 at 1 kHz. Hidden: timing on a shared machine is not a unit test.
TEST_CASE("speed: 10 s of a panda task", "[.speed]") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  natmo::ir::Task task = panda_reach(model, 5.0);
  task.terms.push_back(sim_test::barrier(model, 0.15, 0.5));
  for (int k = 0; k < 10; ++k) {
    const double a = 0.6 * k;
    const Eigen::Vector3d at(0.7 * std::cos(a), 0.7 * std::sin(a),
                             0.1 + 0.08 * k);
    if (k % 2 == 0) {
      task.objects.push_back(
          sim_test::sphere("ball" + std::to_string(k), at, 0.05));
    } else {
      task.objects.push_back(
          sim_test::box("box" + std::to_string(k), at, {0.1, 0.1, 0.1}));
    }
  }
  sim_test::add_avoid(task, model, 0.02, 0.1);
  SimulationOptions options;
  options.stop_at_convergence = false;  // the full 10 s
  options.stop_on_stall = false;
  Simulator sim(model, task, options);
  natmo::RunResult best;
  double best_cpu = 1e300;
  for (int repeat = 0; repeat < 5; ++repeat) {
    const std::clock_t cpu_start = std::clock();
    const natmo::RunResult r = sim.run();
    best_cpu =
        std::min(best_cpu, double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    if (repeat == 0 || r.wall_seconds < best.wall_seconds) best = r;
  }
  WARN("10 s simulated in "
       << best.wall_seconds * 1e3 << " ms wall (" << best.real_time_factor()
       << "x real time), " << best_cpu * 1e3 << " ms CPU ("
       << best.end_time / best_cpu << "x); status "
       << natmo::to_string(best.status) << ", " << task.terms.size()
       << " terms, " << best.steps << " RK4 steps");
  CHECK(best.end_time == Approx(10.0));
  CHECK(best.real_time_factor() >= 200.0);
}
