// The model of an IR's robot reference, for running a task from its IR
// without the compiler (natmo run task.ir.json).
#include <fmt/format.h>

#include <filesystem>

#include "natmo/model/robots.hpp"

namespace natmo {

namespace {

namespace fs = std::filesystem;

// A relative URDF path is first taken from the folder of the file that
// named it, as the compiler does, then as given (from the current folder).
std::string urdf_path(const ir::RobotRef& robot) {
  const fs::path path(robot.name);
  if (path.is_absolute() || robot.loc.file.empty()) return robot.name;
  const fs::path beside =
      (fs::path(robot.loc.file).parent_path() / path).lexically_normal();
  std::error_code error;
  if (fs::is_regular_file(beside, error)) return beside.string();
  return robot.name;
}

// A DH model's tip is one of its frames (the compiler's `use robot NAME tip
// FRAME` checks that it exists).
void set_dh_tip(ArmModel& model, const std::string& tip) {
  const std::optional<int> frame = model.find_frame(tip);
  if (!frame) {
    throw ModelError(fmt::format(
        "robot '{}' has no frame '{}' for its tip (did you mean '{}'?)",
        model.name, tip, model.closest_frame_name(tip)));
  }
  model.tip_frame = *frame;
  model.tip_link = tip;
}

}  // namespace

void set_base_pose(ArmModel& model, const Eigen::Isometry3d& world_T_base) {
  for (Joint& joint : model.joints) {
    if (joint.parent < 0) joint.placement = world_T_base * joint.placement;
  }
  for (Frame& frame : model.frames) {
    if (frame.body < 0) frame.placement = world_T_base * frame.placement;
  }
  for (CollisionShape& shape : model.collisions) {
    if (shape.body < 0) shape.origin = world_T_base * shape.origin;
  }
}

ArmModel load_model(const ir::RobotRef& robot) {
  ArmModel model;
  switch (robot.source) {
    case ir::RobotSource::kBuiltin:
      model = builtin_robot(robot.name, robot.tip);
      break;
    case ir::RobotSource::kUrdf:
      model = load_urdf_file(urdf_path(robot), "", robot.tip);
      break;
    case ir::RobotSource::kDh:
      if (!robot.dh) {
        throw ModelError(
            fmt::format("robot '{}' comes from a DH table, and the IR has none",
                        robot.name));
      }
      model = build_dh_model(*robot.dh);
      if (!robot.tip.empty()) set_dh_tip(model, robot.tip);
      break;
  }
  // The IR's sizes were checked against robot.dof: a model file changed
  // since the IR was written would not fit them.
  if (model.dof() != robot.dof) {
    throw ModelError(fmt::format(
        "robot '{}' has {} moving joints, the IR was written for {}",
        robot.name, model.dof(), robot.dof));
  }
  set_acceleration_limits(model, robot.acceleration_limits);
  set_base_pose(model, robot.base_pose);
  return model;
}

}  // namespace natmo
