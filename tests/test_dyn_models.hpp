// Random serial arms for the kinematics and dynamics property tests, built
// through ArmModelBuilder like every loaded robot: random joint placements and
// axes, physically consistent random inertias, armature, prismatic joints and
// fixed joints (with their own mass) inside the chain.
#pragma once

#include <Eigen/Geometry>
#include <random>
#include <string>

#include "natmo/model/arm_model.hpp"

namespace natmo::testing {

struct RandomArmOptions {
  int dof = 7;
  bool prismatic = true;    // make joint 2 (and every 5th after it) prismatic
  bool fixed_links = true;  // insert fixed joints with massive links
  bool armature = true;
};

inline Eigen::Quaterniond random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized();
}

// Principal moments from positive second moments a, b, c (so they satisfy the
// triangle inequality), rotated by a random rotation.
inline Inertial random_inertial(std::mt19937& rng) {
  std::uniform_real_distribution<double> mass(0.3, 4.0), moment(0.002, 0.05),
      offset(-0.15, 0.15);
  Inertial inertial;
  inertial.mass = mass(rng);
  const double a = moment(rng), b = moment(rng), c = moment(rng);
  const Eigen::Matrix3d rotation = random_rotation(rng).toRotationMatrix();
  inertial.inertia = inertial.mass * rotation *
                     Eigen::Vector3d(b + c, a + c, a + b).asDiagonal() *
                     rotation.transpose();
  inertial.com = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  return inertial;
}

inline Eigen::Isometry3d random_placement(std::mt19937& rng) {
  std::uniform_real_distribution<double> offset(-0.3, 0.3);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = random_rotation(rng).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  return pose;
}

inline ArmModel random_arm(unsigned seed,
                           const RandomArmOptions& options = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> armature(0.0, 0.3);
  std::normal_distribution<double> normal(0.0, 1.0);
  ArmModelBuilder builder("random_arm_" + std::to_string(seed));
  builder.add_link({"base", random_inertial(rng), {}});
  std::string parent = "base";
  int fixed_count = 0;
  for (int i = 0; i < options.dof; ++i) {
    if (options.fixed_links && i % 3 == 1) {
      // A fixed joint into a massive intermediate link.
      const std::string link = "fixed_link" + std::to_string(fixed_count);
      builder.add_link({link, random_inertial(rng), {}});
      ArmModelBuilder::JointSpec fixed;
      fixed.name = "fixed" + std::to_string(fixed_count++);
      fixed.kind = ArmModelBuilder::JointKind::kFixed;
      fixed.parent = parent;
      fixed.child = link;
      fixed.origin = random_placement(rng);
      builder.add_joint(fixed);
      parent = link;
    }
    const std::string link = "link" + std::to_string(i + 1);
    builder.add_link({link, random_inertial(rng), {}});
    ArmModelBuilder::JointSpec joint;
    joint.name = "joint" + std::to_string(i + 1);
    joint.kind = (options.prismatic && i % 5 == 2)
                     ? ArmModelBuilder::JointKind::kPrismatic
                     : ArmModelBuilder::JointKind::kRevolute;
    joint.parent = parent;
    joint.child = link;
    joint.origin = random_placement(rng);
    joint.axis =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    joint.armature = options.armature ? armature(rng) : 0.0;
    builder.add_joint(joint);
    parent = link;
  }
  // A tool frame on a fixed joint after the last link.
  builder.add_link({"tool", std::nullopt, {}});
  ArmModelBuilder::JointSpec tool;
  tool.name = "tool_joint";
  tool.kind = ArmModelBuilder::JointKind::kFixed;
  tool.parent = parent;
  tool.child = "tool";
  tool.origin = random_placement(rng);
  builder.add_joint(tool);
  builder.set_gravity(Eigen::Vector3d(0.3, -0.2, -9.81));
  return builder.build("base", "tool");
}

}  // namespace natmo::testing
