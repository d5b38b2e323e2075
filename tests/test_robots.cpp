// Robot models: the URDF loader, its <natmo> extension, the built-in robots
// and the error messages users see.
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <string>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"

namespace {

using natmo::ArmModel;
using natmo::ModelError;

std::string fixture(const std::string& name) {
  return std::string(NATMO_SOURCE_DIR) + "/tests/data/" + name;
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ModelError& e) {
    return e.what();
  }
  return "<no ModelError>";
}

std::vector<std::string> joint_names(const ArmModel& model) {
  std::vector<std::string> names;
  for (const auto& joint : model.joints) names.push_back(joint.name);
  return names;
}

int count_shapes(const ArmModel& model, natmo::ShapeKind kind) {
  return static_cast<int>(
      std::count_if(model.collisions.begin(), model.collisions.end(),
                    [&](const auto& s) { return s.kind == kind; }));
}

bool allowed(const ArmModel& model, int a, int b) {
  const std::pair<int, int> pair{std::min(a, b), std::max(a, b)};
  return std::find(model.allowed_collisions.begin(),
                   model.allowed_collisions.end(),
                   pair) != model.allowed_collisions.end();
}

int body_of(const ArmModel& model, const std::string& frame) {
  const auto index = model.find_frame(frame);
  REQUIRE(index.has_value());
  return model.frames[*index].body;
}

}  // namespace

TEST_CASE("the built-in robots are the documented seven", "[robots]") {
  const std::vector<std::string> expected{"iiwa14",   "panda",    "panda_arm",
                                          "planar2r", "planar3r", "puma560",
                                          "ur5e"};
  CHECK(natmo::builtin_robot_names() == expected);
  for (const std::string& name : expected) {
    INFO(name);
    CHECK(natmo::is_builtin_robot(name));
    CHECK_FALSE(natmo::builtin_robot_urdf(name).empty());
    const ArmModel model = natmo::builtin_robot(name);
    CHECK(model.name == name);
    CHECK(model.tip_frame >= 0);
    CHECK(model.frames[model.tip_frame].name == model.tip_link);
    for (const auto& joint : model.joints) {
      INFO(joint.name);
      CHECK(joint.inertial.mass >= 0.0);
      CHECK(joint.lower < joint.upper);
      // Inertia about the COM must be symmetric positive semi-definite.
      CHECK(
          (joint.inertial.inertia - joint.inertial.inertia.transpose()).norm() <
          1e-12);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(
          joint.inertial.inertia);
      CHECK(eig.eigenvalues().minCoeff() > -1e-12);
    }
  }
}

TEST_CASE("standard URDF parsers accept every built-in, <natmo> included",
          "[robots]") {
  for (const std::string& name : natmo::builtin_robot_names()) {
    INFO(name);
    const urdf::ModelInterfaceSharedPtr parsed =
        urdf::parseURDF(natmo::builtin_robot_urdf(name));
    REQUIRE(parsed != nullptr);
    CHECK(parsed->getName() == name);
  }
  CHECK(urdf::parseURDFFile(fixture("features.urdf")) != nullptr);
}

