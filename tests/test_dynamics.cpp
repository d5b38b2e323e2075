// Property tests of the kinematics and dynamics: each algorithm against
// another one or against finite differences, on seeded random arms (random
// placements and axes, prismatic and fixed joints, armature) and on every
// built-in robot, plus closed-form checks on a pendulum.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/payload.hpp"
#include "natmo/model/robots.hpp"
#include "test_dyn_models.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using natmo::ArmData;
using natmo::ArmModel;

struct NamedModel {
  std::string name;
  ArmModel model;
};

std::vector<NamedModel> test_models() {
  std::vector<NamedModel> models;
  for (unsigned seed : {11u, 12u, 13u}) {
    models.push_back({"random 7-dof seed " + std::to_string(seed),
                      natmo::testing::random_arm(seed)});
  }
  natmo::testing::RandomArmOptions plain;
  plain.dof = 6;
  plain.prismatic = false;
  plain.fixed_links = false;
  models.push_back(
      {"random 6-dof revolute", natmo::testing::random_arm(21, plain)});
  natmo::testing::RandomArmOptions single;
  single.dof = 1;
  models.push_back({"random 1-dof", natmo::testing::random_arm(22, single)});
  for (const std::string& name : natmo::builtin_robot_names()) {
    models.push_back({"built-in " + name, natmo::builtin_robot(name)});
  }
  return models;
}

VectorXd random_vector(std::mt19937& rng, int size, double scale) {
  std::uniform_real_distribution<double> uniform(-scale, scale);
  VectorXd v(size);
  for (int i = 0; i < size; ++i) v[i] = uniform(rng);
  return v;
}

// |a - b| <= tolerance * (1 + |b|), with a readable failure.
void check_close(const MatrixXd& actual, const MatrixXd& expected,
                 double tolerance, const std::string& what) {
  const double error = (actual - expected).norm();
  INFO(what << ": error " << error << "\nactual\n"
            << actual << "\nexpected\n"
            << expected);
  CHECK(error <= tolerance * (1.0 + expected.norm()));
}

// The angular velocity vector w with exp([w]x) = a * b^T, for a, b close.
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& a,
                             const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd delta(a * b.transpose());
  return delta.angle() * delta.axis();
}

constexpr int kStatesPerModel = 4;

// Calls check(model, data, rng) kStatesPerModel times on each test model,
// with one generator seeded with `seed` for all of them: each call draws its
// random state from rng.
template <class Check>
void for_each_random_state(unsigned seed, Check check) {
  std::mt19937 rng(seed);
  for (const NamedModel& entry : test_models()) {
    INFO(entry.name);
    ArmData data(entry.model);
    for (int state = 0; state < kStatesPerModel; ++state)
      check(entry.model, data, rng);
  }
}

}  // namespace

TEST_CASE("frame Jacobians match finite differences of forward kinematics",
          "[kinematics]") {
  const double step = 1e-6;
  for_each_random_state(101, [&](const ArmModel& model, ArmData& data,
                                 std::mt19937& rng) {
    const int n = model.dof();
    ArmData probe(model);
    const VectorXd q = random_vector(rng, n, 2.0);
    natmo::forward_kinematics(model, data, q);
    for (int frame = 0; frame < static_cast<int>(model.frames.size());
         ++frame) {
      INFO("frame " << model.frames[frame].name);
      MatrixXd jacobian(6, n);
      natmo::frame_jacobian(model, data, frame, jacobian);
      MatrixXd numeric(6, n);
      for (int j = 0; j < n; ++j) {
        VectorXd q_plus = q, q_minus = q;
        q_plus[j] += step;
        q_minus[j] -= step;
        natmo::forward_kinematics(model, probe, q_plus);
        const Eigen::Isometry3d plus = natmo::frame_pose(model, probe, frame);
        natmo::forward_kinematics(model, probe, q_minus);
        const Eigen::Isometry3d minus = natmo::frame_pose(model, probe, frame);
        numeric.col(j).head<3>() =
            (plus.translation() - minus.translation()) / (2.0 * step);
        numeric.col(j).tail<3>() =
            rotation_log(plus.linear(), minus.linear()) / (2.0 * step);
      }
      check_close(jacobian, numeric, 1e-7, "frame_jacobian vs FD");

      // The point Jacobian of the frame origin is the linear block.
      const natmo::Frame& f = model.frames[frame];
      MatrixXd point(3, n);
      natmo::point_jacobian(model, data, f.body, f.placement.translation(),
                            point);
      check_close(point, jacobian.topRows(3), 1e-12,
                  "point_jacobian vs frame_jacobian");
    }
  });
}

