// ArmModelBuilder: chain extraction, fixed-joint merging, axis alignment,
// inertial merging and its error messages.
#include <catch2/catch.hpp>

#include "natmo/model/arm_model.hpp"

using natmo::ArmModelBuilder;
using natmo::Inertial;
using natmo::ModelError;

namespace {

Inertial point_mass(double m, const Eigen::Vector3d& at) {
  Inertial in;
  in.mass = m;
  in.com = at;
  return in;
}

ArmModelBuilder::JointSpec joint(
    std::string name, ArmModelBuilder::JointKind kind, std::string parent,
    std::string child, Eigen::Vector3d xyz,
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ()) {
  ArmModelBuilder::JointSpec j;
  j.name = std::move(name);
  j.kind = kind;
  j.parent = std::move(parent);
  j.child = std::move(child);
  j.origin = Eigen::Isometry3d::Identity();
  j.origin.translation() = xyz;
  j.axis = axis;
  j.lower = -2.0;
  j.upper = 2.0;
  return j;
}

// base -(rev z)-> a -(fixed)-> a_tool ; a -(rev x)-> b -(fixed)-> tip
//                                      b -(prismatic)-> finger (off chain)
ArmModelBuilder sample_tree() {
  using K = ArmModelBuilder::JointKind;
  ArmModelBuilder b("sample");
  b.add_link({"base", std::nullopt, {}});
  b.add_link({"a", point_mass(2.0, {0.5, 0, 0}), {}});
  b.add_link({"a_tool", point_mass(1.0, {0, 0, 0}), {}});
  b.add_link({"b", point_mass(1.0, {0, 0, 0.25}), {}});
  b.add_link({"tip", std::nullopt, {}});
  b.add_link({"finger", point_mass(0.5, {0, 0, 0}), {}});
  b.add_joint(joint("j1", K::kRevolute, "base", "a", {0, 0, 0.1}));
  b.add_joint(joint("a_fix", K::kFixed, "a", "a_tool", {1.0, 0, 0}));
  b.add_joint(joint("j2", K::kRevolute, "a_tool", "b", {0, 0, 0}, {1, 0, 0}));
  b.add_joint(joint("b_fix", K::kFixed, "b", "tip", {0, 0, 0.5}));
  b.add_joint(joint("finger_slide", K::kPrismatic, "b", "finger", {0, 0.1, 0},
                    {0, 1, 0}));
  return b;
}

}  // namespace

TEST_CASE("inertials combine by the parallel-axis theorem") {
  const Inertial sum = point_mass(1.0, {1, 0, 0}) + point_mass(1.0, {-1, 0, 0});
  CHECK(sum.mass == Approx(2.0));
  CHECK(sum.com.norm() == Approx(0.0).margin(1e-15));
  CHECK(sum.inertia(0, 0) == Approx(0.0).margin(1e-15));
  CHECK(sum.inertia(1, 1) == Approx(2.0));
  CHECK(sum.inertia(2, 2) == Approx(2.0));

  Inertial rod;
  rod.mass = 3.0;
  rod.inertia = Eigen::Vector3d(1.0, 2.0, 3.0).asDiagonal();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, 1);
  const Inertial moved = rod.transformed(T);
  CHECK(moved.com.isApprox(Eigen::Vector3d(0, 0, 1)));
  CHECK(moved.inertia(0, 0) == Approx(2.0));
  CHECK(moved.inertia(1, 1) == Approx(1.0));
}