TEST_CASE("panda_arm: Gaz et al. kinematics, franka limits, flange tip",
          "[robots]") {
  const ArmModel model = natmo::builtin_robot("panda_arm");
  REQUIRE(model.dof() == 7);
  CHECK(joint_names(model) ==
        std::vector<std::string>{"panda_joint1", "panda_joint2", "panda_joint3",
                                 "panda_joint4", "panda_joint5", "panda_joint6",
                                 "panda_joint7"});
  CHECK(model.base_link == "panda_link0");
  CHECK(model.tip_link == "panda_link8");
  // franka_description robots/fer joint_limits.yaml.
  const double lower[7] = {-2.8973, -1.7628, -2.8973, -3.0718,
                           -2.8973, -0.0175, -2.8973};
  const double upper[7] = {2.8973, 1.7628, 2.8973, -0.0698,
                           2.8973, 3.7525, 2.8973};
  const double velocity[7] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  const double effort[7] = {87, 87, 87, 87, 12, 12, 12};
  for (int i = 0; i < 7; ++i) {
    INFO(i);
    CHECK(model.joints[i].lower == Approx(lower[i]).margin(1e-12));
    CHECK(model.joints[i].upper == Approx(upper[i]).margin(1e-12));
    CHECK(model.joints[i].velocity_limit == Approx(velocity[i]).margin(1e-12));
    CHECK(model.joints[i].effort_limit == Approx(effort[i]).margin(1e-12));
    CHECK(model.joints[i].armature == 0.0);
    // The sigmoid fit gives positive viscous and Coulomb friction.
    CHECK(model.joints[i].viscous_friction > 0.0);
    CHECK(model.joints[i].coulomb_friction > 0.0);
  }
  // Gaz et al. 2019 link 4 mass.
  CHECK(model.joints[3].inertial.mass == Approx(3.587895).epsilon(1e-12));
  // VAMP's sphere set on the arm links only.
  CHECK(count_shapes(model, natmo::ShapeKind::kSphere) == 37);
  CHECK(static_cast<int>(model.collisions.size()) == 37);
}

TEST_CASE(
    "panda: the hand's tcp is the default tip, spheres and disabled pairs",
    "[robots]") {
  const ArmModel model = natmo::builtin_robot("panda");
  REQUIRE(model.dof() == 7);
  CHECK(model.tip_link == "panda_hand_tcp");
  // 37 arm + 18 hand + 2 x 2 finger spheres (VAMP's panda_spherized.urdf).
  CHECK(count_shapes(model, natmo::ShapeKind::kSphere) == 59);
  // The hand and closed fingers ride on body 6 (link7): arm + hand mass there.
  const double hand_mass = 0.6544 + 2 * 0.0291;
  CHECK(model.joints[6].inertial.mass ==
        Approx(0.735522 + hand_mass).epsilon(1e-12));
  // Adjacent bodies are always allowed; SRDF "Never" pairs map through bodies:
  // panda_link3 (body 2) with panda_hand (body 6), panda_link0 (base) with
  // link4.
  CHECK(allowed(model, 0, 1));
  CHECK(allowed(model, body_of(model, "panda_link3"),
                body_of(model, "panda_hand")));
  CHECK(allowed(model, -1, body_of(model, "panda_link4")));
  CHECK_FALSE(allowed(model, body_of(model, "panda_link1"),
                      body_of(model, "panda_link5")));
  CHECK_FALSE(allowed(model, -1, body_of(model, "panda_link5")));

  // At q = 0 the flange is at (0.088, 0, 0.333 + 0.316 + 0.384 - 0.107) with
  // its z axis down, and the tcp 0.1034 m further along it.
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, Eigen::VectorXd::Zero(7));
  REQUIRE(model.find_frame("panda_link8").has_value());
  const Eigen::Isometry3d flange =
      natmo::frame_pose(model, data, *model.find_frame("panda_link8"));
  CHECK((flange.translation() - Eigen::Vector3d(0.088, 0, 0.926)).norm() <
        1e-12);
  CHECK((flange.linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm() < 1e-12);
  const Eigen::Isometry3d tcp = natmo::frame_pose(model, data, model.tip_frame);
  CHECK((tcp.translation() - Eigen::Vector3d(0.088, 0, 0.926 - 0.1034)).norm() <
        1e-12);
  // The hand is turned -45 degrees about the flange axis.
  const double c = std::cos(M_PI / 4);
  CHECK((tcp.linear().col(0) - Eigen::Vector3d(c, c, 0)).norm() < 1e-12);
}