TEST_CASE("point Jacobians match finite differences for arbitrary points",
          "[kinematics]") {
  std::mt19937 rng(102);
  const double step = 1e-6;
  for (const NamedModel& entry : test_models()) {
    INFO(entry.name);
    const ArmModel& model = entry.model;
    ArmData data(model), probe(model);
    const int n = model.dof();
    const VectorXd q = random_vector(rng, n, 2.0);
    natmo::forward_kinematics(model, data, q);
    for (int body = -1; body < n; ++body) {
      const Eigen::Vector3d point = random_vector(rng, 3, 0.5);
      MatrixXd jacobian(3, n);
      natmo::point_jacobian(model, data, body, point, jacobian);
      MatrixXd numeric(3, n);
      for (int j = 0; j < n; ++j) {
        Eigen::Vector3d ends[2];
        for (int side = 0; side < 2; ++side) {
          VectorXd shifted = q;
          shifted[j] += side == 0 ? step : -step;
          natmo::forward_kinematics(model, probe, shifted);
          ends[side] =
              body < 0 ? point : Eigen::Vector3d(probe.body_pose[body] * point);
        }
        numeric.col(j) = (ends[0] - ends[1]) / (2.0 * step);
      }
      INFO("body " << body);
      check_close(jacobian, numeric, 1e-7, "point_jacobian vs FD");
    }
  }
}

TEST_CASE("forward kinematics composes placement and joint motion",
          "[kinematics]") {
  // oMi = oM(parent) * placement * Rz(q) or Tz(q), written out directly.
  std::mt19937 rng(103);
  for (const NamedModel& entry : test_models()) {
    INFO(entry.name);
    const ArmModel& model = entry.model;
    ArmData data(model);
    const VectorXd q = random_vector(rng, model.dof(), 2.0);
    natmo::forward_kinematics(model, data, q);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    for (int i = 0; i < model.dof(); ++i) {
      const natmo::Joint& joint = model.joints[i];
      Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
      if (joint.type == natmo::JointType::kPrismatic) {
        motion.translation() = Eigen::Vector3d(0.0, 0.0, q[i]);
      } else {
        motion.linear() = Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ())
                              .toRotationMatrix();
      }
      pose = pose * joint.placement * motion;
      check_close(data.body_pose[i].matrix(), pose.matrix(), 1e-12,
                  "body pose " + joint.name);
    }
  }
}

TEST_CASE(
    "the mass matrix is symmetric positive definite and equals RNEA columns",
    "[dynamics]") {
  for_each_random_state(
      201, [&](const ArmModel& model, ArmData& data, std::mt19937& rng) {
        const int n = model.dof();
        const VectorXd q = random_vector(rng, n, 2.0);
        const MatrixXd mass = natmo::mass_matrix(model, data, q);
        CHECK((mass - mass.transpose()).norm() <= 1e-14 * mass.norm());
        const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(mass);
        INFO("eigenvalues " << eigen.eigenvalues().transpose());
        CHECK(eigen.eigenvalues().minCoeff() > 0.0);

        const VectorXd zero = VectorXd::Zero(n);
        const VectorXd g = natmo::gravity(model, data, q);
        check_close(natmo::rnea(model, data, q, zero, zero), g, 1e-13,
                    "rnea(q, 0, 0) vs gravity");
        MatrixXd columns(n, n);
        for (int j = 0; j < n; ++j) {
          columns.col(j) =
              natmo::rnea(model, data, q, zero, VectorXd::Unit(n, j)) - g;
        }
        check_close(mass, columns, 1e-11, "mass_matrix vs rnea columns");
      });
}

