#include "natmo/ir/arm_description.hpp"

namespace natmo::ir {

std::string_view to_string(JointType type) {
  switch (type) {
    case JointType::kRevolute:
      return "revolute";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "unknown";
}

std::string_view to_string(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kSphere:
      return "sphere";
    case ShapeKind::kBox:
      return "box";
    case ShapeKind::kCylinder:
      return "cylinder";
    case ShapeKind::kCapsule:
      return "capsule";
  }
  return "unknown";
}

Inertial Inertial::transformed(const Eigen::Isometry3d& F_T_this) const {
  Inertial out;
  out.mass = mass;
  out.com = F_T_this * com;
  const Eigen::Matrix3d R = F_T_this.linear();
  out.inertia = R * inertia * R.transpose();
  return out;
}

namespace {

// Inertia of a point mass m at offset d about the origin (parallel axis term).
Eigen::Matrix3d parallel_axis(double m, const Eigen::Vector3d& d) {
  return m *
         (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
}

}  // namespace

Inertial Inertial::operator+(const Inertial& other) const {
  Inertial out;
  out.mass = mass + other.mass;
  if (out.mass > 0.0) {
    out.com = (mass * com + other.mass * other.com) / out.mass;
  }
  out.inertia = inertia + parallel_axis(mass, com - out.com) + other.inertia +
                parallel_axis(other.mass, other.com - out.com);
  return out;
}

}  // namespace natmo::ir