TEST_CASE("puma560: RTB names, limits, armature and joint-side friction",
          "[robots]") {
  const ArmModel model = natmo::builtin_robot("puma560");
  REQUIRE(model.dof() == 6);
  CHECK(joint_names(model) == std::vector<std::string>{"joint1", "joint2",
                                                       "joint3", "joint4",
                                                       "joint5", "joint6"});
  CHECK(model.tip_link == "tool");
  // Puma560.py: G, Jm, B, Tc (motor side) and qlim in degrees.
  const double gear[6] = {-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686};
  const double jm[6] = {200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6};
  const double b[6] = {1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6};
  const double tc_plus[6] = {0.395, 0.126, 0.132, 11.2e-3, 9.26e-3, 3.96e-3};
  const double tc_minus[6] = {-0.435,   -0.071,   -0.105,
                              -16.9e-3, -14.5e-3, -10.5e-3};
  const double qlim_deg[6] = {160, 110, 135, 266, 100, 266};
  CHECK(model.joints[0].armature ==
        Approx(62.6111 * 62.6111 * 200e-6).epsilon(1e-12));
  for (int i = 0; i < 6; ++i) {
    INFO(i);
    const double g2 = gear[i] * gear[i];
    CHECK(model.joints[i].armature == Approx(g2 * jm[i]).epsilon(1e-12));
    CHECK(model.joints[i].viscous_friction == Approx(b[i] * g2).epsilon(1e-12));
    CHECK(model.joints[i].coulomb_friction ==
          Approx(0.5 * (std::abs(tc_plus[i]) + std::abs(tc_minus[i])) *
                 std::abs(gear[i]))
              .epsilon(1e-12));
    CHECK(model.joints[i].lower ==
          Approx(-qlim_deg[i] * M_PI / 180).epsilon(1e-12));
    CHECK(model.joints[i].upper ==
          Approx(qlim_deg[i] * M_PI / 180).epsilon(1e-12));
    // Not published: URDF 0 reads as no limit.
    CHECK(model.joints[i].velocity_limit > 1e299);
    CHECK(model.joints[i].effort_limit > 1e299);
  }
  // Every DH frame is a named frame.
  for (const char* frame : {"link0", "link1", "link2", "link3", "link4",
                            "link5", "link6", "tool"}) {
    CHECK(model.find_frame(frame).has_value());
  }
}

TEST_CASE("iiwa14, ur5e, planar arms: dof, names, limits, collision shapes",
          "[robots]") {
  const ArmModel iiwa = natmo::builtin_robot("iiwa14");
  REQUIRE(iiwa.dof() == 7);
  CHECK(iiwa.joints[0].name == "iiwa_joint_1");
  CHECK(iiwa.joints[6].name == "iiwa_joint_7");
  CHECK(iiwa.tip_link == "iiwa_link_ee");
  CHECK(iiwa.joints[1].upper == Approx(2.09439510239).epsilon(1e-12));
  CHECK(iiwa.joints[0].effort_limit == Approx(320));
  CHECK(iiwa.joints[6].velocity_limit ==
        Approx(2.356194490192345).epsilon(1e-12));
  CHECK(iiwa.joints[3].viscous_friction == Approx(0.5));
  CHECK(count_shapes(iiwa, natmo::ShapeKind::kCylinder) == 6);

  const ArmModel ur5e = natmo::builtin_robot("ur5e");
  REQUIRE(ur5e.dof() == 6);
  CHECK(joint_names(ur5e) ==
        std::vector<std::string>{"shoulder_pan_joint", "shoulder_lift_joint",
                                 "elbow_joint", "wrist_1_joint",
                                 "wrist_2_joint", "wrist_3_joint"});
  CHECK(ur5e.tip_link == "tool0");
  CHECK(ur5e.joints[0].lower == Approx(-2 * M_PI).epsilon(1e-12));
  CHECK(ur5e.joints[2].upper == Approx(M_PI).epsilon(1e-12));
  CHECK(ur5e.joints[1].velocity_limit == Approx(M_PI).epsilon(1e-12));
  CHECK(ur5e.joints[1].effort_limit == Approx(150));
  CHECK(ur5e.joints[5].effort_limit == Approx(28));
  CHECK(ur5e.joints[1].inertial.mass == Approx(8.058));
  CHECK(count_shapes(ur5e, natmo::ShapeKind::kCylinder) == 8);

  for (int n : {2, 3}) {
    const ArmModel planar =
        natmo::builtin_robot("planar" + std::to_string(n) + "r");
    REQUIRE(planar.dof() == n);
    CHECK(planar.tip_link == "tool");
    CHECK(planar.gravity.isApprox(Eigen::Vector3d(0, -9.81, 0)));
    CHECK(count_shapes(planar, natmo::ShapeKind::kCapsule) == n);
    for (const auto& joint : planar.joints) {
      CHECK(joint.inertial.mass == Approx(1.0));
      CHECK(joint.upper == Approx(M_PI).epsilon(1e-12));
    }
  }
}