TEST_CASE("coriolis and nonlinear effects are the velocity part of RNEA",
          "[dynamics]") {
  for_each_random_state(
      202, [&](const ArmModel& model, ArmData& data, std::mt19937& rng) {
        const int n = model.dof();
        const VectorXd q = random_vector(rng, n, 2.0);
        const VectorXd qd = random_vector(rng, n, 3.0);
        const VectorXd zero = VectorXd::Zero(n);
        const VectorXd g = natmo::gravity(model, data, q);
        const VectorXd bias = natmo::rnea(model, data, q, qd, zero);
        const VectorXd c = natmo::coriolis(model, data, q, qd);
        check_close(c, bias - g, 1e-12, "coriolis vs rnea(q, qd, 0) - g");
        check_close(natmo::nonlinear_effects(model, data, q, qd), bias, 1e-13,
                    "nonlinear_effects vs rnea(q, qd, 0)");
        // C(q, qd) qd is quadratic in qd.
        check_close(natmo::coriolis(model, data, q, 2.0 * qd), 4.0 * c, 1e-12,
                    "coriolis is quadratic in qd");
      });
}

TEST_CASE("Mdot - 2C is skew: qd^T Mdot qd == 2 qd^T C(q, qd) qd",
          "[dynamics]") {
  const double step = 1e-6;
  for_each_random_state(203, [&](const ArmModel& model, ArmData& data,
                                 std::mt19937& rng) {
    const int n = model.dof();
    const VectorXd q = random_vector(rng, n, 2.0);
    const VectorXd qd = random_vector(rng, n, 3.0);
    const MatrixXd mass_plus = natmo::mass_matrix(model, data, q + step * qd);
    const MatrixXd mass_minus = natmo::mass_matrix(model, data, q - step * qd);
    const MatrixXd mass_dot = (mass_plus - mass_minus) / (2.0 * step);
    const double lhs = qd.dot(mass_dot * qd);
    const double rhs = 2.0 * qd.dot(natmo::coriolis(model, data, q, qd));
    INFO("qd^T Mdot qd = " << lhs << ", 2 qd^T C qd = " << rhs);
    CHECK(std::abs(lhs - rhs) <= 1e-6 * (1.0 + std::abs(rhs)));
  });
}

TEST_CASE("forward dynamics inverts RNEA (ABA and CRBA)", "[dynamics]") {
  for_each_random_state(
      204, [&](const ArmModel& model, ArmData& data, std::mt19937& rng) {
        const int n = model.dof();
        const VectorXd q = random_vector(rng, n, 2.0);
        const VectorXd qd = random_vector(rng, n, 3.0);
        const VectorXd tau = random_vector(rng, n, 20.0);
        const VectorXd qdd_aba =
            natmo::forward_dynamics_aba(model, data, q, qd, tau);
        check_close(natmo::rnea(model, data, q, qd, qdd_aba), tau, 1e-10,
                    "rnea(aba)");
        const VectorXd qdd_crba =
            natmo::forward_dynamics_crba(model, data, q, qd, tau);
        check_close(natmo::rnea(model, data, q, qd, qdd_crba), tau, 1e-10,
                    "rnea(crba)");
        check_close(qdd_aba, qdd_crba, 1e-10, "aba vs crba");
        check_close(natmo::forward_dynamics(model, data, q, qd, tau), qdd_aba,
                    1e-10, "forward_dynamics vs aba");
        // And the other way round: RNEA then forward dynamics.
        const VectorXd qdd = random_vector(rng, n, 5.0);
        const VectorXd torque = natmo::rnea(model, data, q, qd, qdd);
        check_close(natmo::forward_dynamics(model, data, q, qd, torque), qdd,
                    1e-9, "forward_dynamics(rnea)");
      });
}

