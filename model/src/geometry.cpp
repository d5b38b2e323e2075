#include "natmo/model/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace natmo {

Solid Solid::sphere(const Eigen::Vector3d& center, double radius) {
  Solid s;
  s.kind = ShapeKind::kSphere;
  s.pose.translation() = center;
  s.radius = radius;
  return s;
}

Solid Solid::box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& size) {
  Solid s;
  s.kind = ShapeKind::kBox;
  s.pose = pose;
  s.size = size;
  return s;
}

Solid Solid::cylinder(const Eigen::Isometry3d& pose, double radius,
                      double length) {
  Solid s;
  s.kind = ShapeKind::kCylinder;
  s.pose = pose;
  s.radius = radius;
  s.length = length;
  return s;
}

Solid Solid::capsule(const Eigen::Isometry3d& pose, double radius,
                     double length) {
  Solid s = cylinder(pose, radius, length);
  s.kind = ShapeKind::kCapsule;
  return s;
}

Solid Solid::placed(const CollisionShape& shape,
                    const Eigen::Isometry3d& body_pose) {
  Solid s;
  s.kind = shape.kind;
  s.pose = body_pose * shape.origin;
  s.radius = shape.radius;
  s.length = shape.length;
  s.size = shape.size;
  return s;
}

double Solid::bounding_radius() const {
  switch (kind) {
    case ShapeKind::kSphere:
      return radius;
    case ShapeKind::kBox:
      return 0.5 * size.norm();
    case ShapeKind::kCylinder:
      return std::hypot(radius, 0.5 * length);
    case ShapeKind::kCapsule:
      return radius + 0.5 * length;
  }
  return 0.0;
}

namespace {

// Any unit vector orthogonal to nothing in particular, for degenerate cases
// (a centre exactly on an axis or another centre).
const Eigen::Vector3d kFallbackDirection = Eigen::Vector3d::UnitX();

// Signed distance from the point p (local coordinates) to the surface of the
// solid, the closest surface point and the outward unit normal there.
struct LocalClosest {
  double distance;
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
};

LocalClosest closest_on_box(const Eigen::Vector3d& p,
                            const Eigen::Vector3d& half) {
  const Eigen::Vector3d q = p.cwiseAbs() - half;
  if ((q.array() > 0.0).any()) {
    const Eigen::Vector3d cp = p.cwiseMax(-half).cwiseMin(half);
    const Eigen::Vector3d diff = p - cp;
    const double d = diff.norm();
    return {d, cp, diff / d};
  }
  int axis = 0;
  q.maxCoeff(&axis);
  const double side = p[axis] >= 0.0 ? 1.0 : -1.0;
  Eigen::Vector3d cp = p;
  cp[axis] = side * half[axis];
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[axis] = side;
  return {q[axis], cp, n};
}

LocalClosest closest_on_cylinder(const Eigen::Vector3d& p, double radius,
                                 double half_length) {
  const double rho = std::hypot(p.x(), p.y());
  const Eigen::Vector3d radial =
      rho > 1e-12 ? Eigen::Vector3d(p.x() / rho, p.y() / rho, 0.0)
                  : kFallbackDirection;
  const double side = p.z() >= 0.0 ? 1.0 : -1.0;
  const double dr = rho - radius;
  const double dz = std::abs(p.z()) - half_length;
  const Eigen::Vector3d on_side =
      radius * radial + Eigen::Vector3d(0, 0, p.z());
  const Eigen::Vector3d on_cap(p.x(), p.y(), side * half_length);
  if (dr > 0.0 && dz > 0.0) {
    const Eigen::Vector3d rim =
        radius * radial + Eigen::Vector3d(0, 0, side * half_length);
    const Eigen::Vector3d diff = p - rim;
    const double d = diff.norm();
    return {d, rim, diff / d};
  }
  if (dr > dz) return {dr, on_side, radial};
  return {dz, on_cap, Eigen::Vector3d(0, 0, side)};
}

LocalClosest closest_on_capsule(const Eigen::Vector3d& p, double radius,
                                double half_length) {
  const Eigen::Vector3d axis_point(
      0, 0, std::clamp(p.z(), -half_length, half_length));
  const Eigen::Vector3d diff = p - axis_point;
  const double d = diff.norm();
  const Eigen::Vector3d n =
      d > 1e-12 ? Eigen::Vector3d(diff / d) : kFallbackDirection;
  return {d - radius, axis_point + radius * n, n};
}

DistanceResult flipped(DistanceResult r) {
  std::swap(r.point_a, r.point_b);
  r.normal = -r.normal;
  return r;
}

LocalClosest closest_on(const Solid& solid, const Eigen::Vector3d& p) {
  switch (solid.kind) {
    case ShapeKind::kBox:
      return closest_on_box(p, 0.5 * solid.size);
    case ShapeKind::kCylinder:
      return closest_on_cylinder(p, solid.radius, 0.5 * solid.length);
    case ShapeKind::kCapsule:
      return closest_on_capsule(p, solid.radius, 0.5 * solid.length);
    case ShapeKind::kSphere:
      break;
  }
  // A sphere is a capsule of zero length.
  return closest_on_capsule(p, solid.radius, 0.0);
}

// The world result of a sphere (centre `center`, world) against `other`
// from the closest point in the solid's frame.
DistanceResult to_world(const LocalClosest& local,
                        const Eigen::Vector3d& center, double radius,
                        const Solid& other) {
  DistanceResult r;
  r.normal = other.pose.linear() * local.normal;
  r.distance = local.distance - radius;
  r.point_b = other.pose * local.point;
  r.point_a = center - radius * r.normal;
  return r;
}

}  // namespace

DistanceResult sphere_distance(const Eigen::Vector3d& center, double radius,
                               const Solid& other) {
  return to_world(closest_on(other, other.pose.inverse() * center), center,
                  radius, other);
}

PreparedSolid::PreparedSolid(const Solid& solid)
    : solid_(solid),
      rotation_t_(solid.pose.linear().transpose()),
      center_(solid.pose.translation()),
      offset_(rotation_t_ * center_),
      half_(Eigen::Vector3d::Zero()),
      bounding_radius_(solid.bounding_radius()) {
  switch (solid.kind) {
    case ShapeKind::kBox:
      half_ = 0.5 * solid.size;
      break;
    case ShapeKind::kCylinder:
    case ShapeKind::kCapsule:
      half_ = Eigen::Vector3d(solid.radius, 0.5 * solid.length, 0.0);
      break;
    case ShapeKind::kSphere:
      half_ = Eigen::Vector3d(solid.radius, 0.0, 0.0);
      break;
  }
}

DistanceResult PreparedSolid::sphere_distance(const Eigen::Vector3d& center,
                                              double radius) const {
  return to_world(closest_on(solid_, to_local(center)), center, radius, solid_);
}

DistanceResult distance(const Solid& a, const Solid& b) {
  if (a.kind == ShapeKind::kSphere)
    return sphere_distance(a.center(), a.radius, b);
  if (b.kind == ShapeKind::kSphere)
    return flipped(sphere_distance(b.center(), b.radius, a));
  return fcl_distance(a, b);
}

bool in_contact(const Solid& a, const Solid& b, double margin) {
  const double reach = a.bounding_radius() + b.bounding_radius() + margin;
  if ((a.center() - b.center()).squaredNorm() > reach * reach) return false;
  return distance(a, b).distance < margin;
}

}  // namespace natmo
