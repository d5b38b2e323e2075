// The one translation unit that includes FCL: distances between solids that
// have no closed form here (box, cylinder and capsule pairs).
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <memory>

#include "natmo/model/geometry.hpp"

namespace natmo {
namespace {

std::shared_ptr<fcl::CollisionGeometryd> to_fcl_geometry(const Solid& s) {
  switch (s.kind) {
    case ShapeKind::kSphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case ShapeKind::kBox:
      return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case ShapeKind::kCylinder:
      return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
    case ShapeKind::kCapsule:
      return std::make_shared<fcl::Capsuled>(s.radius, s.length);
  }
  return nullptr;
}

fcl::Transform3d to_fcl_transform(const Eigen::Isometry3d& pose) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = pose.linear();
  t.translation() = pose.translation();
  return t;
}

}  // namespace

DistanceResult fcl_distance(const Solid& a, const Solid& b) {
  const fcl::CollisionObjectd object_a(to_fcl_geometry(a),
                                       to_fcl_transform(a.pose));
  const fcl::CollisionObjectd object_b(to_fcl_geometry(b),
                                       to_fcl_transform(b.pose));
  DistanceResult out;

  fcl::DistanceRequestd request(/*enable_nearest_points=*/true);
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::DistanceResultd result;
  fcl::distance(&object_a, &object_b, request, result);
  if (result.min_distance > 0.0) {
    out.distance = result.min_distance;
    out.point_a = result.nearest_points[0];
    out.point_b = result.nearest_points[1];
    const Eigen::Vector3d gap = out.point_a - out.point_b;
    if (gap.norm() > 0.0) out.normal = gap.normalized();
    return out;
  }

  // Overlapping: the penetration depth and normal from a contact query.
  fcl::CollisionRequestd collision_request(/*num_max_contacts=*/1,
                                           /*enable_contact=*/true);
  collision_request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::CollisionResultd collision_result;
  fcl::collide(&object_a, &object_b, collision_request, collision_result);
  if (collision_result.numContacts() == 0) {
    out.distance = 0.0;
    out.point_a = out.point_b = 0.5 * (a.center() + b.center());
    const Eigen::Vector3d between = a.center() - b.center();
    if (between.norm() > 0.0) out.normal = between.normalized();
    return out;
  }
  const fcl::Contactd& contact = collision_result.getContact(0);
  out.distance = -contact.penetration_depth;
  out.normal = -contact.normal;  // FCL's normal points from a to b
  out.point_a = contact.pos - 0.5 * contact.penetration_depth * out.normal;
  out.point_b = contact.pos + 0.5 * contact.penetration_depth * out.normal;
  return out;
}

}  // namespace natmo
