// Ways to get an ArmModel: URDF (urdfdom), a standard or modified DH table, a
// built-in robot embedded in the binary, or an IR's robot reference. All
// throw ModelError with a message that names the file, link or joint at
// fault and how to fix it.
#pragma once

#include <string>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo {

// URDF text or file. `base` empty: the URDF root link. `tip` empty: the leaf
// reached through the most moving joints. `source` names the text in messages.
// Collision meshes become the spheres fitted to them (natmo/model/mesh.hpp,
// with mesh_settings()); relative mesh paths start at `mesh_folder` (a
// file's: its folder).
ArmModel load_urdf_string(const std::string& urdf_xml,
                          const std::string& source = "<urdf>",
                          const std::string& base = "",
                          const std::string& tip = "",
                          const std::string& mesh_folder = "");
ArmModel load_urdf_file(const std::string& path, const std::string& base = "",
                        const std::string& tip = "");
// `urdf_xml` with the collision meshes of each link of `model` (loaded from
// it) replaced by the spheres fitted to them, as <sphere> collisions in the
// link's frame, for users who keep and edit them. Throws ModelError.
std::string urdf_with_sphere_collisions(const std::string& urdf_xml,
                                        const ArmModel& model);

// Built-in models (robots/*.urdf, embedded at build time). A URDF has no
// acceleration limits: builtin_robot sets the maker's published figures from
// builtin_acceleration_limits (Panda and panda_arm: 15, 7.5, 10, 12.5, 15,
// 20, 20 rad/s^2); UR5e, iiwa14 and Puma560 publish none, so their joints
// have none (1e300), nor have the planar arms.
std::vector<std::string> builtin_robot_names();
bool is_builtin_robot(const std::string& name);
const std::string& builtin_robot_urdf(const std::string& name);  // the text
ArmModel builtin_robot(const std::string& name, const std::string& tip = "");
// The published acceleration limits of a built-in robot, one per joint in
// chain order; empty when its maker publishes none.
std::vector<double> builtin_acceleration_limits(const std::string& name);

// Sets each joint's acceleration_limit from `limits` (`use robot ...
// acceleration [...]`, ir::RobotRef::acceleration_limits); empty: leaves
// the model's. Throws ModelError when the sizes differ or a limit is not
// positive.
void set_acceleration_limits(ArmModel& model,
                             const std::vector<double>& limits);

// Places the model's base at `world_T_base`: the first joint's placement,
// the frames and collision primitives on the base are mapped into the world
// frame, so that every pose the kinematics give is a world pose; gravity
// stays the world's. (ir::RobotRef::base_pose.)
void set_base_pose(ArmModel& model, const Eigen::Isometry3d& world_T_base);

// A built-in name or a path to a URDF file.
ArmModel load_robot(const std::string& name_or_path,
                    const std::string& tip = "");

// A DH table (natmo/ir/arm_description.hpp says how its rows are read).
using ir::DhConvention;
using ir::DhRow;
using ir::DhTable;
// Links are named link0 (base) .. linkN and tool; joints joint1 .. jointN.
// Frame "link{i}" is DH frame i (standard DH adds a massless "link{i}_axis"
// frame on joint i's axis, see dh_builder.cpp). Throws ModelError.
ArmModel build_dh_model(const DhTable& table);

// The model an IR's robot reference names: a built-in robot by name, the DH
// table the IR carries, or a URDF file, a relative path being taken from the
// folder of robot.loc.file (where `use robot` was written) when the file is
// there, else as given; each with the reference's tip. Throws ModelError,
// also when the model's joints are not robot.dof.
ArmModel load_model(const ir::RobotRef& robot);

}  // namespace natmo
