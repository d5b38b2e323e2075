// Distances between solid primitives: exact closed forms for a sphere against
// any primitive (the common case: robots approximated by spheres), and FCL
// behind a small adapter for every other pair. Distances are signed: negative
// when the solids overlap (the penetration depth).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "natmo/model/arm_model.hpp"

namespace natmo {

// A primitive placed in the base (world) frame. Cylinders and capsules lie
// along the local z axis, centred on the origin.
struct Solid {
  ShapeKind kind = ShapeKind::kSphere;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double radius = 0.0;                             // sphere, cylinder, capsule
  double length = 0.0;                             // cylinder, capsule
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full edge lengths

  static Solid sphere(const Eigen::Vector3d& center, double radius);
  static Solid box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& size);
  static Solid cylinder(const Eigen::Isometry3d& pose, double radius,
                        double length);
  static Solid capsule(const Eigen::Isometry3d& pose, double radius,
                       double length);
  // A robot collision shape at the given pose of its body.
  static Solid placed(const CollisionShape& shape,
                      const Eigen::Isometry3d& body_pose);

  Eigen::Vector3d center() const { return pose.translation(); }
  // Radius of a sphere about center() that contains the solid (for culling).
  double bounding_radius() const;
};

struct DistanceResult {
  double distance = 0.0;  // signed: < 0 when overlapping
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();  // witness on a (world)
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();  // witness on b (world)
  // Unit vector from b towards a: the gradient of the distance with respect
  // to a translation of a.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
};

// A solid prepared for many queries from moving points and spheres (the
// law's obstacle terms, the simulator's penetration watch): its inverse pose
// and shape constants are computed once, so that the distance of a point
// costs a few multiplications and no witness points. Used to cull pairs
// before the exact closed form with witness points.
class PreparedSolid {
 public:
  explicit PreparedSolid(const Solid& solid);

  const Solid& solid() const { return solid_; }
  const Eigen::Vector3d& center() const { return center_; }
  double bounding_radius() const { return bounding_radius_; }
  // World -> solid frame: R^T and R^T t of the solid's pose (x_local =
  // rotation_to_local() * x_world - offset_to_local()).
  const Eigen::Matrix3d& rotation_to_local() const { return rotation_t_; }
  const Eigen::Vector3d& offset_to_local() const { return offset_; }

  // A point in world (base) coordinates, in the solid's frame.
  Eigen::Vector3d to_local(const Eigen::Vector3d& world) const {
    return rotation_t_ * world - offset_;
  }
  // Euclidean distance from a point (solid frame) to the solid, 0 inside:
  // max(0, signed distance), in closed form. A sphere of radius r about the
  // point is at least outside_distance() - r from the solid.
  double outside_distance(const Eigen::Vector3d& local) const;
  // natmo::sphere_distance(center, radius, solid()), with the stored inverse
  // pose.
  DistanceResult sphere_distance(const Eigen::Vector3d& center,
                                 double radius) const;

 private:
  Solid solid_;
  Eigen::Matrix3d rotation_t_;
  Eigen::Vector3d center_, offset_;
  // Box: half edges; cylinder and capsule: (radius, half length, -);
  // sphere: (radius, -, -).
  Eigen::Vector3d half_;
  double bounding_radius_ = 0.0;
};

// Inline: the culls call it for every candidate pair.
inline double PreparedSolid::outside_distance(const Eigen::Vector3d& p) const {
  switch (solid_.kind) {
    case ShapeKind::kBox: {
      const Eigen::Vector3d excess = (p.cwiseAbs() - half_).cwiseMax(0.0);
      return excess.norm();
    }
    case ShapeKind::kCylinder: {
      const double rho_squared = p.x() * p.x() + p.y() * p.y();
      const double dz = std::max(std::abs(p.z()) - half_.y(), 0.0);
      if (rho_squared <= half_.x() * half_.x()) return dz;
      const double dr = std::sqrt(rho_squared) - half_.x();
      return std::sqrt(dr * dr + dz * dz);
    }
    case ShapeKind::kCapsule: {
      const double dz = std::max(std::abs(p.z()) - half_.y(), 0.0);
      const double axis = std::sqrt(p.x() * p.x() + p.y() * p.y() + dz * dz);
      return std::max(axis - half_.x(), 0.0);
    }
    case ShapeKind::kSphere:
      break;
  }
  return std::max(p.norm() - half_.x(), 0.0);
}

// Exact signed distance from a sphere to any solid.
DistanceResult sphere_distance(const Eigen::Vector3d& center, double radius,
                               const Solid& other);

// Signed distance between any two solids: closed forms when one is a sphere,
// FCL otherwise.
DistanceResult distance(const Solid& a, const Solid& b);

// The same through FCL for every pair (used for non-sphere pairs, and as the
// reference in tests and benchmarks).
DistanceResult fcl_distance(const Solid& a, const Solid& b);

// True when the solids overlap by more than `margin` (margin > 0 also counts
// near misses closer than margin).
bool in_contact(const Solid& a, const Solid& b, double margin = 0.0);

}  // namespace natmo
