// The DH builder against the built-in URDFs of the same arms, and the
// built-ins' dynamics against published and hand-derived figures.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"

namespace {

using natmo::ArmModel;
using natmo::DhConvention;
using natmo::DhRow;
using natmo::DhTable;

constexpr double kPi = 3.141592653589793;

Eigen::Matrix3d symmetric(double xx, double xy, double xz, double yy, double yz,
                          double zz) {
  Eigen::Matrix3d m;
  m << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  return m;
}

// PUMA 560 as the Robotics Toolbox for Python writes it (Puma560.py; numbers
// of Corke & Armstrong-Helouvry 1994), typed here from that table, so that
// the DH builder and robots/puma560.urdf are checked against each other.
DhTable puma560_dh() {
  struct Row {
    double d, a, alpha, m, r[3], I[6], jm,
        gear;  // I: RTB order Ixx Iyy Izz Ixy Iyz Ixz
    double qlim_deg;
  };
  const Row rows[6] = {
      {0.67183,
       0,
       kPi / 2,
       0,
       {0, 0, 0},
       {0, 0.35, 0, 0, 0, 0},
       200e-6,
       -62.6111,
       160},
      {0,
       0.4318,
       0,
       17.4,
       {-0.3638, 0.006, 0.2275},
       {0.13, 0.524, 0.539, 0, 0, 0},
       200e-6,
       107.815,
       110},
      {0.15005,
       0.0203,
       -kPi / 2,
       4.8,
       {-0.0203, -0.0141, 0.070},
       {0.066, 0.086, 0.0125, 0, 0, 0},
       200e-6,
       -53.7063,
       135},
      {0.4318,
       0,
       kPi / 2,
       0.82,
       {0, 0.019, 0},
       {1.8e-3, 1.3e-3, 1.8e-3, 0, 0, 0},
       33e-6,
       76.0364,
       266},
      {0,
       0,
       -kPi / 2,
       0.34,
       {0, 0, 0},
       {0.3e-3, 0.4e-3, 0.3e-3, 0, 0, 0},
       33e-6,
       71.923,
       100},
      {0,
       0,
       0,
       0.09,
       {0, 0, 0.032},
       {0.15e-3, 0.15e-3, 0.04e-3, 0, 0, 0},
       33e-6,
       76.686,
       266},
  };
  DhTable table;
  table.name = "puma560_dh";
  table.convention = DhConvention::kStandard;
  for (const Row& row : rows) {
    DhRow dh;
    dh.d = row.d;
    dh.a = row.a;
    dh.alpha = row.alpha;
    dh.inertial.mass = row.m;
    dh.inertial.com = Eigen::Vector3d(row.r[0], row.r[1], row.r[2]);
    dh.inertial.inertia =
        symmetric(row.I[0], row.I[3], row.I[5], row.I[1], row.I[4], row.I[2]);
    dh.armature = row.gear * row.gear * row.jm;
    dh.lower = -row.qlim_deg * kPi / 180;
    dh.upper = row.qlim_deg * kPi / 180;
    table.rows.push_back(dh);
  }
  return table;
}

// Franka Panda, modified DH and inertials of Gaz et al., RA-L 2019 (rows:
// a_{i-1}, d_i, alpha_{i-1}, mass, COM, inertia Ixx Ixy Ixz Iyy Iyz Izz).
DhTable panda_mdh() {
  struct Row {
    double a, d, alpha, m, c[3], I[6];
  };
  const Row rows[7] = {
      {0.0,
       0.333,
       0.0,
       4.970684,
       {0.003875, 0.002081, 0.0},
       {0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117}},
      {0.0,
       0.0,
       -kPi / 2,
       0.646926,
       {-0.003141, -0.02872, 0.003495},
       {0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995}},
      {0.0,
       0.316,
       kPi / 2,
       3.228604,
       {0.027518, 0.039252, -0.066502},
       {0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083}},
      {0.0825,
       0.0,
       kPi / 2,
       3.587895,
       {-0.05317, 0.104419, 0.027454},
       {0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323}},
      {-0.0825,
       0.384,
       -kPi / 2,
       1.225946,
       {-0.011953, 0.041065, -0.038437},
       {0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627}},
      {0.0,
       0.0,
       kPi / 2,
       1.666555,
       {0.060149, -0.014117, -0.010517},
       {0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433}},
      {0.088,
       0.0,
       kPi / 2,
       0.735522,
       {0.010517, -0.004252, 0.061597},
       {0.012516, -0.000428, -0.001196, 0.010027, -0.000741, 0.004815}},
  };
  DhTable table;
  table.name = "panda_mdh";
  table.convention = DhConvention::kModified;
  for (const Row& row : rows) {
    DhRow dh;
    dh.a = row.a;
    dh.d = row.d;
    dh.alpha = row.alpha;
    dh.inertial.mass = row.m;
    dh.inertial.com = Eigen::Vector3d(row.c[0], row.c[1], row.c[2]);
    dh.inertial.inertia =
        symmetric(row.I[0], row.I[1], row.I[2], row.I[3], row.I[4], row.I[5]);
    dh.lower = -2.8;
    dh.upper = 2.8;
    table.rows.push_back(dh);
  }
  table.tool = Eigen::Translation3d(0, 0, 0.107);
  return table;
}

Eigen::VectorXd random_q(const ArmModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const double lo = std::max(model.joints[i].lower, -kPi);
    const double hi = std::min(model.joints[i].upper, kPi);
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// FK of the named frame pairs, M and g of the two models agree at random q.
void check_agreement(
    const ArmModel& dh, const ArmModel& urdf,
    const std::vector<std::pair<std::string, std::string>>& frames) {
  REQUIRE(dh.dof() == urdf.dof());
  natmo::ArmData dh_data(dh), urdf_data(urdf);
  std::mt19937 rng(20260513);
  for (int trial = 0; trial < 25; ++trial) {
    const Eigen::VectorXd q = random_q(urdf, rng);
    INFO("trial " << trial << " q = " << q.transpose());
    natmo::forward_kinematics(dh, dh_data, q);
    natmo::forward_kinematics(urdf, urdf_data, q);
    for (const auto& [dh_frame, urdf_frame] : frames) {
      INFO(dh_frame << " vs " << urdf_frame);
      REQUIRE(dh.find_frame(dh_frame).has_value());
      REQUIRE(urdf.find_frame(urdf_frame).has_value());
      const Eigen::Isometry3d a =
          natmo::frame_pose(dh, dh_data, *dh.find_frame(dh_frame));
      const Eigen::Isometry3d b =
          natmo::frame_pose(urdf, urdf_data, *urdf.find_frame(urdf_frame));
      CHECK((a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-9);
    }
    const Eigen::MatrixXd m_dh = natmo::mass_matrix(dh, dh_data, q);
    const Eigen::MatrixXd m_urdf = natmo::mass_matrix(urdf, urdf_data, q);
    CHECK((m_dh - m_urdf).cwiseAbs().maxCoeff() < 1e-9);
    const Eigen::VectorXd g_dh = natmo::gravity(dh, dh_data, q);
    const Eigen::VectorXd g_urdf = natmo::gravity(urdf, urdf_data, q);
    CHECK((g_dh - g_urdf).cwiseAbs().maxCoeff() < 1e-9);
  }
}

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<int>(values.size()));
  int i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

}  // namespace

TEST_CASE("PUMA 560: the DH table and robots/puma560.urdf agree",
          "[robots][dh]") {
  const ArmModel dh = natmo::build_dh_model(puma560_dh());
  const ArmModel urdf = natmo::builtin_robot("puma560");
  CHECK(dh.tip_link == "tool");
  for (int i = 0; i < 6; ++i) {
    CHECK(dh.joints[i].name == "joint" + std::to_string(i + 1));
    CHECK(dh.joints[i].armature ==
          Approx(urdf.joints[i].armature).epsilon(1e-12));
  }
  check_agreement(dh, urdf,
                  {{"link0", "link0"},
                   {"link1", "link1"},
                   {"link2", "link2"},
                   {"link3", "link3"},
                   {"link4", "link4"},
                   {"link5", "link5"},
                   {"link6", "link6"},
                   {"tool", "tool"}});
}

TEST_CASE("Panda: Gaz et al.'s MDH table and robots/panda_arm.urdf agree",
          "[robots][dh]") {
  const ArmModel dh = natmo::build_dh_model(panda_mdh());
  const ArmModel urdf = natmo::builtin_robot("panda_arm");
  std::vector<std::pair<std::string, std::string>> frames;
  for (int i = 0; i <= 7; ++i) {
    frames.emplace_back("link" + std::to_string(i),
                        "panda_link" + std::to_string(i));
  }
  frames.emplace_back("tool", "panda_link8");
  check_agreement(dh, urdf, frames);
}

TEST_CASE("PUMA 560 gravity torque at the nominal poses", "[robots][dh]") {
  const ArmModel model = natmo::builtin_robot("puma560");
  natmo::ArmData data(model);
  const double g = 9.81;
  // Hand derivation at qz = 0: joint 2 and 3 axes are horizontal (-y0); the
  // holding torque is g * sum m_k * (x of COM k - x of the axis). With the DH
  // table: COM2 x = a2 + r2x; COM3 x = a2 + a3 + r3x; links 4-6 at a2 + a3.
  const double a2 = 0.4318, a3 = 0.0203;
  const double m2 = 17.4, m3 = 4.8, m4 = 0.82, m5 = 0.34, m6 = 0.09;
  const double r2x = -0.3638, r3x = -0.0203, r3z = 0.070, r4y = 0.019,
               r6z = 0.032, d4 = 0.4318;
  const double wrist = m4 + m5 + m6;
  const Eigen::VectorXd qz_hand =
      vec({0, g * (m2 * (a2 + r2x) + m3 * (a2 + a3 + r3x) + wrist * (a2 + a3)),
           g * (m3 * (a3 + r3x) + wrist * a3), 0, 0, 0});
  // qs = (0, 0, -pi/2, ...): the forearm points along +x; each wrist COM's
  // lever about joint 3 is its height above joint 3 at qz.
  const double lever3 = m3 * r3z + m4 * (d4 + r4y) + m5 * d4 + m6 * (d4 + r6z);
  const Eigen::VectorXd qs_hand =
      vec({0, g * (m2 * (a2 + r2x) + (m3 + wrist) * a2 + lever3), g * lever3, 0,
           g * m6 * r6z, 0});
  // qr = (0, pi/2, -pi/2, ...): the upper arm is vertical, the forearm as at
  // qz.
  const Eigen::VectorXd qr_hand =
      vec({0, g * (-m2 * 0.006 + m3 * (a3 + r3x) + wrist * a3),
           g * (m3 * (a3 + r3x) + wrist * a3), 0, 0, 0});

  const Eigen::VectorXd qz = vec({0, 0, 0, 0, 0, 0});
  const Eigen::VectorXd qr = vec({0, kPi / 2, -kPi / 2, 0, 0, 0});
  const Eigen::VectorXd qs = vec({0, 0, -kPi / 2, 0, 0, 0});
  const Eigen::VectorXd qn = vec({0, kPi / 4, kPi, 0, kPi / 4, 0});
  CHECK((natmo::gravity(model, data, qz) - qz_hand).cwiseAbs().maxCoeff() <
        1e-9);
  CHECK((natmo::gravity(model, data, qs) - qs_hand).cwiseAbs().maxCoeff() <
        1e-9);
  CHECK((natmo::gravity(model, data, qr) - qr_hand).cwiseAbs().maxCoeff() <
        1e-9);

  // Published figures, 4 decimals: qz, qs, qr as printed for gravload() in
  // P. Corke, Robotics, Vision and Control (Springer 2011), Sec. 9.2 (our hand
  // derivation above reproduces them); qn from the Robotics Toolbox for
  // Python's test suite (tests/test_DHRobot.py, test_gravload: [-0.0000,
  // 31.6399, 6.0351, 0.0000, 0.0283, 0]), also printed by RTSX's gravload help.
  const double tol = 6e-5;
  CHECK((natmo::gravity(model, data, qz) - vec({0, 37.4837, 0.2489, 0, 0, 0}))
            .cwiseAbs()
            .maxCoeff() < tol);
  CHECK((natmo::gravity(model, data, qs) -
         vec({0, 46.0069, 8.7722, 0, 0.0283, 0}))
            .cwiseAbs()
            .maxCoeff() < tol);
  CHECK((natmo::gravity(model, data, qr) - vec({0, -0.7752, 0.2489, 0, 0, 0}))
            .cwiseAbs()
            .maxCoeff() < tol);
  CHECK((natmo::gravity(model, data, qn) -
         vec({0, 31.6399, 6.0351, 0, 0.0283, 0}))
            .cwiseAbs()
            .maxCoeff() < tol);
}

TEST_CASE("PUMA 560 mass matrix at qn, armature included, as RTB publishes",
          "[robots][dh]") {
  // Robotics Toolbox for Python, tests/test_DHRobot.py, test_inertia (4
  // decimals).
  Eigen::Matrix<double, 6, 6> published;
  published << 3.6594, -0.4044, 0.1006, -0.0025, 0.0000, -0.0000,  //
      -0.4044, 4.4137, 0.3509, 0.0000, 0.0024, 0.0000,             //
      0.1006, 0.3509, 0.9378, 0.0000, 0.0015, 0.0000,              //
      -0.0025, 0.0000, 0.0000, 0.1925, 0.0000, 0.0000,             //
      0.0000, 0.0024, 0.0015, 0.0000, 0.1713, 0.0000,              //
      -0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.1941;
  const ArmModel model = natmo::builtin_robot("puma560");
  natmo::ArmData data(model);
  const Eigen::MatrixXd m =
      natmo::mass_matrix(model, data, vec({0, kPi / 4, kPi, 0, kPi / 4, 0}));
  CHECK((m - published).cwiseAbs().maxCoeff() < 6e-5);
}

TEST_CASE("planar arms: gravity acts in the plane, closed form",
          "[robots][dh]") {
  std::mt19937 rng(7);
  for (int n : {2, 3}) {
    const ArmModel model =
        natmo::builtin_robot("planar" + std::to_string(n) + "r");
    natmo::ArmData data(model);
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q = random_q(model, rng);
      // Joint i sits at the end of link i - 1; COM k at the end of link k.
      std::vector<double> x(n + 1, 0.0);  // x[k]: end of link k (x[0]: base)
      double angle = 0.0;
      for (int k = 1; k <= n; ++k) {
        angle += q[k - 1];
        x[k] = x[k - 1] + std::cos(angle);
      }
      Eigen::VectorXd expected = Eigen::VectorXd::Zero(n);
      for (int i = 0; i < n; ++i) {
        for (int k = i + 1; k <= n; ++k)
          expected[i] += 9.81 * 1.0 * (x[k] - x[i]);
      }
      CHECK((natmo::gravity(model, data, q) - expected).cwiseAbs().maxCoeff() <
            1e-9);
    }
  }
}