TEST_CASE("gravity is the gradient of the gravitational potential",
          "[dynamics]") {
  // M qdd + C qd + dU/dq = tau, so the holding torque g(q) is +dU/dq.
  const double step = 1e-6;
  for_each_random_state(
      205, [&](const ArmModel& model, ArmData& data, std::mt19937& rng) {
        const int n = model.dof();
        const VectorXd q = random_vector(rng, n, 2.0);
        VectorXd gradient(n);
        for (int j = 0; j < n; ++j) {
          VectorXd q_plus = q, q_minus = q;
          q_plus[j] += step;
          q_minus[j] -= step;
          gradient[j] = (natmo::gravity_potential(model, data, q_plus) -
                         natmo::gravity_potential(model, data, q_minus)) /
                        (2.0 * step);
        }
        check_close(natmo::gravity(model, data, q), gradient, 1e-7,
                    "gravity vs dU/dq");
      });
}

TEST_CASE("kinetic energy is 1/2 qd^T M qd", "[dynamics]") {
  for_each_random_state(
      206, [&](const ArmModel& model, ArmData& data, std::mt19937& rng) {
        const int n = model.dof();
        const VectorXd q = random_vector(rng, n, 2.0);
        const VectorXd qd = random_vector(rng, n, 3.0);
        const double expected =
            0.5 * qd.dot(natmo::mass_matrix(model, data, q) * qd);
        const double energy = natmo::kinetic_energy(model, data, q, qd);
        INFO("T = " << energy << ", 1/2 qd^T M qd = " << expected);
        CHECK(std::abs(energy - expected) <= 1e-12 * (1.0 + expected));
      });
}

TEST_CASE("armature adds to the diagonal of M and to RNEA", "[dynamics]") {
  std::mt19937 rng(207);
  const ArmModel with = natmo::testing::random_arm(31);
  ArmModel without = with;
  for (natmo::Joint& joint : without.joints) joint.armature = 0.0;
  const VectorXd armature = with.armature();
  REQUIRE(armature.minCoeff() >= 0.0);
  REQUIRE(armature.maxCoeff() > 0.0);
  ArmData data_with(with), data_without(without);
  const int n = with.dof();
  const VectorXd q = random_vector(rng, n, 2.0);
  const VectorXd qd = random_vector(rng, n, 3.0);
  const VectorXd qdd = random_vector(rng, n, 5.0);
  const MatrixXd difference = natmo::mass_matrix(with, data_with, q) -
                              natmo::mass_matrix(without, data_without, q);
  check_close(difference, MatrixXd(armature.asDiagonal()), 1e-12,
              "M difference");
  const VectorXd torque_difference =
      natmo::rnea(with, data_with, q, qd, qdd) -
      natmo::rnea(without, data_without, q, qd, qdd);
  check_close(torque_difference, armature.cwiseProduct(qdd), 1e-12,
              "rnea difference");
  const double energy_difference =
      natmo::kinetic_energy(with, data_with, q, qd) -
      natmo::kinetic_energy(without, data_without, q, qd);
  CHECK(std::abs(energy_difference - 0.5 * qd.dot(armature.cwiseProduct(qd))) <=
        1e-12);
}

