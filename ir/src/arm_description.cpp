#include "natmo/ir/arm_description.hpp"

namespace natmo::ir {

namespace {

constexpr detail::EnumEntry<JointType> kJointTypeEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {JointType::name, text},
#include "natmo/ir/enums/joint_type.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<ShapeKind> kShapeKindEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {ShapeKind::name, text},
#include "natmo/ir/enums/shape_kind.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<DhConvention> kDhConventionEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {DhConvention::name, text},
#include "natmo/ir/enums/dh_convention.def"
#undef NATMO_ENUM_ENTRY
};

}  // namespace

NATMO_DEFINE_ENUM_FUNCTIONS(JointType, kJointTypeEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(ShapeKind, kShapeKindEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(DhConvention, kDhConventionEntries)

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
