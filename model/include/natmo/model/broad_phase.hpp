// The obstacle broad phase: which (robot element, scene object) pairs can be
// closer than a margin at a configuration, by bounding balls, before the
// exact distance. One mechanism for the law's obstacle terms (elements are
// the spheres of distance pairs, margins their influence distances), the
// simulator's penetration watch and the planner's collision checker
// (elements are collision primitives), the compiler's start-collision test
// and the expectations' start draws.
//
//   BroadPhase phase(objects);                    // once per model + scene
//   phase.add_cluster(body, -1, elements);        // the elements of one body
//   phase.for_each_candidate(data.body_pose,      // per configuration
//       [&](int cluster, const BroadPhase::Element& e, int object,
//           const Eigen::Isometry3d& body_pose) { ... exact distance ... });
//
// Elements are grouped into clusters on one body (or the base, -1), each
// with a ball in the body frame that holds all of them. Per cluster and
// object (every object, or the cluster's own), three tests, cheapest first,
// each dropping the pair only when its lower bound on the distance is at
// least the margin: the cluster's ball against the object's bounding ball;
// the ball against the object itself (PreparedSolid::outside_distance of its
// centre, in the object's frame); then each element's ball against the
// object. The visitor sees the rest, in cluster, object, element order.
//
// A ball's distance to an object bounds the distance of everything inside
// it from below, so a visitor that keeps a pair only when its exact distance
// is below the element's margin finds the same pairs as without culling.
// (For a negative margin that holds for the bounding-ball test, not for the
// outside distance, which is 0 inside the object: clusters use
// max(0, margin), and an element may be given a negative margin only where
// the caller accepts that, as the checker's robot spheres do.)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <type_traits>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/geometry.hpp"

namespace natmo {

class BroadPhase {
 public:
  // One robot element: a ball in its body's frame holding it.
  struct Element {
    int id = -1;  // the caller's index (a collision primitive, a pair)
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double radius = 0.0;
    double margin = 0.0;  // pairs at least this far apart are dropped
  };
  struct Cluster {
    int body = -1;    // -1: the base (world frame)
    int object = -1;  // the one object it is tested against; -1: every one
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  // body frame
    double radius = 0.0;     // a ball about center holding every element
    double margin = 0.0;     // max(0, the elements' margins)
    int begin = 0, end = 0;  // range in elements()
    // The previous cluster is on the same body about the same centre (the
    // law's clusters of one body, one per object): its placement is reused.
    bool same_center_as_previous = false;
  };

  explicit BroadPhase(const std::vector<Solid>& objects);

  // Adds the elements of one body as a cluster about `center` (body frame);
  // returns its index. Without a centre, the mean of the elements' centres.
  // Throws std::invalid_argument for an empty list or an object index
  // outside the scene.
  int add_cluster(int body, int object, std::span<const Element> elements);
  int add_cluster(int body, int object, std::span<const Element> elements,
                  const Eigen::Vector3d& center);
  // Changes an element's margin (index into elements()); its cluster's
  // margin follows.
  void set_margin(int element, double margin);

  // Moves object `object` (index into objects()) to `pose`; the tests
  // against it follow. Throws std::invalid_argument for an index outside
  // the scene. Allocates nothing.
  void set_object_pose(int object, const Eigen::Isometry3d& pose);

  const std::vector<Cluster>& clusters() const { return clusters_; }
  const std::vector<Element>& elements() const { return elements_; }
  const std::vector<PreparedSolid>& objects() const { return objects_; }

  // Calls visit(cluster index, element, object index, body pose) for every
  // pair the tests above keep, at the body poses of a configuration
  // (ArmData::body_pose). A visitor that returns bool ends the walk by
  // returning false. Allocates nothing.
  template <class Visit>
  void for_each_candidate(const std::vector<Eigen::Isometry3d>& body_pose,
                          Visit&& visit) const;

 private:
  // The walk's first test, one per (cluster, object) in walk order, kept
  // apart from the clusters so that the common case (the cluster's ball
  // far from the object's) reads one record and no object: the object's
  // centre and the squared reach are copied here when the cluster is added.
  struct BallTest {
    Eigen::Vector3d object_center = Eigen::Vector3d::Zero();  // world
    // (cluster radius + margin + object bounding radius)^2
    double reach_squared = 0.0;
    int cluster = 0, object = 0;
    // The cluster's centre is placed anew here (the first test of a
    // cluster unless it shares the previous one's body and centre); the
    // tests after it on the same centre reuse the placement.
    bool place_center = false;
  };
  void update_reach(BallTest& test) const;