TEST_CASE("a pendulum has the closed-form dynamics", "[dynamics]") {
  // One revolute joint about the base y axis, the body a point-like mass l
  // below it along x at q = 0 plus a small rotational inertia about its com.
  const double mass = 2.0, length = 0.7, inertia_yy = 0.01, armature = 0.05;
  natmo::ArmModelBuilder builder("pendulum");
  natmo::Inertial bob;
  bob.mass = mass;
  bob.com = Eigen::Vector3d(length, 0.0, 0.0);
  bob.inertia = Eigen::Vector3d(0.01, inertia_yy, 0.01).asDiagonal();
  builder.add_link({"base", std::nullopt, {}});
  builder.add_link({"arm", bob, {}});
  natmo::ArmModelBuilder::JointSpec hinge;
  hinge.name = "hinge";
  hinge.parent = "base";
  hinge.child = "arm";
  hinge.axis = Eigen::Vector3d::UnitY();
  hinge.armature = armature;
  builder.add_joint(hinge);
  const ArmModel model = builder.build();
  REQUIRE(model.dof() == 1);
  ArmData data(model);
  const double g = 9.81;
  std::mt19937 rng(208);
  for (int state = 0; state < 5; ++state) {
    const VectorXd q = random_vector(rng, 1, 3.0);
    const VectorXd qd = random_vector(rng, 1, 3.0);
    // Rotation about +y takes the bob from +x towards -z: height -l sin(q).
    const double height = -length * std::sin(q[0]);
    CHECK(natmo::gravity_potential(model, data, q) ==
          Approx(mass * g * height).epsilon(1e-12));
    CHECK(natmo::gravity(model, data, q)[0] ==
          Approx(-mass * g * length * std::cos(q[0])).epsilon(1e-12));
    const double inertia = mass * length * length + inertia_yy + armature;
    CHECK(natmo::mass_matrix(model, data, q)(0, 0) ==
          Approx(inertia).epsilon(1e-12));
    CHECK(std::abs(natmo::coriolis(model, data, q, qd)[0]) <= 1e-12);
    CHECK(natmo::kinetic_energy(model, data, q, qd) ==
          Approx(0.5 * inertia * qd[0] * qd[0]).epsilon(1e-12));
    const VectorXd tau = VectorXd::Constant(1, 1.5);
    const double qdd = (1.5 + mass * g * length * std::cos(q[0])) / inertia;
    CHECK(natmo::forward_dynamics(model, data, q, qd, tau)[0] ==
          Approx(qdd).epsilon(1e-12));
    CHECK(natmo::forward_dynamics_crba(model, data, q, qd, tau)[0] ==
          Approx(qdd).epsilon(1e-12));
  }
}

TEST_CASE("a singular mass matrix is reported, not divided by", "[dynamics]") {
  // The builder insists on inertias, so the massless body is made by hand.
  ArmModel model = natmo::testing::random_arm(44, {.dof = 2});
  model.joints[1].name = "ghost_joint";
  model.joints[1].inertial = natmo::Inertial{};
  model.joints[1].armature = 0.0;
  ArmData data(model);
  const VectorXd zero = VectorXd::Zero(2);
  CHECK_THROWS_WITH(
      natmo::forward_dynamics_aba(model, data, zero, zero, zero),
      Catch::Contains("ghost_joint") && Catch::Contains("armature"));
  CHECK_THROWS_AS(natmo::forward_dynamics_crba(model, data, zero, zero, zero),
                  std::domain_error);
  CHECK_THROWS_AS(natmo::forward_dynamics(model, data, zero, zero, zero),
                  std::domain_error);
}