TEST_CASE("the URDF loader reads every feature of the fixture", "[robots]") {
  const ArmModel model = natmo::load_urdf_file(fixture("features.urdf"));
  REQUIRE(model.dof() == 3);
  CHECK(joint_names(model) ==
        std::vector<std::string>{"shoulder", "elbow", "extend"});
  CHECK(model.tip_link == "tool");  // from <natmo><tip>
  CHECK(model.gravity.isApprox(Eigen::Vector3d(0, 0, -9.8)));

  const auto& shoulder = model.joints[0];
  CHECK(shoulder.type == natmo::JointType::kRevolute);
  CHECK(shoulder.lower == -2.0);
  CHECK(shoulder.upper == 2.5);
  CHECK(shoulder.velocity_limit == 1.5);
  CHECK(shoulder.effort_limit == 40.0);
  CHECK(shoulder.viscous_friction == 0.7);
  CHECK(shoulder.coulomb_friction == 1.2);
  CHECK(shoulder.armature == 0.25);
  // upper (2 kg) + the fixed elbow plate (0.5 kg) + the off-chain camera (0.2
  // kg).
  CHECK(shoulder.inertial.mass == Approx(2.7).epsilon(1e-12));
  const double com_z = (2 * 0.2 + 0.5 * 0.4 + 0.2 * 0.3) / 2.7;
  CHECK(shoulder.inertial.com.z() == Approx(com_z).epsilon(1e-12));

  const auto& elbow = model.joints[1];
  CHECK(elbow.type == natmo::JointType::kRevolute);
  CHECK_FALSE(elbow.has_position_limits());  // continuous
  CHECK(elbow.velocity_limit == 2.0);
  CHECK(elbow.effort_limit == 20.0);

  const auto& extend = model.joints[2];
  CHECK(extend.type == natmo::JointType::kPrismatic);
  CHECK(extend.upper == 0.1);
  CHECK(extend.armature == 0.5);

  // box on base, cylinder on upper, sphere and capsule on
  // fore.
  CHECK(model.collisions.size() == 4);
  CHECK(count_shapes(model, natmo::ShapeKind::kBox) == 1);
  CHECK(count_shapes(model, natmo::ShapeKind::kCylinder) == 1);
  CHECK(count_shapes(model, natmo::ShapeKind::kSphere) == 1);
  REQUIRE(count_shapes(model, natmo::ShapeKind::kCapsule) == 1);
  for (const auto& shape : model.collisions) {
    if (shape.kind == natmo::ShapeKind::kCapsule) {
      CHECK(shape.link == "fore");
      CHECK(shape.body == 1);
      CHECK(shape.radius == 0.03);
      CHECK(shape.length == 0.2);
    }
    if (shape.kind == natmo::ShapeKind::kBox) {
      CHECK(shape.body == -1);
      CHECK(shape.size.isApprox(Eigen::Vector3d(0.2, 0.3, 0.1)));
    }
  }
  // <disable_collisions link1="base" link2="fore">: base (-1) with body 1.
  CHECK(allowed(model, -1, 1));
  CHECK(allowed(model, 0, 1));  // adjacent

  // The fixed tool frame 0.05 above the slide.
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, Eigen::Vector3d(0, 0, 0.1));
  const Eigen::Isometry3d tool =
      natmo::frame_pose(model, data, model.tip_frame);
  CHECK(
      (tool.translation() - Eigen::Vector3d(0, 0, 0.1 + 0.4 + 0.2 + 0.1 + 0.05))
          .norm() < 1e-12);

  // A different tip and base are honoured.
  const ArmModel shorter =
      natmo::load_urdf_file(fixture("features.urdf"), "", "fore");
  CHECK(shorter.dof() == 2);
  const ArmModel upper_only =
      natmo::load_urdf_file(fixture("features.urdf"), "upper", "tool");
  CHECK(upper_only.dof() == 2);
}

