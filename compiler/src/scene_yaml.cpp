#include "natmo/compiler/scene_yaml.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "natmo/ir/read_file.hpp"

namespace natmo::compiler {

namespace {

ast::Quantity quantity(double value, ast::Unit unit,
                       const ast::SourceRange& range) {
  ast::Quantity q;
  q.value = value;
  q.unit = unit;
  q.text = fmt::format("{}", value);
  q.range = range;
  return q;
}

ast::ShapeProperty vector_property(const std::string& key,
                                   const Eigen::Vector3d& v, ast::Unit unit,
                                   const ast::SourceRange& range) {
  ast::ShapeProperty property;
  property.key = key;
  property.key_range = range;
  property.range = range;
  ast::Vector vector;
  vector.range = range;
  for (int i = 0; i < 3; ++i)
    vector.elements.push_back(quantity(v[i], unit, range));
  property.vector = vector;
  return property;
}

ast::ShapeProperty scalar_property(const std::string& key, double value,
                                   const ast::SourceRange& range) {
  ast::ShapeProperty property;
  property.key = key;
  property.key_range = range;
  property.range = range;
  property.quantity = quantity(value, ast::Unit::kM, range);
  return property;
}

// A scene number: finite, or the file is refused at the number's line.
struct NotFinite : std::runtime_error {
  using std::runtime_error::runtime_error;
};
double number(const YAML::Node& node) {
  const double value = node.as<double>();
  if (!std::isfinite(value)) {
    throw NotFinite(fmt::format("line {}: the number '{}' is not finite",
                                node.Mark().line + 1, node.Scalar()));
  }
  return value;
}
double number(const YAML::Node& node, double fallback) {
  return node ? number(node) : fallback;
}

// A position as [x, y, z] or {x:, y:, z:}.
Eigen::Vector3d read_position(const YAML::Node& node) {
  if (!node) return Eigen::Vector3d::Zero();
  if (node.IsSequence()) {
    return {number(node[0]), number(node[1]), number(node[2])};
  }
  return {number(node["x"], 0.0), number(node["y"], 0.0),
          number(node["z"], 0.0)};
}

// An orientation quaternion as [x, y, z, w] or {x:, y:, z:, w:}.
Eigen::Quaterniond read_orientation(const YAML::Node& node) {
  if (!node) return Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q;
  if (node.IsSequence()) {
    q = Eigen::Quaterniond(number(node[3]), number(node[0]), number(node[1]),
                           number(node[2]));
  } else {
    q = Eigen::Quaterniond(number(node["w"], 1.0), number(node["x"], 0.0),
                           number(node["y"], 0.0), number(node["z"], 0.0));
  }
  if (q.norm() < 1e-12) return Eigen::Quaterniond::Identity();
  return q.normalized();
}

// Roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation.
Eigen::Vector3d rpy_of(const Eigen::Matrix3d& r) {
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

}  // namespace

SceneYamlResult read_scene_yaml(const std::string& path,
                                const ast::SourceRange& range) {
  SceneYamlResult result;
  std::string text, why;
  if (!read_regular_file(path, &text, &why)) {
    std::error_code missing;
    result.error =
        std::filesystem::exists(path, missing)
            ? why
            : "there is no such file or it cannot be read (a relative path starts from the folder of the file that names it)";
    return result;
  }
  try {
    const YAML::Node root = YAML::Load(text);
    YAML::Node objects = root["world"] ? root["world"]["collision_objects"]
                                       : root["collision_objects"];
    if (!objects || !objects.IsSequence()) {
      result.error = "no world.collision_objects list";
      return result;
    }
    for (const YAML::Node& object : objects) {
      const std::string id = object["id"].as<std::string>("object");
      // MoveIt's object pose (newer files) composes with each primitive's.
      Eigen::Isometry3d object_pose = Eigen::Isometry3d::Identity();
      if (object["pose"]) {
        object_pose.translate(read_position(object["pose"]["position"]));
        object_pose.rotate(read_orientation(object["pose"]["orientation"]));
      }
      const YAML::Node primitives = object["primitives"];
      const YAML::Node poses = object["primitive_poses"];
      if (object["meshes"] && object["meshes"].size() > 0) {
        result.skipped.emplace_back(id, "mesh");
      }
      if (!primitives) continue;
      for (std::size_t i = 0; i < primitives.size(); ++i) {
        const YAML::Node primitive = primitives[i];
        const std::string type = primitive["type"].as<std::string>("");
        const YAML::Node dims = primitive["dimensions"];
        Eigen::Isometry3d pose = object_pose;
        if (poses && i < poses.size()) {
          pose.translate(read_position(poses[i]["position"]));
          pose.rotate(read_orientation(poses[i]["orientation"]));
        }
        ast::Shape shape;
        shape.name = {primitives.size() == 1 ? id : fmt::format("{}_{}", id, i),
                      range};
        shape.range = range;
        shape.properties.push_back(
            vector_property("at", pose.translation(), ast::Unit::kM, range));
        if (type == "box") {
          shape.kind = ast::ShapeKind::kBox;
          shape.properties.push_back(vector_property(
              "size", {number(dims[0]), number(dims[1]), number(dims[2])},
              ast::Unit::kM, range));
        } else if (type == "sphere") {
          shape.kind = ast::ShapeKind::kSphere;
          shape.properties.push_back(
              scalar_property("radius", number(dims[0]), range));
        } else if (type == "cylinder") {
          // MoveIt: dimensions = [height, radius], along the local z axis.
          shape.kind = ast::ShapeKind::kCylinder;
          shape.properties.push_back(
              scalar_property("radius", number(dims[1]), range));
          shape.properties.push_back(
              scalar_property("length", number(dims[0]), range));
        } else {
          result.skipped.emplace_back(shape.name.text,
                                      type.empty() ? "unnamed" : type);
          continue;
        }
        const Eigen::Vector3d rpy = rpy_of(pose.rotation());
        if (!rpy.isZero(0.0)) {
          shape.properties.push_back(
              vector_property("rpy", rpy, ast::Unit::kRad, range));
        }
        result.objects.push_back(std::move(shape));
      }
    }
  } catch (const NotFinite& e) {
    result.error = e.what();
  } catch (const YAML::Exception& e) {
    result.error = e.what();
  }
  return result;
}

}  // namespace natmo::compiler