TEST_CASE("wrong sizes throw std::invalid_argument", "[dynamics][kinematics]") {
  const ArmModel model = natmo::testing::random_arm(41);
  ArmData data(model);
  const int n = model.dof();
  const VectorXd good = VectorXd::Zero(n), bad = VectorXd::Zero(n + 1);
  using std::invalid_argument;
  CHECK_THROWS_AS(natmo::forward_kinematics(model, data, bad),
                  invalid_argument);
  CHECK_THROWS_WITH(
      natmo::forward_kinematics(model, data, bad),
      Catch::Contains("forward_kinematics") && Catch::Contains("'q'"));
  CHECK_THROWS_AS(natmo::rnea(model, data, bad, good, good), invalid_argument);
  CHECK_THROWS_AS(natmo::rnea(model, data, good, bad, good), invalid_argument);
  CHECK_THROWS_WITH(natmo::rnea(model, data, good, good, bad),
                    Catch::Contains("'qdd'"));
  CHECK_THROWS_AS(natmo::gravity(model, data, bad), invalid_argument);
  CHECK_THROWS_AS(natmo::coriolis(model, data, good, bad), invalid_argument);
  CHECK_THROWS_AS(natmo::nonlinear_effects(model, data, bad, good),
                  invalid_argument);
  CHECK_THROWS_AS(natmo::mass_matrix(model, data, bad), invalid_argument);
  CHECK_THROWS_AS(natmo::forward_dynamics(model, data, good, good, bad),
                  invalid_argument);
  CHECK_THROWS_AS(natmo::forward_dynamics_aba(model, data, good, bad, good),
                  invalid_argument);
  CHECK_THROWS_AS(natmo::forward_dynamics_crba(model, data, bad, good, good),
                  invalid_argument);
  CHECK_THROWS_AS(natmo::kinetic_energy(model, data, good, bad),
                  invalid_argument);
  CHECK_THROWS_AS(natmo::gravity_potential(model, data, bad), invalid_argument);

  natmo::forward_kinematics(model, data, good);
  MatrixXd jacobian6(6, n), jacobian3(3, n), wrong(6, n + 1);
  CHECK_NOTHROW(natmo::frame_jacobian(model, data, model.tip_frame, jacobian6));
  CHECK_THROWS_AS(natmo::frame_jacobian(model, data, model.tip_frame, wrong),
                  invalid_argument);
  CHECK_THROWS_AS(
      natmo::frame_jacobian(model, data, model.tip_frame, jacobian3),
      invalid_argument);
  CHECK_THROWS_AS(natmo::frame_jacobian(model, data, -1, jacobian6),
                  invalid_argument);
  CHECK_THROWS_AS(
      natmo::frame_jacobian(model, data, static_cast<int>(model.frames.size()),
                            jacobian6),
      invalid_argument);
  CHECK_THROWS_AS(natmo::frame_pose(model, data, -2), invalid_argument);
  CHECK_THROWS_AS(
      natmo::point_jacobian(model, data, n, Eigen::Vector3d::Zero(), jacobian3),
      invalid_argument);
  CHECK_THROWS_AS(
      natmo::point_jacobian(model, data, 0, Eigen::Vector3d::Zero(), jacobian6),
      invalid_argument);

  // ArmData of another model.
  const ArmModel other = natmo::testing::random_arm(42, {.dof = 3});
  ArmData other_data(other);
  CHECK_THROWS_WITH(natmo::rnea(model, other_data, good, good, good),
                    Catch::Contains("construct ArmData from this model"));
}

TEST_CASE("ArmData rejects a model that is not a serial chain", "[dynamics]") {
  ArmModel model = natmo::testing::random_arm(43, {.dof = 3});
  model.joints[2].parent = 0;
  CHECK_THROWS_AS(ArmData(model), std::invalid_argument);
}

TEST_CASE("the joint trig: four lanes equal fast_sincos, both near libm") {
  // update_joint_trig (four lanes) and fast_sincos (scalar) share their
  // reduction and polynomials; they must give the same bits. Angles over
  // several turns, both signs, plus ones that go to libm (huge, infinite).
  const ArmModel model = natmo::builtin_robot("panda_arm");
  ArmData data(model);
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> angle(-20.0, 20.0);
  double worst = 0.0;
  for (int trial = 0; trial < 2000; ++trial) {
    VectorXd q(model.dof());
    for (int j = 0; j < model.dof(); ++j) q[j] = angle(rng);
    if (trial == 0) q[2] = 1e7;  // beyond the reduction's range: libm
    if (trial == 1) q[5] = M_PI / 4;
    natmo::detail::update_joint_trig(data, q);
    for (int j = 0; j < model.dof(); ++j) {
      double s = 0.0, c = 0.0;
      natmo::detail::fast_sincos(q[j], s, c);
      CHECK(data.sin_q[j] == s);
      CHECK(data.cos_q[j] == c);
      worst = std::max(
          {worst, std::abs(s - std::sin(q[j])), std::abs(c - std::cos(q[j]))});
    }
  }
  CHECK(worst < 5e-16);
}