TEST_CASE("the DH builder: prismatic rows, names and input errors",
          "[robots][dh]") {
  DhTable table;
  table.name = "cartesian";
  DhRow slide;
  slide.type = natmo::JointType::kPrismatic;
  slide.alpha = -kPi / 2;
  slide.inertial.mass = 1.0;
  slide.lower = 0.0;
  slide.upper = 0.5;
  DhRow turn;
  turn.a = 0.25;
  turn.inertial.mass = 0.5;
  table.rows = {slide, turn};
  const ArmModel model = natmo::build_dh_model(table);
  REQUIRE(model.dof() == 2);
  CHECK(model.joints[0].name == "joint1");
  CHECK(model.joints[0].type == natmo::JointType::kPrismatic);
  CHECK(model.joints[1].name == "joint2");
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, vec({0.3, kPi / 2}));
  // The slide moves 0.3 along z0 and Rx(-pi/2) makes z1 = +y0; joint 2 turns
  // x1 = x0 by +90 deg about y0 onto -z0, so the 0.25 m link ends at
  // (0, 0, 0.3 - 0.25).
  const Eigen::Isometry3d tool =
      natmo::frame_pose(model, data, model.tip_frame);
  CHECK((tool.translation() - Eigen::Vector3d(0, 0, 0.3 - 0.25)).norm() <
        1e-12);

  DhTable empty;
  CHECK_THROWS_WITH(natmo::build_dh_model(empty),
                    "DH table 'dh_arm' has no rows: give one row per joint");
  DhTable swapped;
  DhRow bad;
  bad.inertial.mass = 1.0;
  bad.lower = 1.0;
  bad.upper = -1.0;
  swapped.rows = {bad};
  CHECK_THROWS_WITH(
      natmo::build_dh_model(swapped),
      "DH table 'dh_arm', row 1 (joint1): lower limit 1 is above upper limit -1; swap them");
}