TEST_CASE("URDF errors name the file, the element and the fix",
          "[robots][errors]") {
  const std::string malformed = fixture("malformed.urdf");
  CHECK(
      error_of([&] { natmo::load_urdf_file(malformed); }) ==
      malformed +
          ": malformed XML at line 4: <link>, which starts there, is closed by the wrong end tag; fix the XML syntax there");

  const std::string no_inertial = fixture("no_inertial.urdf");
  CHECK(
      error_of([&] { natmo::load_urdf_file(no_inertial); }) ==
      no_inertial +
          ": link 'arm' has no <inertial>: every link moved by a joint needs mass and inertia for dynamics; add <inertial> with <mass>, <origin> and <inertia> to it");

  const std::string missing_limits = fixture("missing_limits.urdf");
  CHECK(
      error_of([&] { natmo::load_urdf_file(missing_limits); }) ==
      missing_limits +
          ": not a valid URDF: Joint [shoulder] is of type REVOLUTE but it does not specify limits; joint xml is not initialized correctly");

  const std::string floating = fixture("floating.urdf");
  CHECK(
      error_of([&] { natmo::load_urdf_file(floating); }) ==
      floating +
          ": joint 'free' is floating, which natmo does not support: an arm model has revolute, continuous, prismatic and fixed joints only");

  const std::string bad_extension = fixture("bad_extension.urdf");
  CHECK(
      error_of([&] { natmo::load_urdf_file(bad_extension); }) ==
      bad_extension +
          ": line 14: <natmo><armature> names unknown joint 'sholder' (did you mean 'shoulder'?)");

  const std::string features = fixture("features.urdf");
  CHECK(
      error_of([&] { natmo::load_urdf_file(features, "", "tol"); }) ==
      features +
          ": unknown tip link 'tol' (did you mean 'tool'?); links: 'base', 'upper', 'elbow_plate', 'fore', 'slide', 'camera', 'tool'");
  CHECK(
      error_of([&] { natmo::load_urdf_file(features, "uper"); }) ==
      features +
          ": unknown base link 'uper' (did you mean 'upper'?); links: 'base', 'upper', 'elbow_plate', 'fore', 'slide', 'camera', 'tool'");
  CHECK(
      error_of([&] { natmo::load_urdf_file(features, "fore", "camera"); }) ==
      features +
          ": no path from base link 'fore' to tip link 'camera': the tip must lie below the base in the link tree");

  CHECK(
      error_of([] { natmo::load_urdf_file("no/such/arm.urdf"); }) ==
      "cannot open URDF file 'no/such/arm.urdf': No such file or directory; check the path");

  CHECK(
      error_of([] {
        natmo::load_urdf_string("<robot name=\"x\"><link name=\"a\"/>");
      }) ==
      "<urdf>: malformed XML at line 1: an element is not closed, or text follows the root element; fix the XML syntax there");
  CHECK(
      error_of([] { natmo::load_urdf_string("<robot name=x></robot>"); }) ==
      "<urdf>: malformed XML at line 1: an attribute of <robot> is malformed (each needs name=\"value\"); fix the XML syntax there");
  CHECK(
      error_of([] {
        natmo::load_urdf_string("<?xml version=\"1.0\"?><arm/>", "mine.urdf");
      }) ==
      "mine.urdf: not a URDF: the top-level element must be <robot name=\"...\">");
  CHECK(
      error_of([] { natmo::load_urdf_string(""); }) ==
      "<urdf>: malformed XML at line 0: the document is empty; fix the XML syntax there");
}

