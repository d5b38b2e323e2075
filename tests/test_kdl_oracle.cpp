// natmo's kinematics and dynamics against an independent oracle: Orocos KDL,
// fed from the same URDF text through urdfdom by tests/kdl_chain.cpp (no
// natmo model code in between). Every built-in robot, seeded random states.
//
// Tolerances: kinematic quantities (poses, Jacobian entries; metres and
// radians, all of order 1) absolutely to 1e-9. Dynamic quantities (M, g,
// C qd, RNE torques) to 1e-9 relative to the largest magnitude of the KDL
// value, or absolutely when that is below 1: |natmo - kdl|_max <= 1e-9 *
// max(1, |kdl|_max). Forward dynamics goes through a solve with M, so it gets
// 1e-8 on the same relative scale.
#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "kdl_chain.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"

namespace {

using natmo::testing::kdl_chain_from_urdf;
using natmo::testing::KdlChain;

constexpr int kStatesPerRobot = 64;
constexpr double kKinematicsTol = 1e-9;
constexpr double kDynamicsRelTol = 1e-9;
constexpr double kForwardDynamicsRelTol = 1e-8;

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    out.translation()[r] = f.p(r);
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = f.M(r, c);
  }
  return out;
}

KDL::JntArray to_kdl(const Eigen::VectorXd& v) {
  KDL::JntArray out(static_cast<unsigned>(v.size()));
  out.data = v;
  return out;
}

double pose_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::max((a.translation() - b.translation()).cwiseAbs().maxCoeff(),
                  (a.linear() - b.linear()).cwiseAbs().maxCoeff());
}

