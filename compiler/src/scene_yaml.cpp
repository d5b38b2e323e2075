#include "natmo/compiler/scene_yaml.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "natmo/ir/read_file.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/mesh.hpp"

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

// A scene file natmo refuses, with the reason (the number's line, the
// object's name).
struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
double number(const YAML::Node& node) {
  const double value = node.as<double>();
  if (!std::isfinite(value)) {
    throw SceneError(fmt::format("line {}: the number '{}' is not finite",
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

// Part i of an object (a primitive or a mesh) at poses[i], which composes
// with the object's pose; the object's pose when poses has no entry i.
Eigen::Isometry3d part_pose(const Eigen::Isometry3d& object_pose,
                            const YAML::Node& poses, std::size_t i) {
  Eigen::Isometry3d pose = object_pose;
  if (poses && i < poses.size()) {
    pose.translate(read_position(poses[i]["position"]));
    pose.rotate(read_orientation(poses[i]["orientation"]));
  }
  return pose;
}

// An object's shape at `pose` (its translation; add_rotation its rotation).
ast::Shape placed_shape(const std::string& name, const Eigen::Isometry3d& pose,
                        const ast::SourceRange& range) {
  ast::Shape shape;
  shape.name = {name, range};
  shape.range = range;
  shape.properties.push_back(
      vector_property("at", pose.translation(), ast::Unit::kM, range));
  return shape;
}

void add_rotation(ast::Shape& shape, const Eigen::Isometry3d& pose,
                  const ast::SourceRange& range) {
  const Eigen::Vector3d rpy = rpy_of(pose.rotation());
  if (!rpy.isZero(0.0)) {
    shape.properties.push_back(
        vector_property("rpy", rpy, ast::Unit::kRad, range));
  }
}

enum class Primitive { kBox, kSphere, kCylinder };

// A primitive's type: a word (box, sphere, cylinder) or a SolidPrimitive
// constant as ROS message dumps write it (1 box, 2 sphere, 3 cylinder).
Primitive primitive_type(const YAML::Node& type, const std::string& object) {
  std::string word = type ? type.as<std::string>("") : "";
  for (char& c : word)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (word == "box" || word == "1") return Primitive::kBox;
  if (word == "sphere" || word == "2") return Primitive::kSphere;
  if (word == "cylinder" || word == "3") return Primitive::kCylinder;
  const std::string line =
      type ? fmt::format("line {}: ", type.Mark().line + 1) : "";
  if (word == "cone" || word == "4") {
    throw SceneError(fmt::format(
        "{}object '{}' is a cone, which natmo does not have; give it as a cylinder around it or as a mesh",
        line, object));
  }
  throw SceneError(fmt::format(
      "{}object '{}' has the primitive type '{}'; natmo knows box (1), sphere (2) and cylinder (3), and meshes under `meshes`",
      line, object, word.empty() ? "(none)" : word));
}

// A scene mesh: vertices as [x, y, z] or {x:, y:, z:}; triangles as
// [i, j, k] or {vertex_indices: [i, j, k]} (shape_msgs/Mesh).
TriangleMesh read_mesh(const YAML::Node& node, const std::string& object) {
  TriangleMesh mesh;
  const YAML::Node vertices = node["vertices"];
  const YAML::Node triangles = node["triangles"];
  if (!vertices || !vertices.IsSequence() || !triangles ||
      !triangles.IsSequence()) {
    throw SceneError(fmt::format(
        "line {}: mesh '{}' needs a `vertices` list and a `triangles` list",
        node.Mark().line + 1, object));
  }
  for (const YAML::Node& v : vertices)
    mesh.vertices.push_back(read_position(v));
  for (const YAML::Node& t : triangles) {
    const YAML::Node indices = t.IsMap() ? t["vertex_indices"] : t;
    if (!indices || !indices.IsSequence() || indices.size() != 3) {
      throw SceneError(
          fmt::format("line {}: mesh '{}': a triangle is three vertex indices",
                      t.Mark().line + 1, object));
    }
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      tri[k] = indices[k].as<int>();
      if (tri[k] < 0 || tri[k] >= static_cast<int>(mesh.vertices.size())) {
        throw SceneError(fmt::format(
            "line {}: mesh '{}': vertex index {} is outside its {} vertices",
            t.Mark().line + 1, object, tri[k], mesh.vertices.size()));
      }
    }
    mesh.triangles.push_back(tri);
  }
  if (mesh.triangles.empty()) {
    throw SceneError(fmt::format("line {}: mesh '{}' has no triangles",
                                 node.Mark().line + 1, object));
  }
  return mesh;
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
      for (std::size_t i = 0; primitives && i < primitives.size(); ++i) {
        const YAML::Node primitive = primitives[i];
        const YAML::Node dims = primitive["dimensions"];
        const Eigen::Isometry3d pose = part_pose(object_pose, poses, i);
        const std::string name =
            primitives.size() == 1 ? id : fmt::format("{}_{}", id, i);
        ast::Shape shape = placed_shape(name, pose, range);
        switch (primitive_type(primitive["type"], name)) {
          case Primitive::kBox:
            shape.kind = ast::ShapeKind::kBox;
            shape.properties.push_back(vector_property(
                "size", {number(dims[0]), number(dims[1]), number(dims[2])},
                ast::Unit::kM, range));
            break;
          case Primitive::kSphere:
            shape.kind = ast::ShapeKind::kSphere;
            shape.properties.push_back(
                scalar_property("radius", number(dims[0]), range));
            break;
          case Primitive::kCylinder:
            // MoveIt: dimensions = [height, radius], along the local z axis.
            shape.kind = ast::ShapeKind::kCylinder;
            shape.properties.push_back(
                scalar_property("radius", number(dims[1]), range));
            shape.properties.push_back(
                scalar_property("length", number(dims[0]), range));
            break;
        }
        add_rotation(shape, pose, range);
        result.objects.push_back(std::move(shape));
      }
      const YAML::Node meshes = object["meshes"];
      const YAML::Node mesh_poses = object["mesh_poses"];
      for (std::size_t m = 0; meshes && m < meshes.size(); ++m) {
        const Eigen::Isometry3d pose = part_pose(object_pose, mesh_poses, m);
        const std::string name =
            meshes.size() == 1 ? id : fmt::format("{}_mesh{}", id, m);
        const TriangleMesh mesh = read_mesh(meshes[m], name);
        SphereFit fit;
        try {
          fit = mesh_spheres(mesh, mesh_settings());
        } catch (const ModelError& e) {
          throw SceneError(fmt::format("object '{}': {}", name, e.what()));
        }
        // A mesh takes part as the spheres fitted to it (mesh.hpp), each an
        // object of its own.
        for (std::size_t j = 0; j < fit.spheres.size(); ++j) {
          const FittedSphere& sphere = fit.spheres[j];
          ast::Shape shape =
              placed_shape(fmt::format("{}_s{}", name, j),
                           pose * Eigen::Translation3d(sphere.center), range);
          shape.kind = ast::ShapeKind::kSphere;
          shape.properties.push_back(
              scalar_property("radius", sphere.radius, range));
          result.objects.push_back(std::move(shape));
        }
      }
    }
  } catch (const SceneError& e) {
    result.error = e.what();
  } catch (const YAML::Exception& e) {
    result.error = e.what();
  }
  return result;
}

}  // namespace natmo::compiler