TEST_CASE("the builder extracts the chain and merges fixed links") {
  // By default the tip is the leaf with the most moving joints: the finger.
  CHECK(sample_tree().build().tip_link == "finger");
  CHECK(sample_tree().build().dof() == 3);
  const natmo::ArmModel model = sample_tree().build("", "tip");
  REQUIRE(model.dof() == 2);
  CHECK(model.base_link == "base");
  CHECK(model.tip_link == "tip");
  CHECK(model.joints[0].name == "j1");
  CHECK(model.joints[1].name == "j2");
  CHECK(model.joints[1].parent == 0);
  // a_tool is merged into body 0 with its placement.
  const auto a_tool = model.find_frame("a_tool");
  REQUIRE(a_tool);
  CHECK(model.frames[*a_tool].body == 0);
  CHECK(model.frames[*a_tool].placement.translation().isApprox(
      Eigen::Vector3d(1, 0, 0)));
  // Body 0 carries a (2 kg at x=0.5) and a_tool (1 kg at x=1): 3 kg at x=2/3.
  CHECK(model.joints[0].inertial.mass == Approx(3.0));
  CHECK(model.joints[0].inertial.com.x() == Approx(2.0 / 3.0));
  // Body 1 carries b and the off-chain finger, frozen at zero.
  CHECK(model.joints[1].inertial.mass == Approx(1.5));
  const auto finger = model.find_frame("finger");
  REQUIRE(finger);
  CHECK(model.frames[*finger].body == 1);
  // Adjacent bodies never collide with each other.
  CHECK(model.allowed_collisions ==
        std::vector<std::pair<int, int>>{{-1, 0}, {0, 1}});
}

TEST_CASE("joint frames are aligned so that the motion axis is +z") {
  const natmo::ArmModel model = sample_tree().build("", "tip");
  // j2 rotates about x of a_tool, which is parallel to x of body 0.
  const Eigen::Matrix3d R = model.joints[1].placement.linear();
  CHECK((R * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  CHECK(model.joints[1].placement.translation().isApprox(
      Eigen::Vector3d(1, 0, 0)));
  // The URDF link frame of b is recovered through its frame placement.
  const auto b = model.find_frame("b");
  REQUIRE(b);
  const Eigen::Matrix3d link_R = R * model.frames[*b].placement.linear();
  CHECK(link_R.isApprox(Eigen::Matrix3d::Identity()));
}

TEST_CASE("the builder honours base and tip") {
  const natmo::ArmModel model = sample_tree().build("a", "finger");
  REQUIRE(model.dof() == 2);
  CHECK(model.joints[0].name == "j2");
  CHECK(model.joints[1].name == "finger_slide");
  CHECK(model.joints[1].type == natmo::JointType::kPrismatic);
  CHECK_FALSE(model.find_frame("base"));
}

TEST_CASE("builder errors name the fault and the fix") {
  CHECK_THROWS_WITH(
      sample_tree().build("", "tipp"),
      "unknown tip link 'tipp' (did you mean 'tip'?); links: 'base', 'a', 'a_tool', 'b', 'tip', 'finger'");
  CHECK_THROWS_WITH(
      sample_tree().build("b", "a"),
      "no path from base link 'b' to tip link 'a': the tip must lie below the base in the link tree");
  ArmModelBuilder no_inertial = sample_tree();
  no_inertial.add_link({"c", std::nullopt, {}});
  no_inertial.add_joint(joint("j3", ArmModelBuilder::JointKind::kRevolute,
                              "tip", "c", {0, 0, 0}));
  CHECK_THROWS_WITH(
      no_inertial.build("", "c"),
      "link 'c' has no <inertial>: every link moved by a joint needs mass and inertia for dynamics; add <inertial> with <mass>, <origin> and <inertia> to it");
  ArmModelBuilder two_roots = sample_tree();
  two_roots.add_link({"stray", std::nullopt, {}});
  CHECK_THROWS_WITH(
      two_roots.build(),
      "robot 'sample' has 2 root links ('base', 'stray'): a model must be one tree");
  ArmModelBuilder bad_axis = sample_tree();
  bad_axis.add_link({"d", point_mass(1, {0, 0, 0}), {}});
  bad_axis.add_joint(joint("j4", ArmModelBuilder::JointKind::kRevolute, "tip",
                           "d", {0, 0, 0}, Eigen::Vector3d::Zero()));
  CHECK_THROWS_WITH(bad_axis.build("", "d"),
                    "joint 'j4' has a zero or invalid axis");
  CHECK_THROWS_AS(sample_tree().add_link({"a", std::nullopt, {}}).build(),
                  ModelError);
}
