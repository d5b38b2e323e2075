// Scene objects as solids, sphere covers of the collision primitives and the
// (robot sphere, scene object) pairs of distance maps: the geometry the
// compiler's lowering, the law and the planner share.
#include "natmo/model/scene_geometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace natmo {

using ir::kAll;
using ir::kListed;
using ir::SceneObject;
using ir::TaskMap;

Solid scene_solid(const ir::SceneObject& object) {
  switch (object.shape) {
    case ir::ObjectShape::kSphere:
      return Solid::sphere(object.pose.translation(), object.radius);
    case ir::ObjectShape::kBox:
      return Solid::box(object.pose, object.size);
    case ir::ObjectShape::kCylinder:
      return Solid::cylinder(object.pose, object.radius, object.length);
  }
  return Solid::sphere(object.pose.translation(), object.radius);
}

std::vector<Solid> scene_solids(const std::vector<ir::SceneObject>& objects) {
  std::vector<Solid> solids;
  solids.reserve(objects.size());
  for (const ir::SceneObject& object : objects) {
    solids.push_back(scene_solid(object));
  }
  return solids;
}

double object_distance(const SceneObject& object, const Eigen::Vector3d& point,
                       Eigen::Vector3d* grad) {
  // The closed forms of geometry.cpp, for a sphere of radius zero.
  const DistanceResult r = sphere_distance(point, 0.0, scene_solid(object));
  *grad = r.normal;
  return r.distance;
}

std::vector<CoverSphere> sphere_cover(const CollisionShape& shape) {
  std::vector<CoverSphere> spheres;
  double radius = shape.radius;
  double length = 0.0;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  switch (shape.kind) {
    case ShapeKind::kSphere:
      spheres.push_back({shape.origin.translation(), shape.radius});
      return spheres;
    case ShapeKind::kCapsule:
    case ShapeKind::kCylinder:
      length = shape.length;
      break;
    case ShapeKind::kBox: {
      Eigen::Index longest = 0;
      shape.size.maxCoeff(&longest);
      length = shape.size[longest];
      axis = Eigen::Vector3d::Unit(longest);
      const double a = shape.size[(longest + 1) % 3];
      const double b = shape.size[(longest + 2) % 3];
      radius = 0.5 * std::hypot(a, b);  // half-diagonal of the cross-section
      break;
    }
  }
  if (!(radius > 0.0)) return spheres;
  // A capsule of `radius` around the axis segment contains the primitive;
  // spheres spaced s <= radius along it, grown to sqrt(r^2 + s^2/4), contain
  // the capsule.
  const int count =
      std::max(1, static_cast<int>(std::ceil(length / radius))) + 1;
  const double spacing = length / (count - 1);
  const double grown = std::sqrt(radius * radius + 0.25 * spacing * spacing);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d local = (-0.5 * length + i * spacing) * axis;
    spheres.push_back({shape.origin * local, grown});
  }
  return spheres;
}

std::vector<int> selected_collisions(const ArmModel& model,
                                     const TaskMap& map) {
  const int count = static_cast<int>(model.collisions.size());
  auto check = [&](int c) {
    if (c < 0 || c >= count) {
      throw std::invalid_argument(fmt::format(
          "distance map names collision primitive {}, but the arm has {}", c,
          count));
    }
  };
  std::vector<int> out;
  if (map.collision >= 0) {
    check(map.collision);
    out.push_back(map.collision);
  } else if (map.collision == kAll) {
    for (int c = 0; c < count; ++c) {
      if (model.collisions[c].body >= 0) out.push_back(c);
    }
  } else if (map.collision == kListed) {
    for (int c : map.collisions) {
      check(c);
      if (std::find(out.begin(), out.end(), c) != out.end()) {
        throw std::invalid_argument(
            fmt::format("distance map lists collision primitive {} twice", c));
      }
      if (model.collisions[c].body >= 0) out.push_back(c);
    }
  } else {
    throw std::invalid_argument(fmt::format(
        "distance map has collision {}: not an index, kAll or kListed",
        map.collision));
  }
  return out;
}

std::vector<int> selected_objects(const TaskMap& map, int objects) {
  auto check = [&](int o) {
    if (o < 0 || o >= objects) {
      throw std::invalid_argument(fmt::format(
          "distance map names scene object {}, but the scene has {}", o,
          objects));
    }
  };
  std::vector<int> out;
  if (map.object >= 0) {
    check(map.object);
    out.push_back(map.object);
  } else if (map.object == kAll && map.is_selection()) {
    for (int o = 0; o < objects; ++o) out.push_back(o);
  } else if (map.object == kListed && map.is_selection()) {
    for (int o : map.objects) {
      check(o);
      if (std::find(out.begin(), out.end(), o) != out.end()) {
        throw std::invalid_argument(
            fmt::format("distance map lists scene object {} twice", o));
      }
      out.push_back(o);
    }
  } else {
    throw std::invalid_argument(
        fmt::format("distance map has object {}: {}", map.object,
                    map.is_selection() ? "not an index, kAll or kListed"
                                       : "one pair needs an object index"));
  }
  return out;
}

std::vector<DistancePair> distance_pairs(const ArmModel& model,
                                         const TaskMap& map, int objects) {
  std::vector<DistancePair> out;
  if (!map.is_selection()) {
    // The pair as written (e.g. by code): its sphere is not recomputed, and
    // its primitive index is only a name.
    out.push_back({map.collision, map.sphere, map.body, map.point, map.radius,
                   selected_objects(map, objects).front()});
    return out;
  }
  const std::vector<int> collisions = selected_collisions(model, map);
  const std::vector<int> chosen = selected_objects(map, objects);
  std::vector<std::vector<CoverSphere>> covers;
  covers.reserve(collisions.size());
  std::size_t per_object = 0;
  for (int c : collisions) {
    covers.push_back(sphere_cover(model.collisions[c]));
    per_object += covers.back().size();
  }
  out.reserve(per_object * chosen.size());
  for (int object : chosen) {
    for (std::size_t i = 0; i < collisions.size(); ++i) {
      const int c = collisions[i];
      for (std::size_t k = 0; k < covers[i].size(); ++k) {
        out.push_back({c, static_cast<int>(k), model.collisions[c].body,
                       covers[i][k].center, covers[i][k].radius, object});
      }
    }
  }
  return out;
}

int distance_pair_count(const ArmModel& model, const TaskMap& map,
                        int objects) {
  if (!map.is_selection()) return 1;
  std::size_t spheres = 0;
  for (int c : selected_collisions(model, map)) {
    spheres += sphere_cover(model.collisions[c]).size();
  }
  return static_cast<int>(spheres * selected_objects(map, objects).size());
}

}  // namespace natmo
