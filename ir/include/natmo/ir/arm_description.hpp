// The plain description of an arm's bodies that the IR carries: joint
// types, inertials, collision primitives and DH tables (a `robot` block of
// the language lowers to a DhTable in ir::RobotRef). The model
// (natmo/model/arm_model.hpp) builds its chains from these.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/enum_list.hpp"

namespace natmo::ir {

enum class JointType {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/joint_type.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(JointType)

// Mass, centre of mass and rotational inertia about the centre of mass, all
// expressed in the frame of the body that carries them.
struct Inertial {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about com

  // The inertial of this body seen from a frame F where `F_T_this` maps this
  // body's coordinates into F's.
  Inertial transformed(const Eigen::Isometry3d& F_T_this) const;
  // Rigid union of two inertials expressed in the same frame.
  Inertial operator+(const Inertial& other) const;
};

enum class ShapeKind {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/shape_kind.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(ShapeKind)

// A collision primitive fixed to a body. Cylinders and capsules are along the
// local z axis, centred on the origin (URDF convention).
struct CollisionShape {
  ShapeKind kind = ShapeKind::kSphere;
  int body = -1;     // index of the moving body; -1 is the fixed base
  std::string link;  // the URDF link it was declared on (for messages)
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in body frame
  double radius = 0.0;                             // sphere, cylinder, capsule
  double length = 0.0;                             // cylinder, capsule
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full edge lengths
  // A sphere fitted to a URDF collision mesh: the mesh's filename as written
  // (for messages and `natmo inspect --spheres`); empty for a primitive.
  std::string mesh;
};

// A DH table, one row per joint, for arms that have no URDF.
// Standard: A_i = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
// Modified (Craig): row i holds a_{i-1}, alpha_{i-1} and
// T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i + q_i) Tz(d_i).
// Prismatic rows add q_i to d_i instead.
enum class DhConvention {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/dh_convention.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(DhConvention)
struct DhRow {
  JointType type = JointType::kRevolute;
  double a = 0.0, alpha = 0.0, d = 0.0, theta = 0.0;  // theta/d: offsets
  Inertial inertial;                                  // in the DH link frame i
  double lower = -1e300, upper = 1e300, velocity_limit = 1e300,
         effort_limit = 1e300;
  // [rad/s^2] or [m/s^2]; 1e300: none (no URDF attribute holds it)
  double acceleration_limit = 1e300;
  double armature = 0.0, viscous_friction = 0.0, coulomb_friction = 0.0;
  std::vector<CollisionShape> collisions;  // origin in DH frame i
};
struct DhTable {
  std::string name = "dh_arm";
  DhConvention convention = DhConvention::kStandard;
  std::vector<DhRow> rows;
  // Fixed transform from the last DH frame to the tool (flange) frame.
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
};
}  // namespace natmo::ir