  std::vector<PreparedSolid> objects_;
  std::vector<Cluster> clusters_;
  std::vector<Element> elements_;
  std::vector<BallTest> tests_;
  Eigen::Isometry3d base_pose_ = Eigen::Isometry3d::Identity();
};

// How the collision primitives of a model are clustered: per body, or per
// URDF link of a body (a body may carry several merged links, e.g. a wrist
// with the hand and fingers: finer clusters cull more).
enum class PrimitiveClusters { kPerBody, kPerLink };

// The broad phase of a model's collision primitives on moving bodies (the
// fixed base cannot move into anything) against `objects`, element id the
// ArmModel::collisions index, clusters in order of first appearance. Each
// element's ball is the primitive's bounding sphere; its margin is `margin`
// for spheres and max(0, margin) for the other shapes.
BroadPhase primitive_broad_phase(const ArmModel& model,
                                 const std::vector<Solid>& objects,
                                 PrimitiveClusters clusters, double margin);

// The deepest overlap of a moving collision primitive with an object at
// the poses of `data` (set by forward kinematics), by the exact signed
// distance (natmo::distance), from a broad phase of primitive_broad_phase
// with margin 0. depth 0 and indices -1 when nothing overlaps. Of equal
// depths, the lowest (collision, object).
struct Penetration {
  int collision = -1;
  int object = -1;
  double depth = 0.0;  // > 0 when found [m]
};
Penetration deepest_penetration(const ArmModel& model, const BroadPhase& phase,
                                const ArmData& data);
// The same from the model, the scene and a configuration (builds the broad
// phase and the kinematics: for one-off checks).
Penetration deepest_penetration(const ArmModel& model,
                                const std::vector<Solid>& objects,
                                const Eigen::VectorXd& q);

template <class Visit>
void BroadPhase::for_each_candidate(
    const std::vector<Eigen::Isometry3d>& body_pose, Visit&& visit) const {
  // Raw pointers: the visitor may write anywhere, and through the vectors
  // the compiler would reload their data after every call.
  const BallTest* const tests = tests_.data();
  const BallTest* const tests_end = tests + tests_.size();
  const Cluster* const clusters = clusters_.data();
  const Element* const elements = elements_.data();
  const PreparedSolid* const objects = objects_.data();
  const Eigen::Isometry3d* const poses = body_pose.data();
  const Eigen::Isometry3d* pose = &base_pose_;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const BallTest* test = tests; test != tests_end; ++test) {
    if (test->place_center) {
      const Cluster& cluster = clusters[test->cluster];
      pose = cluster.body < 0 ? &base_pose_ : poses + cluster.body;
      center = *pose * cluster.center;
    }
    // The cluster's ball against the object's bounding ball: most pairs of
    // a configuration stop here.
    if ((center - test->object_center).squaredNorm() >= test->reach_squared)
      continue;
    const int c = test->cluster;
    const int k = test->object;
    const Cluster& cluster = clusters[c];
    const PreparedSolid& object = objects[k];
    if (object.outside_distance(object.to_local(center)) - cluster.radius >=
        cluster.margin) {
      continue;
    }
    // The body frame in the object's frame: one affine map per element.
    const Eigen::Matrix3d rotation =
        object.rotation_to_local() * pose->linear();
    const Eigen::Vector3d offset = object.to_local(pose->translation());
    const Element* const last = elements + cluster.end;
    for (const Element* element = elements + cluster.begin; element != last;
         ++element) {
      const Eigen::Vector3d local = rotation * element->center + offset;
      if (object.outside_distance(local) - element->radius >= element->margin)
        continue;
      if constexpr (std::is_same_v<decltype(visit(c, *element, k, *pose)),
                                   bool>) {
        if (!visit(c, *element, k, *pose)) return;
      } else {
        visit(c, *element, k, *pose);
      }
    }
  }
}

}  // namespace natmo