// |a - b|_max / max(1, |b|_max): relative where the reference is large.
template <typename A, typename B>
double scaled_error(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// The KDL solvers of one chain; they keep references to it, so they live
// together.
struct KdlOracle {
  KdlOracle(KdlChain chain_in, const Eigen::Vector3d& gravity)
      : kc(std::move(chain_in)),
        g(gravity.x(), gravity.y(), gravity.z()),
        fk(kc.chain),
        jac(kc.chain),
        dyn(kc.chain, g),
        rne(kc.chain, g) {}
  KdlChain kc;
  KDL::Vector g;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
};

struct State {
  Eigen::VectorXd q, qd, qdd;
};

// Positions within the joint limits (a 2 pi range when there are none),
// velocities within the velocity limits (3 rad/s or m/s at most: far beyond
// is no more informative), accelerations in [-5, 5].
State random_state(const natmo::ArmModel& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int n = model.dof();
  State s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (int i = 0; i < n; ++i) {
    const natmo::Joint& joint = model.joints[i];
    const double lo = std::max(joint.lower, -M_PI);
    const double hi = std::min(joint.upper, M_PI);
    s.q[i] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * unit(rng);
    s.qd[i] = std::min(joint.velocity_limit, 3.0) * unit(rng);
    s.qdd[i] = 5.0 * unit(rng);
  }
  return s;
}

// Worst error seen per quantity, reported in one place per robot.
struct WorstErrors {
  std::map<std::string, double> worst;
  void note(const std::string& what, double err) {
    double& w = worst[what];
    w = std::max(w, err);
  }
};

void print_worst(const std::string& robot, const WorstErrors& errors) {
  if (std::getenv("NATMO_KDL_VERBOSE") == nullptr) return;
  std::printf("%-10s", robot.c_str());
  for (const auto& [what, err] : errors.worst)
    std::printf("  %s %.1e", what.c_str(), err);
  std::printf("\n");
}

// Compares natmo and KDL for one model and its URDF text; returns the worst
// errors. `expect_agreement` false: only measure (for the sensitivity test).
WorstErrors compare_with_kdl(const std::string& label,
                             const natmo::ArmModel& model,
                             const std::string& urdf, unsigned seed,
                             bool expect_agreement = true) {
  INFO("robot " << label << " (base '" << model.base_link << "', tip '"
                << model.tip_link << "')");
  KdlOracle oracle(kdl_chain_from_urdf(urdf, model.base_link, model.tip_link),
                   model.gravity);
  // The same chain with armature as KDL joint inertia, for forward dynamics.
  natmo::testing::KdlChainOptions with_rotors;
  for (const natmo::Joint& joint : model.joints)
    with_rotors.joint_inertia[joint.name] = joint.armature;
  const KdlChain rotor_chain =
      kdl_chain_from_urdf(urdf, model.base_link, model.tip_link, with_rotors);
  KDL::ChainFdSolver_RNE& kdl_fd =
      natmo::testing::kdl_forward_dynamics(rotor_chain.chain, oracle.g);

  const int n = model.dof();
  std::vector<std::string> natmo_joint_names;
  for (const natmo::Joint& joint : model.joints)
    natmo_joint_names.push_back(joint.name);
  REQUIRE(oracle.kc.joint_names == natmo_joint_names);
  REQUIRE(static_cast<int>(oracle.kc.chain.getNrOfJoints()) == n);

  // Every segment's tip link must be a natmo frame: FK of each of them.
  const int segments = static_cast<int>(oracle.kc.chain.getNrOfSegments());
  std::vector<int> segment_frame(segments);
  for (int s = 0; s < segments; ++s) {
    const auto frame = model.find_frame(oracle.kc.segment_links[s]);
    INFO("link '" << oracle.kc.segment_links[s] << "'");
    REQUIRE(frame.has_value());
    segment_frame[s] = *frame;
  }
  const auto tip_frame = model.find_frame(model.tip_link);
  REQUIRE(tip_frame.has_value());

  natmo::ArmData data(model);
  const Eigen::VectorXd armature = model.armature();
  Eigen::MatrixXd natmo_jacobian(6, n);
  KDL::Jacobian kdl_jacobian(static_cast<unsigned>(n));
  KDL::JntSpaceInertiaMatrix kdl_mass(static_cast<unsigned>(n));
  KDL::JntArray kdl_gravity(n), kdl_coriolis(n), kdl_tau(n), kdl_qdd(n);
  KDL::Wrenches no_external_force(segments, KDL::Wrench::Zero());
  std::vector<KDL::Frame> kdl_segment_poses(segments);
  std::mt19937 rng(seed);
  WorstErrors errors;

  for (int k = 0; k < kStatesPerRobot; ++k) {
    const State s = random_state(model, rng);
    INFO("state " << k << ": q = " << s.q.transpose());
    const KDL::JntArray q = to_kdl(s.q), qd = to_kdl(s.qd), qdd = to_kdl(s.qdd);

    // Kinematics.
    natmo::forward_kinematics(model, data, s.q);
    REQUIRE(oracle.fk.JntToCart(q, kdl_segment_poses) >= 0);
    for (int seg = 0; seg < segments; ++seg) {
      const double err =
          pose_error(natmo::frame_pose(model, data, segment_frame[seg]),
                     to_eigen(kdl_segment_poses[seg]));
      errors.note("fk_links", err);
      INFO("frame of link '" << oracle.kc.segment_links[seg] << "'");
      if (expect_agreement) CHECK(err <= kKinematicsTol);
    }
    KDL::Frame kdl_tip;
    REQUIRE(oracle.fk.JntToCart(q, kdl_tip) >= 0);
    const double tip_err = pose_error(
        natmo::frame_pose(model, data, *tip_frame), to_eigen(kdl_tip));
    errors.note("fk_tip", tip_err);
    if (expect_agreement) CHECK(tip_err <= kKinematicsTol);

    natmo::frame_jacobian(model, data, *tip_frame, natmo_jacobian);
    REQUIRE(oracle.jac.JntToJac(q, kdl_jacobian) >= 0);
    const double jac_err =
        (natmo_jacobian - kdl_jacobian.data).cwiseAbs().maxCoeff();
    errors.note("jacobian", jac_err);
    if (expect_agreement) CHECK(jac_err <= kKinematicsTol);

    // Dynamics. KDL's chain has no rotor inertia: natmo's armature is added
    // to (or taken off) the natmo side where it appears.
    REQUIRE(oracle.dyn.JntToMass(q, kdl_mass) >= 0);
    const Eigen::MatrixXd natmo_mass = natmo::mass_matrix(model, data, s.q);
    const Eigen::MatrixXd rigid_mass =
        natmo_mass - Eigen::MatrixXd(armature.asDiagonal());
    const double mass_err = scaled_error(rigid_mass, kdl_mass.data);
    errors.note("mass", mass_err);
    if (expect_agreement) CHECK(mass_err <= kDynamicsRelTol);

    REQUIRE(oracle.dyn.JntToGravity(q, kdl_gravity) >= 0);
    const double gravity_err =
        scaled_error(natmo::gravity(model, data, s.q), kdl_gravity.data);
    errors.note("gravity", gravity_err);
    if (expect_agreement) CHECK(gravity_err <= kDynamicsRelTol);

    REQUIRE(oracle.dyn.JntToCoriolis(q, qd, kdl_coriolis) >= 0);
    const double coriolis_err = scaled_error(
        natmo::coriolis(model, data, s.q, s.qd), kdl_coriolis.data);
    errors.note("coriolis", coriolis_err);
    if (expect_agreement) CHECK(coriolis_err <= kDynamicsRelTol);

    REQUIRE(oracle.rne.CartToJnt(q, qd, qdd, no_external_force, kdl_tau) >= 0);
    const Eigen::VectorXd kdl_tau_with_rotors =
        kdl_tau.data + armature.cwiseProduct(s.qdd);
    const double rnea_err = scaled_error(
        natmo::rnea(model, data, s.q, s.qd, s.qdd), kdl_tau_with_rotors);
    errors.note("rnea", rnea_err);
    if (expect_agreement) CHECK(rnea_err <= kDynamicsRelTol);

    // Forward dynamics at the torque that RNEA gives for qdd: both must
    // return (close to) qdd; compare them with each other.
    const KDL::JntArray tau = to_kdl(kdl_tau_with_rotors);
    REQUIRE(kdl_fd.CartToJnt(q, qd, tau, no_external_force, kdl_qdd) >= 0);
    const double fd_err =
        scaled_error(natmo::forward_dynamics(model, data, s.q, s.qd, tau.data),
                     kdl_qdd.data);
    errors.note("forward_dyn", fd_err);
    if (expect_agreement) CHECK(fd_err <= kForwardDynamicsRelTol);
  }
  print_worst(label, errors);
  return errors;
}

// A small arm of our own that has what the built-ins may lack: a prismatic
// joint, a continuous joint, a fixed joint in the middle of the chain with
// mass on the fixed link, tilted inertial frames, an off-chain finger on a
// prismatic joint and a massive link beyond the tip.
constexpr const char* kFixtureUrdf = R"(<?xml version="1.0"?>
<robot name="oracle_fixture">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.01 -0.02 0.15" rpy="0.3 -0.2 0.1"/><mass value="3.0"/>
      <inertia ixx="0.05" ixy="0.002" ixz="-0.003" iyy="0.04" iyz="0.001" izz="0.02"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.2 0.01 0.0" rpy="0 0.4 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.001" iyy="0.03" iyz="0.0" izz="0.03"/></inertial>
  </link>
  <link name="bracket">
    <inertial><origin xyz="0.0 0.03 0.02" rpy="0 0 0.7"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.002" iyz="0.0" izz="0.002"/></inertial>
  </link>
  <link name="slider">
    <inertial><origin xyz="0.0 0.0 0.05" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.004" ixy="0.0" ixz="0.0" iyy="0.004" iyz="0.0" izz="0.001"/></inertial>
  </link>
  <link name="wrist">
    <inertial><origin xyz="0.0 0.02 0.03" rpy="-0.5 0.1 0.2"/><mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0.0" iyy="0.003" iyz="0.0002" izz="0.001"/></inertial>
  </link>
  <link name="finger">
    <inertial><origin xyz="0.0 0.01 0.02" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/></inertial>
  </link>
  <link name="tool"/>
  <link name="camera">
    <inertial><origin xyz="0.03 0.0 0.0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0.0" ixz="0.0" iyy="0.0002" iyz="0.0" izz="0.0002"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.3" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" effort="80" velocity="2.0"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="0.05 0 0.3" rpy="1.5707963 0 0"/>
    <axis xyz="0.3 0.8 -0.2"/>
  </joint>
  <joint name="bracket_mount" type="fixed">
    <parent link="l2"/><child link="bracket"/><origin xyz="0.4 0.0 0.02" rpy="0.1 0.2 -0.3"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="bracket"/><child link="slider"/><origin xyz="0 0.05 0" rpy="0 -0.6 0"/>
    <axis xyz="0 0 -1"/><limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
  <joint name="twist" type="revolute">
    <parent link="slider"/><child link="wrist"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-1.5" upper="1.5" effort="10" velocity="3.0"/>
  </joint>
  <joint name="finger_joint" type="prismatic">
    <parent link="wrist"/><child link="finger"/><origin xyz="0 0.02 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="wrist"/><child link="tool"/><origin xyz="0 0 0.12" rpy="3.14159 0 0"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="tool"/><child link="camera"/><origin xyz="0.02 0 -0.01" rpy="0 0.3 0"/>
  </joint>
</robot>
)";

}  // namespace

