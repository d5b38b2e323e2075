// The geometry of the IR's distance maps: scene objects as solids, the
// signed distance to them, the sphere cover of the robot's collision
// primitives, and the (robot sphere, scene object) pairs a distance map
// expands to. The compiler's lowering counts the pairs with these, the law
// and the reference evaluator (runtime/potentials.hpp) measure them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/geometry.hpp"

namespace natmo {

// A scene object of the IR as a solid for the distance functions; a
// scene's objects, in order.
Solid scene_solid(const ir::SceneObject& object);
std::vector<Solid> scene_solids(const std::vector<ir::SceneObject>& objects);

// ---- Geometry ----

// Signed distance from a point (base frame) to an object's surface: positive
// outside, negative inside; writes its gradient (unit outward normal). The
// gradient is continuous outside the object.
double object_distance(const ir::SceneObject& object,
                       const Eigen::Vector3d& point, Eigen::Vector3d* grad);

struct CoverSphere {
  Eigen::Vector3d center;  // in the body frame of the primitive
  double radius = 0.0;
};
// Spheres whose union contains the primitive (a sphere is itself; capsules,
// cylinders and boxes are covered by spheres spaced along their longest
// axis at most one radius apart).
std::vector<CoverSphere> sphere_cover(const CollisionShape& shape);

// ---- Distance pairs ----

// One (robot sphere, scene object) pair of a distance map.
struct DistancePair {
  int collision = 0;  // ArmModel::collisions index
  int sphere = 0;     // which sphere of that primitive's cover
  int body = -1;      // the primitive's body (-1: base)
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // in the body frame
  double radius = 0.0;
  int object = 0;  // Task::objects index
};

// The primitives a distance selection takes: those selected (every one for
// kAll, the list for kListed) that are on a moving link; a one-pair map's
// own. The objects a distance map takes, of a task with `objects` objects.
// Both throw std::invalid_argument naming an index outside the model or the
// objects (or a list entry given twice).
std::vector<int> selected_collisions(const ArmModel& model,
                                     const ir::TaskMap& map);
std::vector<int> selected_objects(const ir::TaskMap& map, int objects);

// The pairs of a distance map: the map itself for one pair; for a
// selection, per selected object, per selected primitive, per sphere of its
// cover. How many there are (TaskMap::pair_count of a lowered selection).
std::vector<DistancePair> distance_pairs(const ArmModel& model,
                                         const ir::TaskMap& map, int objects);
int distance_pair_count(const ArmModel& model, const ir::TaskMap& map,
                        int objects);

}  // namespace natmo