TEST_CASE("<natmo> extension errors are specific", "[robots][errors]") {
  const std::string head =
      "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link><joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>";
  auto with = [&](const std::string& ext) {
    return head + "<natmo>" + ext + "</natmo></robot>";
  };
  CHECK(error_of([&] {
          natmo::load_urdf_string(with("<armature joint=\"j\" value=\"-1\"/>"));
        }) ==
        "<urdf>: line 1: <natmo><armature> value=\"-1\" must not be negative");
  CHECK(error_of([&] {
          natmo::load_urdf_string(with("<armature joint=\"j\" value=\"x\"/>"));
        }) == "<urdf>: line 1: <natmo><armature> value=\"x\" is not a number");
  CHECK(error_of([&] {
          natmo::load_urdf_string(with("<armature joint=\"j\"/>"));
        }) ==
        "<urdf>: line 1: <natmo><armature> needs the attribute value=\"...\"");
  CHECK(
      error_of(
          [&] { natmo::load_urdf_string(with("<gravity xyz=\"0 0\"/>")); }) ==
      "<urdf>: line 1: <natmo><gravity> xyz=\"0 0\" must be three numbers separated by spaces");
  CHECK(
      error_of([&] {
        natmo::load_urdf_string(
            with("<capsule link=\"c\" radius=\"1\" length=\"1\"/>"));
      }) ==
      "<urdf>: line 1: <natmo><capsule> names unknown link 'c' (did you mean 'a'?)");
  CHECK(
      error_of([&] { natmo::load_urdf_string(with("<tipp link=\"b\"/>")); }) ==
      "<urdf>: line 1: unknown element <tipp> in <natmo>; expected tip, gravity, armature, capsule or disable_collisions");
  // A valid extension on the same robot.
  const ArmModel ok = natmo::load_urdf_string(
      with("<armature joint=\"j\" value=\"0.125\"/><gravity xyz=\"1 2 3\"/>"));
  CHECK(ok.joints[0].armature == 0.125);
  CHECK(ok.gravity.isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST_CASE("load_robot takes a built-in name or a path", "[robots][errors]") {
  CHECK(natmo::load_robot("planar2r").dof() == 2);
  CHECK(natmo::load_robot("panda", "panda_link8").tip_link == "panda_link8");
  CHECK(natmo::load_robot(fixture("features.urdf")).dof() == 3);
  CHECK(
      error_of([] { natmo::load_robot("pandaa"); }) ==
      "unknown robot 'pandaa' (did you mean 'panda'?); built-in robots: iiwa14, panda, panda_arm, planar2r, planar3r, puma560, ur5e; or give the path of a .urdf file");
  CHECK(
      error_of([] { natmo::builtin_robot_urdf("ur5"); }) ==
      "unknown robot 'ur5' (did you mean 'ur5e'?); built-in robots: iiwa14, panda, panda_arm, planar2r, planar3r, puma560, ur5e; or give the path of a .urdf file");
  CHECK(
      error_of([] { natmo::load_robot("arm.urdf"); }) ==
      "cannot open URDF file 'arm.urdf': No such file or directory; check the path");
  CHECK(
      error_of([] { natmo::builtin_robot("panda", "panda_hnd"); }) ==
      "built-in robot 'panda': unknown tip link 'panda_hnd' (did you mean 'panda_hand'?); links: 'panda_link0', 'panda_link1', 'panda_link2', 'panda_link3', 'panda_link4', 'panda_link5', 'panda_link6', 'panda_link7', 'panda_link8', 'panda_hand', 'panda_leftfinger', 'panda_rightfinger', 'panda_hand_tcp'");
}

TEST_CASE("an <inertial> origin moves the COM and rotates the inertia",
          "[robots]") {
  const ArmModel model = natmo::load_urdf_string(
      "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"><inertial><origin xyz=\"0.1 0.2 0.3\" rpy=\"0 0 1.5707963267948966\"/><mass value=\"2\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.03\"/></inertial></link><joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/></joint></robot>");
  REQUIRE(model.dof() == 1);
  const natmo::Inertial& inertial = model.joints[0].inertial;
  CHECK(inertial.mass == 2.0);
  CHECK((inertial.com - Eigen::Vector3d(0.1, 0.2, 0.3)).norm() < 1e-15);
  // Yawed by 90 degrees: the inertial frame's x is the link's y.
  Eigen::Matrix3d expected = Eigen::Vector3d(0.02, 0.01, 0.03).asDiagonal();
  CHECK((inertial.inertia - expected).cwiseAbs().maxCoeff() < 1e-15);
}

TEST_CASE("load_model builds the arm of an IR's robot reference", "[robots]") {
  namespace ir = natmo::ir;
  SECTION("a built-in robot with its tip") {
    ir::RobotRef robot;
    robot.source = ir::RobotSource::kBuiltin;
    robot.name = "panda";
    robot.tip = "panda_link7";
    robot.dof = 7;
    const ArmModel model = natmo::load_model(robot);
    const ArmModel expected = natmo::builtin_robot("panda", "panda_link7");
    CHECK(model.tip_link == expected.tip_link);
    CHECK(model.frames[model.tip_frame].name ==
          expected.frames[expected.tip_frame].name);
    CHECK(model.dof() == 7);
  }
  SECTION("a URDF path from the folder of the file that named it") {
    ir::RobotRef robot;
    robot.source = ir::RobotSource::kUrdf;
    robot.name = "planar3r.urdf";
    robot.loc.file = std::string(NATMO_SOURCE_DIR) + "/robots/task.natmo";
    robot.loc.line = 1;
    robot.dof = 3;
    const ArmModel model = natmo::load_model(robot);
    CHECK(model.name == natmo::builtin_robot("planar3r").name);
    robot.loc.file = "task.natmo";  // from the current folder: not there
    CHECK_THROWS_AS(natmo::load_model(robot), ModelError);
  }
  SECTION("a DH table with a tip frame") {
    ir::DhTable table;
    table.name = "two_link";
    for (int i = 0; i < 2; ++i) {
      ir::DhRow row;
      row.a = 0.5;
      row.inertial.mass = 1.0;
      table.rows.push_back(row);
    }
    ir::RobotRef robot;
    robot.source = ir::RobotSource::kDh;
    robot.name = "two_link";
    robot.dh = table;
    robot.tip = "link1";
    robot.dof = 2;
    const ArmModel model = natmo::load_model(robot);
    CHECK(model.tip_link == "link1");
    CHECK(model.frames[model.tip_frame].name == "link1");
    robot.tip = "link9";
    CHECK_THAT(error_of([&] { natmo::load_model(robot); }),
               Catch::Contains("has no frame 'link9' for its tip"));
  }
  SECTION("a model that does not have the IR's joints") {
    ir::RobotRef robot;
    robot.source = ir::RobotSource::kBuiltin;
    robot.name = "planar2r";
    robot.dof = 3;
    CHECK_THAT(
        error_of([&] { natmo::load_model(robot); }),
        Catch::Contains("has 2 moving joints, the IR was written for 3"));
  }
}