TEST_CASE(
    "a chain of 1000 joints: kinematics and dynamics are fast and finite") {
  // Models are not bounded in length: a long chain must load and run its
  // recursions in O(n) (RNEA, ABA) and O(n^2) (CRBA), without a crash.
  natmo::testing::RandomArmOptions options;
  options.dof = 1000;
  const auto begin = std::chrono::steady_clock::now();
  const ArmModel model = natmo::testing::random_arm(17, options);
  REQUIRE(model.dof() == 1000);
  ArmData data(model);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-0.05, 0.05);
  VectorXd q(model.dof()), qd(model.dof()), qdd(model.dof());
  for (int j = 0; j < model.dof(); ++j) {
    q[j] = unit(rng);
    qd[j] = unit(rng);
    qdd[j] = unit(rng);
  }
  natmo::forward_kinematics(model, data, q);
  const Eigen::Isometry3d tip = natmo::frame_pose(model, data, model.tip_frame);
  CHECK(tip.matrix().allFinite());
  MatrixXd jacobian(6, model.dof());
  natmo::frame_jacobian(model, data, model.tip_frame, jacobian);
  CHECK(jacobian.allFinite());

  const VectorXd tau = natmo::rnea(model, data, q, qd, qdd);
  const VectorXd g = natmo::gravity(model, data, q);
  const VectorXd c = natmo::coriolis(model, data, q, qd);
  const MatrixXd m = natmo::mass_matrix(model, data, q);
  REQUIRE(tau.allFinite());
  REQUIRE(m.allFinite());
  CHECK((m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * m.norm());
  CHECK(m.diagonal().minCoeff() > 0.0);
  // tau = M qdd + C qd + g, the three computed separately (M qdd is a
  // matrix-vector product, no blocked kernel).
  const VectorXd rebuilt = m * qdd + c + g;
  CHECK((rebuilt - tau).norm() <= 1e-9 * (1.0 + tau.norm()));
  // ABA inverts RNEA.
  const VectorXd back = natmo::forward_dynamics_aba(model, data, q, qd, tau);
  REQUIRE(back.allFinite());
  CHECK((back - qdd).norm() <= 1e-6 * (1.0 + qdd.norm()));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count();
  CHECK(seconds < 5.0);
}

TEST_CASE("set_body_inertial makes the data the model's with that inertial") {
  // A payload estimate changes the tip body's inertial online: the data's
  // constants follow, and the dynamics are those of a model built with it.
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  natmo::Payload payload;
  payload.mass = 1.5;
  payload.com = Eigen::Vector3d(0.01, -0.02, 0.06);
  payload.inertia = Eigen::Vector3d(0.002, 0.003, 0.001).asDiagonal();
  const natmo::ArmModel carrying = natmo::with_payload(model, payload);
  const natmo::Frame& tip = model.frames[model.tip_frame];
  natmo::Inertial added;
  added.mass = payload.mass;
  added.com = payload.com;
  added.inertia = payload.inertia;
  natmo::ArmData data(model), reference(carrying);
  data.set_body_inertial(tip.body, model.joints[tip.body].inertial +
                                       added.transformed(tip.placement));
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q(model.dof()), qd(model.dof());
    for (int j = 0; j < model.dof(); ++j) {
      q[j] = u(rng);
      qd[j] = u(rng);
    }
    const Eigen::MatrixXd m = natmo::mass_matrix(model, data, q);
    const Eigen::MatrixXd m_ref = natmo::mass_matrix(carrying, reference, q);
    CHECK((m - m_ref).norm() <= 1e-12 * (1.0 + m_ref.norm()));
    const Eigen::VectorXd b = natmo::nonlinear_effects(model, data, q, qd);
    const Eigen::VectorXd b_ref =
        natmo::nonlinear_effects(carrying, reference, q, qd);
    CHECK((b - b_ref).norm() <= 1e-12 * (1.0 + b_ref.norm()));
  }
  CHECK_THROWS_AS(data.set_body_inertial(model.dof(), added),
                  std::out_of_range);
}
