// Scene objects and the collision primitives of `robot` blocks: their
// properties, and each as a solid for the start-collision test.
#include <algorithm>
#include <cmath>

#include "sema/checker.hpp"

namespace natmo::compiler::sema {

bool Checker::shape_ok(const ast::Shape& shape, SceneObject& object) {
  object.shape = &shape;
  const char* kind = ast::shape_name(shape.kind);
  const std::string label = shape.name.text.empty()
                                ? std::string("the ") + kind
                                : fmt::format("{} '{}'", kind, shape.name.text);
  std::vector<std::string> allowed, required;
  switch (shape.kind) {
    case ast::ShapeKind::kBox:
      allowed = {"at", "size", "rpy"};
      required = {"at", "size"};
      break;
    case ast::ShapeKind::kSphere:
      allowed = {"at", "radius"};
      required = {"at", "radius"};
      break;
    case ast::ShapeKind::kCylinder:
      allowed = {"at", "radius", "length", "axis", "rpy"};
      required = {"at", "radius", "length"};
      break;
  }
  bool ok = true;
  std::map<std::string, int> count;
  Eigen::Vector3d at = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> axis;
  for (const ast::ShapeProperty& p : shape.properties) {
    if (std::find(allowed.begin(), allowed.end(), p.key) == allowed.end()) {
      d_.report(DK::kShapePropertyNotApplicable, p.key_range, p.key, kind, kind,
                join(allowed));
      ok = false;
      continue;
    }
    if (++count[p.key] > 1) {
      d_.report(DK::kDuplicateProperty, p.key_range, p.key);
      ok = false;
      continue;
    }
    const std::string what = fmt::format("the {} of {}", p.key, label);
    if (p.key == "at") {
      auto v = vector3(*p.vector, Dimension::kLength, what, "a position has 3");
      ok = v.has_value() && ok;
      if (v) at = *v;
    } else if (p.key == "rpy") {
      auto v =
          vector3(*p.vector, Dimension::kAngle, what, "roll, pitch, yaw are 3");
      ok = v.has_value() && ok;
      if (v) rpy = *v;
    } else if (p.key == "axis") {
      axis = vector3(*p.vector, Dimension::kNone, what, "a direction has 3");
      if (axis && axis->norm() == 0) {
        d_.report(DK::kNotPositive, p.vector->range, "the length of " + what,
                  "0");
        axis.reset();
      }
      ok = axis.has_value() && ok;
    } else if (p.key == "size") {
      auto v =
          vector3(*p.vector, Dimension::kLength, what, "a box has 3 edges");
      if (v) {
        for (int i = 0; i < 3; ++i) {
          if (!positive(p.vector->elements[i], what)) v.reset();
          if (!v) break;
        }
      }
      ok = v.has_value() && ok;
      if (v) object.size = *v;
    } else {  // radius, length
      const bool good = quantity_ok(*p.quantity, Dimension::kLength, what) &&
                        positive(*p.quantity, what);
      ok = good && ok;
      (p.key == "radius" ? object.radius : object.length) = p.quantity->si();
    }
  }
  for (const std::string& key : required) {
    if (!count[key]) {
      d_.report(DK::kMissingShapeProperty, shape.range, label, key);
      ok = false;
    }
  }
  object.pose = Eigen::Isometry3d::Identity();
  object.pose.translate(at);
  Eigen::Matrix3d rotation = rpy_matrix(rpy);
  if (axis) {
    rotation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(),
                                                  axis->normalized())
                   .toRotationMatrix();
  }
  object.pose.rotate(rotation);
  object.solid =
      shape.kind == ast::ShapeKind::kBox ? Solid::box(object.pose, object.size)
      : shape.kind == ast::ShapeKind::kSphere
          ? Solid::sphere(object.pose.translation(), object.radius)
          : Solid::cylinder(object.pose, object.radius, object.length);
  return ok;
}

void Checker::check_scene(ast::SceneDecl& scene) {
  if (scene.from_file) {
    const SceneYamlResult& read = c_.scene_files.at(&scene);
    // The path as written: the resolved one depends on the folder natmo
    // runs in.
    const std::string& written = scene.from_file->text;
    if (!read.error.empty()) {
      d_.report(DK::kSceneFileError, scene.from_file->range, written,
                read.error);
      return;
    }
  }
  std::map<std::string, ast::SourceRange> names;
  std::vector<SceneObject>& objects = scene_objects_[scene.name.text];
  for (const ast::Shape& shape : scene.objects) {
    define(names, ast::shape_name(shape.kind), shape.name);
    SceneObject object;
    if (shape_ok(shape, object)) objects.push_back(object);
  }
}

}  // namespace natmo::compiler::sema
