// The robot: a `robot` block built into a DH model, or the robot the
// driver loaded (a built-in robot or a URDF file), and its tip.
#include <algorithm>
#include <map>

#include "natmo/compiler/overloaded.hpp"
#include "sema/checker.hpp"

namespace natmo::compiler::sema {

void Checker::resolve_robot() {
  const ast::UseRobot* use = c_.use_robot;
  if (!use) return;
  c_.robot_name = use->robot.text;
  for (const ast::RobotDecl* decl : robot_decls_) {
    if (!use->robot_is_string && decl->name.text == use->robot.text) {
      c_.robot_decl = decl;
      c_.robot_source = decl->name.text;
      build_dh_robot(*decl);
      if (c_.arm && use->tip) set_tip(*use->tip);
      set_acceleration_limits(*use);
      set_base_pose(*use);
      return;
    }
  }
  if (c_.loaded_robot) {
    use_loaded_robot(*use);
    set_acceleration_limits(*use);
    set_base_pose(*use);
    return;
  }
  std::vector<std::string> names = builtin_robot_names();
  for (const ast::RobotDecl* decl : robot_decls_) {
    names.push_back(decl->name.text);
  }
  d_.report(DK::kUnknownRobot, use->robot.range, use->robot.text,
            join(builtin_robot_names()));
  did_you_mean(use->robot, names);
}

// A built-in robot or a URDF file, as the resolve step loaded it: first
// without the tip, so that a wrong tip is reported against its frames.
void Checker::use_loaded_robot(const ast::UseRobot& use) {
  const Compilation::LoadedRobot& loaded = *c_.loaded_robot;
  c_.robot_source = loaded.source;
  if (!loaded.error.empty()) {
    d_.report(DK::kRobotLoadFailed, use.robot.range, use.robot.text,
              loaded.error);
    return;
  }
  c_.arm = loaded.arm;
  if (!use.tip) return;
  set_tip(*use.tip);
  if (!c_.arm) return;
  if (!loaded.tip_error.empty()) {
    d_.report(DK::kRobotLoadFailed, use.robot.range, use.robot.text,
              loaded.tip_error);
    c_.arm.reset();
    return;
  }
  c_.arm = loaded.arm_at_tip;
}

// `use robot NAME ... acceleration [...]`: one positive limit per joint
// (plain numbers, rad/s^2 or m/s^2), set on the model the checks and the
// lowering read.
void Checker::set_acceleration_limits(const ast::UseRobot& use) {
  if (!use.acceleration || !c_.arm) return;
  const ast::Vector& v = *use.acceleration;
  const int n = c_.arm->dof();
  if (static_cast<int>(v.elements.size()) != n) {
    d_.report(DK::kAccelerationLimitsSize, v.range, c_.robot_name,
              v.elements.size(), n);
    return;
  }
  std::vector<double> limits;
  bool ok = true;
  for (int j = 0; j < n; ++j) {
    const ast::Quantity& a = v.elements[j];
    if (!quantity_ok(a, Dimension::kNone, "an acceleration limit")) {
      ok = false;
      continue;
    }
    if (!(a.si() > 0.0)) {
      d_.report(DK::kAccelerationLimitNotPositive, a.range, j + 1,
                c_.arm->joints[j].name, show(a));
      ok = false;
    }
    limits.push_back(a.si());
  }
  if (!ok) return;
  auto arm = std::make_shared<ArmModel>(*c_.arm);
  natmo::set_acceleration_limits(*arm, limits);
  c_.arm = arm;
}

// `use robot NAME ... at [x, y, z] rpy [r, p, y]`: a position (lengths)
// and roll, pitch, yaw (angles); the model the checks read is placed there,
// so that it meets the scenes and goals in their world frame.
void Checker::set_base_pose(const ast::UseRobot& use) {
  if (!use.at || !c_.arm) return;
  const auto at = vector3(*use.at, Dimension::kLength, "the base position",
                          "a position has 3");
  std::optional<Eigen::Vector3d> rpy = Eigen::Vector3d::Zero();
  if (use.rpy) {
    rpy = vector3(*use.rpy, Dimension::kAngle, "the base orientation",
                  "roll, pitch, yaw are 3");
  }
  if (!at || !rpy) return;
  c_.base_pose = Eigen::Isometry3d::Identity();
  c_.base_pose.translation() = *at;
  c_.base_pose.linear() = rpy_matrix(*rpy);
  auto arm = std::make_shared<ArmModel>(*c_.arm);
  natmo::set_base_pose(*arm, c_.base_pose);
  c_.arm = arm;
}

void Checker::check_collision_geometry() {
  if (!c_.arm || !c_.use_robot) return;
  const bool any_object =
      std::any_of(scene_objects_.begin(), scene_objects_.end(),
                  [](const auto& scene) { return !scene.second.empty(); });
  if (!any_object) return;
  const ArmModel& arm = *c_.arm;
  const ast::SourceRange& place = c_.use_robot->robot.range;
  for (int body = 0; body < arm.dof(); ++body) {
    const bool has = std::any_of(
        arm.collisions.begin(), arm.collisions.end(),
        [&](const CollisionShape& shape) { return shape.body == body; });
    if (!has) {
      d_.report(DK::kLinkWithoutCollision, place, arm.joints[body].child_link,
                c_.robot_name);
    }
  }
}

// Checks that the tip names a frame of the model loaded without it.
void Checker::set_tip(const ast::Name& tip) {
  if (c_.arm->find_frame(tip.text)) {
    if (c_.robot_decl) {
      auto arm = std::make_shared<ArmModel>(*c_.arm);
      arm->tip_frame = *arm->find_frame(tip.text);
      arm->tip_link = tip.text;
      c_.arm = arm;
    }
    return;
  }
  d_.report(DK::kUnknownFrame, tip.range, c_.robot_name, tip.text);
  did_you_mean(tip, frame_names());
  c_.arm.reset();
}

void Checker::build_dh_robot(const ast::RobotDecl& decl) {
  DhTable table;
  table.name = decl.name.text;
  bool ok = true;
  std::map<std::string, ast::SourceRange> seen;
  auto once = [&](const std::string& key, const ast::SourceRange& range) {
    if (!seen.emplace(key, range).second) {
      d_.report(DK::kDuplicateProperty, range, key);
      return false;
    }
    return true;
  };
  for (const ast::RobotStmt& stmt : decl.body) {
    std::visit(overloaded{
                   [&](const ast::RobotSetting& setting) {
                     if (!once(setting.key, setting.key_range)) {
                       ok = false;
                       return;
                     }
                     ok = robot_setting(setting, table) && ok;
                   },
                   [&](const ast::DhJoint& joint) {
                     DhRow row;
                     ok = dh_row(joint, row) && ok;
                     table.rows.push_back(std::move(row));
                   },
               },
               stmt);
  }
  if (table.rows.empty()) {
    d_.report(DK::kEmptyRobot, decl.name.range, decl.name.text);
    return;
  }
  if (!ok) return;
  try {
    c_.arm = std::make_shared<ArmModel>(build_dh_model(table));
    c_.dh_table = table;
  } catch (const ModelError& e) {
    d_.report(DK::kRobotLoadFailed, decl.name.range, decl.name.text, e.what());
  }
}

// `dh`, `gravity` or `tool` of a `robot` block, into `table`.
bool Checker::robot_setting(const ast::RobotSetting& setting, DhTable& table) {
  if (setting.key == "dh") {
    table.convention = setting.word == "modified" ? DhConvention::kModified
                                                  : DhConvention::kStandard;
    return true;
  }
  if (setting.key == "gravity") {
    auto g = vector3(*setting.vector, Dimension::kNone, "the gravity vector",
                     "a vector has 3");
    if (g) table.gravity = *g;
    return g.has_value();
  }
  // tool
  auto position = vector3(*setting.vector, Dimension::kLength,
                          "the tool offset", "a position has 3");
  std::optional<Eigen::Vector3d> rpy = Eigen::Vector3d::Zero();
  if (setting.rpy) {
    rpy = vector3(*setting.rpy, Dimension::kAngle, "the tool rpy",
                  "roll, pitch, yaw are 3");
  }
  if (!position || !rpy) return false;
  table.tool = Eigen::Isometry3d::Identity();
  table.tool.translate(*position);
  table.tool.rotate(rpy_matrix(*rpy));
  return true;
}

bool Checker::dh_row(const ast::DhJoint& joint, DhRow& row) {
  bool ok = true;
  row.type = joint.prismatic ? JointType::kPrismatic : JointType::kRevolute;
  const Dimension joint_dim =
      joint.prismatic ? Dimension::kLength : Dimension::kAngle;
  std::map<std::string, ast::SourceRange> seen;
  auto once = [&](const std::string& key, const ast::SourceRange& range) {
    if (!seen.emplace(key, range).second) {
      d_.report(DK::kDuplicateProperty, range, key);
      ok = false;
      return false;
    }
    return true;
  };
  for (const ast::DhJoint::Param& param : joint.params) {
    if (!once(param.key, param.key_range)) continue;
    const bool angle = param.key == "alpha" || param.key == "theta";
    const std::string what = "DH parameter " + param.key;
    if (!quantity_ok(param.value,
                     angle ? Dimension::kAngle : Dimension::kLength, what)) {
      ok = false;
      continue;
    }
    const double v = param.value.si();
    if (param.key == "a") row.a = v;
    if (param.key == "alpha") row.alpha = v;
    if (param.key == "d") row.d = v;
    if (param.key == "theta") row.theta = v;
  }
  for (const ast::LinkProperty& p : joint.properties) {
    if (!once(p.key, p.key_range)) continue;
    if (p.key == "mass") {
      ok = quantity_ok(*p.quantity, Dimension::kMass, "the mass") &&
           positive(*p.quantity, "the mass") && ok;
      row.inertial.mass = p.quantity->si();
    } else if (p.key == "com") {
      if (auto com = vector3(*p.vector, Dimension::kLength,
                             "the centre of mass", "a position has 3")) {
        row.inertial.com = *com;
      } else {
        ok = false;
      }
    } else if (p.key == "inertia") {
      ok = inertia(p, row.inertial.inertia) && ok;
    } else if (p.key == "limits") {
      const bool lower_ok = quantity_ok(*p.lower, joint_dim, "the lower limit");
      const bool upper_ok = quantity_ok(*p.upper, joint_dim, "the upper limit");
      if (lower_ok && upper_ok && p.lower->si() > p.upper->si()) {
        d_.report(DK::kLimitsReversed, p.range, show(*p.lower), show(*p.upper));
        ok = false;
      }
      ok = ok && lower_ok && upper_ok;
      row.lower = p.lower->si();
      row.upper = p.upper->si();
    } else {
      const std::string what = "the " + p.key;
      ok = quantity_ok(*p.quantity, Dimension::kNone, what) && ok;
      const double v = p.quantity->si();
      if (p.key == "armature") {
        if (v < 0) {
          d_.report(DK::kNotPositive, p.quantity->range, what,
                    show(*p.quantity));
          ok = false;
        }
        row.armature = v;
      } else {
        ok = positive(*p.quantity, what) && ok;
        (p.key == "velocity"       ? row.velocity_limit
         : p.key == "acceleration" ? row.acceleration_limit
                                   : row.effort_limit) = v;
      }
    }
  }
  for (const ast::Shape& shape : joint.collisions) {
    SceneObject object;
    if (!shape_ok(shape, object)) {
      ok = false;
      continue;
    }
    CollisionShape collision;
    collision.kind = shape.kind == ast::ShapeKind::kBox ? ShapeKind::kBox
                     : shape.kind == ast::ShapeKind::kSphere
                         ? ShapeKind::kSphere
                         : ShapeKind::kCylinder;
    collision.origin = object.pose;
    collision.radius = object.radius;
    collision.length = object.length;
    collision.size = object.size;
    row.collisions.push_back(collision);
  }
  return ok;
}

// `inertia [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` or a symmetric 3x3 matrix.
bool Checker::inertia(const ast::LinkProperty& p, Eigen::Matrix3d& out) {
  const std::string what = "the inertia";
  if (p.vector) {
    const ast::Vector& v = *p.vector;
    if (v.elements.size() != 6) {
      d_.report(DK::kVectorSize, v.range, what, v.elements.size(),
                "it takes 6: [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]");
      return false;
    }
    Eigen::VectorXd x(6);
    for (int i = 0; i < 6; ++i) {
      if (!quantity_ok(v.elements[i], Dimension::kNone, what)) return false;
      x[i] = v.elements[i].si();
    }
    out << x[0], x[3], x[5], x[3], x[1], x[4], x[5], x[4], x[2];
  } else {
    auto m = matrix(*p.matrix, 3, what, "an inertia is 3x3");
    if (!m) return false;
    out = *m;
  }
  return spd(out, what, p.vector ? p.vector->range : p.matrix->range);
}

}  // namespace natmo::compiler::sema
