// The arm model: an immutable description of a serial chain of revolute and
// prismatic joints, built once (from URDF, a DH table or a built-in robot) and
// shared by the compiler and the runtime. Algorithms live as free functions in
// kinematics.hpp and dynamics.hpp and write into an ArmData workspace.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/arm_description.hpp"
#include "natmo/ir/ir.hpp"

namespace natmo {

// The plain body description (joint types, inertials, collision shapes)
// is the IR's (natmo/ir/arm_description.hpp): a DH table travels in the IR.
using ir::CollisionShape;
using ir::Inertial;
using ir::JointType;
using ir::ShapeKind;
// The IR's words for its enums, as natmo::to_string.
using ir::to_string;

// One actuated joint and the rigid body it moves. The joint frame is rotated
// at build time so that the motion axis is its +z axis: the motion subspace is
// then e_z and the algorithms need no general axis.
struct Joint {
  std::string name;
  std::string child_link;  // URDF name of the moving link
  JointType type = JointType::kRevolute;
  int parent = -1;  // previous body in the chain; -1 is the base
  // Placement of this joint frame in the parent body frame at q = 0.
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();
  double lower = -1e300, upper = 1e300;  // position limits [rad] or [m]
  double velocity_limit = 1e300;         // [rad/s] or [m/s]
  double effort_limit = 1e300;           // [N m] or [N]
  // [rad/s^2] or [m/s^2]: from a DH table's `acceleration`, the built-in
  // robot table (builtin_robots.cpp) or `use robot ... acceleration [...]`;
  // URDF has no such attribute. 1e300: none.
  double acceleration_limit = 1e300;
  double armature = 0.0;          // reflected rotor inertia G^2 Jm [kg m^2]
  double viscous_friction = 0.0;  // [N m s/rad]  (plant only)
  double coulomb_friction = 0.0;  // [N m]        (plant only)
  Inertial inertial;              // of the moving body, in the joint frame
  bool has_position_limits() const { return lower > -1e299 || upper < 1e299; }
};

// A named frame rigidly attached to a body: every URDF link (moving links,
// merged fixed links, the base) and every extra tool frame.
struct Frame {
  std::string name;
  int body = -1;                                                // -1: the base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // in body frame
};

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A URDF collision mesh made into spheres (the model's collisions whose
// `mesh` is this one's filename, on `link`).
struct MeshCover {
  std::string link;
  std::string mesh;  // the filename as written
  std::string path;  // the file it resolved to
  int spheres = 0;
  double tolerance = 0.0;  // reached [m]
  int samples = 0;         // surface samples covered
};

struct ArmModel {
  std::string name;
  std::string base_link;
  std::string tip_link;
  std::vector<Joint> joints;  // in chain order, joints[i].parent == i - 1
  std::vector<Frame> frames;
  std::vector<CollisionShape> collisions;
  std::vector<MeshCover> mesh_covers;  // in the order the URDF gives them
  // Links beyond the tip whose collision geometry the model leaves out.
  std::vector<std::string> collisions_beyond_tip;
  // Pairs of bodies (-1 = base) whose collision is not checked, e.g. adjacent
  // links; kept sorted with first < second.
  std::vector<std::pair<int, int>> allowed_collisions;
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // in the base frame [m/s^2]
  int tip_frame = -1;                        // index into frames

  int dof() const { return static_cast<int>(joints.size()); }
  std::optional<int> find_frame(std::string_view name) const;
  std::optional<int> find_joint(std::string_view name) const;
  // Nearest frame name by edit distance, for "did you mean" messages.
  std::string closest_frame_name(std::string_view name) const;
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  Eigen::VectorXd armature() const;
};

// Builds an ArmModel from a tree of links and joints as URDF describes it.
// The chain from `base` to `tip` becomes the model; fixed joints on the chain
// are merged into the moving body before them, and subtrees hanging off the
// chain (e.g. gripper fingers) are merged rigidly at their zero configuration.
class ArmModelBuilder {
 public:
  enum class JointKind { kRevolute, kContinuous, kPrismatic, kFixed };

  struct LinkSpec {
    std::string name;
    std::optional<Inertial> inertial;        // in the link frame
    std::vector<CollisionShape> collisions;  // origin in the link frame
  };
  struct JointSpec {
    std::string name;
    JointKind kind = JointKind::kRevolute;
    std::string parent, child;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent->joint
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // joint frame
    double lower = -1e300, upper = 1e300, velocity_limit = 1e300,
           effort_limit = 1e300, acceleration_limit = 1e300;
    double armature = 0.0, viscous_friction = 0.0, coulomb_friction = 0.0;
  };

  explicit ArmModelBuilder(std::string name) : name_(std::move(name)) {}
  ArmModelBuilder& add_link(LinkSpec link);
  ArmModelBuilder& add_joint(JointSpec joint);
  ArmModelBuilder& set_gravity(const Eigen::Vector3d& g);
  ArmModelBuilder& allow_collision(std::string link_a, std::string link_b);

  // Throws ModelError with a message naming the link or joint at fault. An
  // empty `base` means the tree's root; an empty `tip` means the single leaf
  // reached through the most moving joints.
  ArmModel build(const std::string& base = "",
                 const std::string& tip = "") const;

  const std::vector<LinkSpec>& links() const { return links_; }
  const std::vector<JointSpec>& joints() const { return joints_; }

 private:
  std::string name_;
  std::vector<LinkSpec> links_;
  std::vector<JointSpec> joints_;
  std::vector<std::pair<std::string, std::string>> allowed_;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
};

}  // namespace natmo