TEST_CASE("UR5e: robots/ur5e.urdf reproduces UR's published DH kinematics",
          "[robots][dh]") {
  // Universal Robots' DH parameters for the UR5e (the "DH parameters for
  // calculations of kinematics and dynamics" article); the URDF was written
  // from the calibration-style default_kinematics.yaml, whose rounded values
  // (1.570796327, 2e-11 m offsets) allow agreement to about 1e-9 only.
  DhTable table;
  table.name = "ur5e_dh";
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double alpha[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  for (int i = 0; i < 6; ++i) {
    DhRow row;
    row.d = d[i];
    row.a = a[i];
    row.alpha = alpha[i];
    row.inertial.mass = 1.0;
    table.rows.push_back(row);
  }
  const ArmModel dh = natmo::build_dh_model(table);
  const ArmModel urdf = natmo::builtin_robot("ur5e");
  natmo::ArmData dh_data(dh), urdf_data(urdf);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 25; ++trial) {
    const Eigen::VectorXd q = random_q(urdf, rng);
    INFO("q = " << q.transpose());
    natmo::forward_kinematics(dh, dh_data, q);
    natmo::forward_kinematics(urdf, urdf_data, q);
    // The DH base frame is UR's "base", i.e. base_link_inertia.
    const Eigen::Isometry3d base = natmo::frame_pose(
        urdf, urdf_data, *urdf.find_frame("base_link_inertia"));
    for (const char* tool : {"tool0", "wrist_3_link"}) {
      INFO(tool);
      const Eigen::Isometry3d urdf_tool =
          base.inverse() *
          natmo::frame_pose(urdf, urdf_data, *urdf.find_frame(tool));
      const Eigen::Isometry3d dh_tool =
          natmo::frame_pose(dh, dh_data, dh.tip_frame);
      CHECK((urdf_tool.matrix() - dh_tool.matrix()).cwiseAbs().maxCoeff() <
            2e-9);
    }
  }
}

TEST_CASE("iiwa14: the straight-up pose stacks Drake's link offsets",
          "[robots][dh]") {
  const ArmModel model = natmo::builtin_robot("iiwa14");
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, Eigen::VectorXd::Zero(7));
  const Eigen::Isometry3d ee = natmo::frame_pose(model, data, model.tip_frame);
  const double height =
      0.1575 + 0.2025 + 0.2045 + 0.2155 + 0.1845 + 0.2155 + 0.081 + 0.045;
  CHECK((ee.translation() - Eigen::Vector3d(0, 0, height)).norm() < 1e-12);
}