TEST_CASE(
    "KDL oracle conventions: Jacobian is [linear; angular] at the tip, base frame",
    "[kdl]") {
  // Checks the oracle itself against finite differences of its own FK, so
  // that a misread KDL convention cannot pass as agreement.
  const KdlChain kc = kdl_chain_from_urdf(kFixtureUrdf, "base", "tool");
  REQUIRE(kc.chain.getNrOfJoints() == 4);
  KDL::ChainFkSolverPos_recursive fk(kc.chain);
  KDL::ChainJntToJacSolver jac_solver(kc.chain);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  for (int k = 0; k < 10; ++k) {
    KDL::JntArray q(4);
    for (int i = 0; i < 4; ++i) q(i) = angle(rng);
    KDL::Jacobian jac(4);
    REQUIRE(jac_solver.JntToJac(q, jac) >= 0);
    const double h = 1e-6;
    for (int i = 0; i < 4; ++i) {
      KDL::JntArray qp = q, qm = q;
      qp(i) += h;
      qm(i) -= h;
      KDL::Frame fp, fm, f0;
      fk.JntToCart(qp, fp);
      fk.JntToCart(qm, fm);
      fk.JntToCart(q, f0);
      const Eigen::Isometry3d ep = to_eigen(fp), em = to_eigen(fm),
                              e0 = to_eigen(f0);
      const Eigen::Vector3d linear =
          (ep.translation() - em.translation()) / (2 * h);
      // Angular velocity in the base frame: vee((dR/dq) R^T).
      const Eigen::Matrix3d omega_hat =
          (ep.linear() - em.linear()) / (2 * h) * e0.linear().transpose();
      const Eigen::Vector3d angular(omega_hat(2, 1), omega_hat(0, 2),
                                    omega_hat(1, 0));
      CHECK((jac.data.col(i).head<3>() - linear).cwiseAbs().maxCoeff() < 1e-8);
      CHECK((jac.data.col(i).tail<3>() - angular).cwiseAbs().maxCoeff() < 1e-8);
    }
  }
}

