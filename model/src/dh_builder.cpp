// DH tables to ArmModel, through ArmModelBuilder like any URDF.
//
// Modified (Craig) DH, T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i),
// puts frame i on joint i's axis, so it maps directly onto a URDF joint whose
// origin is Rx Tx Rz(theta) Tz(d) and whose child link is link i.
//
// Standard DH, A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), puts frame i on
// the axis of joint i + 1, off joint i's axis when a_i != 0, which a URDF
// joint cannot express. Each row therefore becomes the joint (origin
// Rz(theta) Tz(d) in frame i - 1, child link "link{i}_axis", which moves with
// body i) plus a fixed joint Tx(a) Rx(alpha) to link i = DH frame i; the
// builder merges the two into one body.
#include <fmt/format.h>

#include <cmath>

#include "natmo/model/robots.hpp"

namespace natmo {
namespace {

Eigen::Isometry3d rot_x(double angle) {
  return Eigen::Isometry3d(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()));
}
Eigen::Isometry3d rot_z(double angle) {
  return Eigen::Isometry3d(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
}
Eigen::Isometry3d trans(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

ArmModelBuilder::JointSpec moving_joint(const DhRow& row, int index,
                                        const std::string& parent,
                                        const std::string& child,
                                        const Eigen::Isometry3d& origin) {
  ArmModelBuilder::JointSpec joint;
  joint.name = fmt::format("joint{}", index);
  joint.kind = row.type == JointType::kPrismatic
                   ? ArmModelBuilder::JointKind::kPrismatic
                   : ArmModelBuilder::JointKind::kRevolute;
  joint.parent = parent;
  joint.child = child;
  joint.origin = origin;
  joint.axis = Eigen::Vector3d::UnitZ();
  joint.lower = row.lower;
  joint.upper = row.upper;
  joint.velocity_limit = row.velocity_limit;
  joint.effort_limit = row.effort_limit;
  joint.acceleration_limit = row.acceleration_limit;
  joint.armature = row.armature;
  joint.viscous_friction = row.viscous_friction;
  joint.coulomb_friction = row.coulomb_friction;
  return joint;
}

ArmModelBuilder::JointSpec fixed_joint(std::string name, std::string parent,
                                       std::string child,
                                       const Eigen::Isometry3d& origin) {
  ArmModelBuilder::JointSpec joint;
  joint.name = std::move(name);
  joint.kind = ArmModelBuilder::JointKind::kFixed;
  joint.parent = std::move(parent);
  joint.child = std::move(child);
  joint.origin = origin;
  return joint;
}

void check_row(const DhTable& table, const DhRow& row, int index) {
  const bool finite = std::isfinite(row.a) && std::isfinite(row.alpha) &&
                      std::isfinite(row.d) && std::isfinite(row.theta);
  if (!finite) {
    throw ModelError(fmt::format(
        "DH table '{}', row {} (joint{}): a, alpha, d and theta must be finite numbers",
        table.name, index, index));
  }
  if (!(row.inertial.mass >= 0.0) || !row.inertial.com.allFinite() ||
      !row.inertial.inertia.allFinite()) {
    throw ModelError(fmt::format(
        "DH table '{}', row {} (link{}): the mass must be >= 0 and the COM and inertia finite",
        table.name, index, index));
  }
  if (row.lower > row.upper) {
    throw ModelError(fmt::format(
        "DH table '{}', row {} (joint{}): lower limit {} is above upper limit {}; swap them",
        table.name, index, index, row.lower, row.upper));
  }
}

}  // namespace

ArmModel build_dh_model(const DhTable& table) {
  if (table.rows.empty()) {
    throw ModelError(fmt::format(
        "DH table '{}' has no rows: give one row per joint", table.name));
  }
  ArmModelBuilder builder(table.name);
  builder.set_gravity(table.gravity);
  builder.add_link({"link0", std::nullopt, {}});

  const bool modified = table.convention == DhConvention::kModified;
  for (size_t k = 0; k < table.rows.size(); ++k) {
    const DhRow& row = table.rows[k];
    const int i = static_cast<int>(k) + 1;
    check_row(table, row, i);
    const std::string parent = fmt::format("link{}", i - 1);
    const std::string link = fmt::format("link{}", i);
    if (modified) {
      const Eigen::Isometry3d origin = rot_x(row.alpha) * trans(row.a, 0, 0) *
                                       rot_z(row.theta) * trans(0, 0, row.d);
      builder.add_link({link, row.inertial, row.collisions});
      builder.add_joint(moving_joint(row, i, parent, link, origin));
    } else {
      const std::string axis_link = link + "_axis";
      // The moving child of the joint carries no mass of its own: the body's
      // inertial is given in DH frame i and lives on link i.
      builder.add_link({axis_link, Inertial{}, {}});
      builder.add_joint(moving_joint(row, i, parent, axis_link,
                                     rot_z(row.theta) * trans(0, 0, row.d)));
      builder.add_link({link, row.inertial, row.collisions});
      builder.add_joint(fixed_joint(fmt::format("joint{}_dh", i), axis_link,
                                    link,
                                    trans(row.a, 0, 0) * rot_x(row.alpha)));
    }
  }
  const std::string last = fmt::format("link{}", table.rows.size());
  builder.add_link({"tool", std::nullopt, {}});
  builder.add_joint(fixed_joint("tool_joint", last, "tool", table.tool));
  return builder.build("link0", "tool");
}

}  // namespace natmo
