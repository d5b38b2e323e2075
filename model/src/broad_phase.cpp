// The obstacle broad phase (see broad_phase.hpp).
#include "natmo/model/broad_phase.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "natmo/model/kinematics.hpp"

namespace natmo {

BroadPhase::BroadPhase(const std::vector<Solid>& objects) {
  objects_.reserve(objects.size());
  for (const Solid& object : objects) objects_.emplace_back(object);
}

int BroadPhase::add_cluster(int body, int object,
                            std::span<const Element> elements) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Element& e : elements) mean += e.center;
  mean /= static_cast<double>(elements.size());
  return add_cluster(body, object, elements, mean);
}

int BroadPhase::add_cluster(int body, int object,
                            std::span<const Element> elements,
                            const Eigen::Vector3d& center) {
  if (elements.empty()) {
    throw std::invalid_argument("BroadPhase::add_cluster: no elements");
  }
  if (object < -1 || object >= static_cast<int>(objects_.size())) {
    throw std::invalid_argument(
        fmt::format("BroadPhase::add_cluster: object {}, but the scene has {}",
                    object, objects_.size()));
  }
  Cluster cluster;
  cluster.body = body;
  cluster.object = object;
  cluster.center = center;
  cluster.begin = static_cast<int>(elements_.size());
  for (const Element& e : elements) {
    cluster.radius =
        std::max(cluster.radius, (e.center - center).norm() + e.radius);
    cluster.margin = std::max(cluster.margin, e.margin);
    elements_.push_back(e);
  }
  cluster.end = static_cast<int>(elements_.size());
  cluster.same_center_as_previous = !clusters_.empty() &&
                                    clusters_.back().body == body &&
                                    clusters_.back().center == center;
  const int index = static_cast<int>(clusters_.size());
  clusters_.push_back(cluster);
  // Its tests, one per object: the previous cluster's placement is reused
  // only when that cluster was tested (it had a test just before these).
  const bool placed = cluster.same_center_as_previous && !tests_.empty() &&
                      tests_.back().cluster == index - 1;
  const int first = object < 0 ? 0 : object;
  const int last = object < 0 ? static_cast<int>(objects_.size()) : object + 1;
  for (int k = first; k < last; ++k) {
    BallTest test;
    test.object_center = objects_[k].center();
    test.cluster = index;
    test.object = k;
    test.place_center = k == first && !placed;
    update_reach(test);
    tests_.push_back(test);
  }
  return index;
}

void BroadPhase::update_reach(BallTest& test) const {
  const Cluster& cluster = clusters_[test.cluster];
  const double reach =
      cluster.radius + cluster.margin + objects_[test.object].bounding_radius();
  test.reach_squared = reach * reach;
}

void BroadPhase::set_margin(int element, double margin) {
  if (element < 0 || element >= static_cast<int>(elements_.size())) {
    throw std::invalid_argument(
        fmt::format("BroadPhase::set_margin: element {}, but there are {}",
                    element, elements_.size()));
  }
  elements_[element].margin = margin;
  for (Cluster& cluster : clusters_) {
    if (element < cluster.begin || element >= cluster.end) continue;
    cluster.margin = 0.0;
    for (int e = cluster.begin; e < cluster.end; ++e) {
      cluster.margin = std::max(cluster.margin, elements_[e].margin);
    }
  }
  for (BallTest& test : tests_) {
    const Cluster& cluster = clusters_[test.cluster];
    if (element >= cluster.begin && element < cluster.end) update_reach(test);
  }
}

void BroadPhase::set_object_pose(int object, const Eigen::Isometry3d& pose) {
  if (object < 0 || object >= static_cast<int>(objects_.size())) {
    throw std::invalid_argument(
        fmt::format("BroadPhase::set_object_pose: object {} of {}", object,
                    objects_.size()));
  }
  Solid moved = objects_[object].solid();
  moved.pose = pose;
  objects_[object] = PreparedSolid(moved);
  // The reach is the same: the object's bounding radius does not change.
  for (BallTest& test : tests_) {
    if (test.object == object) test.object_center = objects_[object].center();
  }
}

BroadPhase primitive_broad_phase(const ArmModel& model,
                                 const std::vector<Solid>& objects,
                                 PrimitiveClusters clusters, double margin) {
  // Cluster keys in order of first appearance: (body, first primitive).
  const int count = static_cast<int>(model.collisions.size());
  std::vector<int> first_of_cluster;
  std::vector<int> cluster_of(count, -1);
  for (int c = 0; c < count; ++c) {
    const CollisionShape& shape = model.collisions[c];
    if (shape.body < 0) continue;
    int g = 0;
    for (; g < static_cast<int>(first_of_cluster.size()); ++g) {
      const CollisionShape& first = model.collisions[first_of_cluster[g]];
      if (first.body == shape.body &&
          (clusters == PrimitiveClusters::kPerBody || first.link == shape.link))
        break;
    }
    if (g == static_cast<int>(first_of_cluster.size())) {
      first_of_cluster.push_back(c);
    }
    cluster_of[c] = g;
  }
  BroadPhase phase(objects);
  std::vector<BroadPhase::Element> elements;
  for (int g = 0; g < static_cast<int>(first_of_cluster.size()); ++g) {
    elements.clear();
    for (int c = 0; c < count; ++c) {
      if (cluster_of[c] != g) continue;
      const CollisionShape& shape = model.collisions[c];
      const double bound =
          Solid::placed(shape, Eigen::Isometry3d::Identity()).bounding_radius();
      const double element_margin =
          shape.kind == ShapeKind::kSphere ? margin : std::max(margin, 0.0);
      elements.push_back(
          {c, shape.origin.translation(), bound, element_margin});
    }
    phase.add_cluster(model.collisions[first_of_cluster[g]].body, -1, elements);
  }
  return phase;
}

Penetration deepest_penetration(const ArmModel& model, const BroadPhase& phase,
                                const ArmData& data) {
  Penetration deepest;
  phase.for_each_candidate(
      data.body_pose, [&](int, const BroadPhase::Element& element, int object,
                          const Eigen::Isometry3d& pose) {
        const Solid robot = Solid::placed(model.collisions[element.id], pose);
        const double depth =
            -distance(robot, phase.objects()[object].solid()).distance;
        const bool deeper = depth > deepest.depth ||
                            (depth == deepest.depth && depth > 0.0 &&
                             std::pair(element.id, object) <
                                 std::pair(deepest.collision, deepest.object));
        if (deeper) deepest = {element.id, object, depth};
      });
  return deepest;
}

Penetration deepest_penetration(const ArmModel& model,
                                const std::vector<Solid>& objects,
                                const Eigen::VectorXd& q) {
  if (objects.empty()) return {};
  ArmData data(model);
  forward_kinematics(model, data, q);
  return deepest_penetration(
      model,
      primitive_broad_phase(model, objects, PrimitiveClusters::kPerBody, 0.0),
      data);
}

}  // namespace natmo