TEST_CASE("KDL oracle conventions: converter keeps all the mass", "[kdl]") {
  // The finger hangs off the chain and the camera lies beyond the tip: both
  // must be merged into a segment, not dropped.
  const KdlChain kc = kdl_chain_from_urdf(kFixtureUrdf, "base", "tool");
  double total = 0.0;
  for (unsigned s = 0; s < kc.chain.getNrOfSegments(); ++s)
    total += kc.chain.getSegment(s).getInertia().getMass();
  // Every link of the fixture but the base: 3 + 2 + 0.5 + 1.2 + 0.8 + 0.1 +
  // 0.3.
  CHECK(total == Approx(7.9).epsilon(1e-12));
  CHECK(kc.segment_links == std::vector<std::string>{"l1", "l2", "bracket",
                                                     "slider", "wrist",
                                                     "tool"});
  CHECK(kc.joint_names ==
        std::vector<std::string>{"shoulder", "elbow", "extend", "twist"});
  CHECK_THROWS_WITH(kdl_chain_from_urdf(kFixtureUrdf, "base", "nose"),
                    Catch::Contains("no link 'nose'"));
  CHECK_THROWS_WITH(kdl_chain_from_urdf(kFixtureUrdf, "tool", "l1"),
                    Catch::Contains("not an ancestor"));
}

TEST_CASE(
    "natmo agrees with KDL on an arm with prismatic, fixed and off-chain links",
    "[kdl]") {
  const natmo::ArmModel model =
      natmo::load_urdf_string(kFixtureUrdf, "oracle_fixture", "", "tool");
  REQUIRE(model.dof() == 4);
  compare_with_kdl("fixture", model, kFixtureUrdf, 1001);
}

TEST_CASE("natmo agrees with KDL on every built-in robot", "[kdl]") {
  const std::vector<std::string> names = natmo::builtin_robot_names();
  REQUIRE(!names.empty());
  unsigned seed = 2024;
  for (const std::string& name : names) {
    const natmo::ArmModel model = natmo::builtin_robot(name);
    compare_with_kdl(name, model, natmo::builtin_robot_urdf(name), seed++);
  }
}

TEST_CASE("the KDL comparison detects small model errors", "[kdl]") {
  // A comparison that cannot fail proves nothing: change the natmo side's
  // URDF by a little and the errors must exceed the tolerances.
  auto perturbed = [](const std::string& from, const std::string& to) {
    std::string urdf = kFixtureUrdf;
    const std::size_t at = urdf.find(from);
    REQUIRE(at != std::string::npos);
    urdf.replace(at, from.size(), to);
    return natmo::load_urdf_string(urdf, "perturbed", "", "tool");
  };
  SECTION("a mass 1e-6 relative off") {
    const WorstErrors errors = compare_with_kdl(
        "mass-perturbed",
        perturbed(R"(<mass value="1.2"/>)", R"(<mass value="1.2000012"/>)"),
        kFixtureUrdf, 5, false);
    CHECK(errors.worst.at("mass") > 10 * kDynamicsRelTol);
    CHECK(errors.worst.at("gravity") > 10 * kDynamicsRelTol);
    CHECK(errors.worst.at("rnea") > 10 * kDynamicsRelTol);
    CHECK(errors.worst.at("fk_tip") <= kKinematicsTol);
  }
  SECTION("a joint origin 1e-7 m off") {
    const WorstErrors errors = compare_with_kdl(
        "origin-perturbed",
        perturbed(R"(<origin xyz="0 0 0.1" rpy="0 0 0"/>)",
                  R"(<origin xyz="0 0 0.1000001" rpy="0 0 0"/>)"),
        kFixtureUrdf, 6, false);
    CHECK(errors.worst.at("fk_tip") > 10 * kKinematicsTol);
    CHECK(errors.worst.at("fk_links") > 10 * kKinematicsTol);
  }
}
