// The culling of obstacle pairs: the cheap distance of a point to a prepared
// solid (PreparedSolid::outside_distance) is max(0, the exact signed
// distance), so it never overestimates; the prepared solid's sphere distance
// is the plain closed form; and the law measures exactly the pairs within
// their influence distance, with the same torque as without culling.
#include <catch2/catch.hpp>
#include <random>

#include "geometry_test_solids.hpp"
#include "natmo/model/broad_phase.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/potentials.hpp"
#include "sim_test_tasks.hpp"

using natmo::PreparedSolid;
using natmo::Solid;

using geometry_test::random_pose;
using geometry_test::random_solids;

TEST_CASE(
    "the cull distance of a point is the exact distance clamped at zero, for every shape") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inside[4] = {0, 0, 0, 0}, outside[4] = {0, 0, 0, 0};
  for (int trial = 0; trial < 500; ++trial) {
    const std::vector<Solid> solids = random_solids(rng);
    for (size_t k = 0; k < solids.size(); ++k) {
      const Solid& solid = solids[k];
      const PreparedSolid prepared(solid);
      // Points around the solid: about half inside its bounding sphere.
      const Eigen::Vector3d point =
          solid.center() + 1.2 * solid.bounding_radius() *
                               Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double exact = natmo::sphere_distance(point, 0.0, solid).distance;
      const double cull = prepared.outside_distance(prepared.to_local(point));
      INFO("shape " << k << " trial " << trial << " exact " << exact << " cull "
                    << cull);
      CHECK(cull >= 0.0);
      CHECK(cull <= std::max(exact, 0.0) + 1e-12);  // never above the exact
      CHECK(cull == Approx(std::max(exact, 0.0)).margin(1e-12));
      ++(exact < 0.0 ? inside : outside)[k];
    }
  }
  for (int k = 0; k < 4; ++k) {
    INFO("shape " << k);
    CHECK(inside[k] > 20);
    CHECK(outside[k] > 20);
  }
}

TEST_CASE("a prepared solid's sphere distance is the plain closed form") {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> radius(0.0, 0.1);
  for (int trial = 0; trial < 200; ++trial) {
    for (const Solid& solid : random_solids(rng)) {
      const PreparedSolid prepared(solid);
      const Eigen::Vector3d center = random_pose(rng, 1.0).translation();
      const double r = radius(rng);
      const natmo::DistanceResult a = natmo::sphere_distance(center, r, solid);
      const natmo::DistanceResult b = prepared.sphere_distance(center, r);
      CHECK(b.distance == Approx(a.distance).margin(1e-12));
      CHECK((b.normal - a.normal).norm() < 1e-12);
      CHECK((b.point_a - a.point_a).norm() < 1e-12);
      CHECK((b.point_b - a.point_b).norm() < 1e-12);
    }
  }
}

namespace {

natmo::ir::SceneObject scene_object(natmo::ir::ObjectShape shape,
                                    const Eigen::Vector3d& at,
                                    const Eigen::Matrix3d& rotation) {
  return sim_test::solid(shape, sim_test::at(at, rotation), 0.06, 0.4,
                         Eigen::Vector3d(0.4, 0.15, 0.08));
}

// One obstacle term, as `avoid scene` lowers: every collision sphere of a
// moving link of `model` against a few tilted objects of each kind around
// the arm; plus a joint goal.
natmo::ir::Task obstacle_task(const natmo::ArmModel& model, double rho0) {
  using namespace natmo::ir;
  const int n = model.dof();
  Task task;
  task.name = "cull";
  task.start = Eigen::VectorXd::Zero(n);
  task.damping = Eigen::MatrixXd::Identity(n, n);
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, -2, 1).normalized())
          .toRotationMatrix();
  task.objects = {
      scene_object(ObjectShape::kSphere, {0.35, 0.2, 0.5}, tilt),
      scene_object(ObjectShape::kBox, {0.3, -0.25, 0.45}, tilt),
      scene_object(ObjectShape::kCylinder, {-0.25, 0.3, 0.4}, tilt),
      scene_object(ObjectShape::kBox, {0.0, 0.0, 1.1},
                   Eigen::Matrix3d::Identity()),
  };
  Term goal;
  goal.name = "goal";
  goal.map.kind = MapKind::kJoints;
  for (int i = 0; i < n; ++i) goal.map.joints.push_back(i);
  goal.potential.kind = PotentialKind::kQuadratic;
  goal.potential.target = Eigen::VectorXd::Zero(n);
  goal.potential.stiffness = Eigen::MatrixXd::Identity(n, n);
  task.terms.push_back(goal);
  Term avoid;
  avoid.name = "avoid_scene";
  avoid.map.kind = MapKind::kDistance;
  avoid.map.collision = kAll;
  avoid.map.object = kAll;
  avoid.map.pair_count = distance_pair_count(
      model, avoid.map, static_cast<int>(task.objects.size()));
  avoid.potential.kind = PotentialKind::kFiras;
  avoid.potential.eta = 0.01;
  avoid.potential.rho0 = rho0;
  task.terms.push_back(avoid);
  return task;
}

// Uniform in the joint limits, clipped to [-2.5, 2.5].
Eigen::VectorXd random_q(const natmo::ArmModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const double lo = std::max(model.joints[i].lower, -2.5);
    const double hi = std::min(model.joints[i].upper, 2.5);
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

}  // namespace

TEST_CASE(
    "the law measures exactly the pairs within influence, with the brute-force gradient") {
  const std::string robot =
      GENERATE(as<std::string>{}, "panda", "iiwa14", "ur5e");
  const natmo::ArmModel model = natmo::builtin_robot(robot);
  const double rho0 = 0.12;
  const natmo::ir::Task task = obstacle_task(model, rho0);
  natmo::Law law(model, task);
  natmo::ArmData data(model);
  std::vector<Solid> solids;
  for (const auto& object : task.objects)
    solids.push_back(natmo::scene_solid(object));
  std::mt19937 rng(5);
  long measured_total = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    law.evaluate(q);
    natmo::forward_kinematics(model, data, q);
    // Brute force: every pair's exact distance and FIRAS gradient, pulled
    // back through the point Jacobian; the pairs taken from the model here,
    // not from the runtime's expansion.
    int within = 0, near_border = 0, pairs = 0;
    double value = 0.0;
    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(model.dof());
    Eigen::MatrixXd jacobian(3, model.dof());
    const natmo::ir::Term& avoid = task.terms[1];
    for (const natmo::CollisionShape& shape : model.collisions) {
      if (shape.body < 0) continue;  // fixed to the base: not selected
      for (const auto& sphere : natmo::sphere_cover(shape)) {
        const Eigen::Vector3d c = data.body_pose[shape.body] * sphere.center;
        for (const Solid& solid : solids) {
          ++pairs;
          const natmo::DistanceResult r =
              natmo::sphere_distance(c, sphere.radius, solid);
          if (r.distance < rho0) ++within;
          if (std::abs(r.distance - rho0) < 1e-9) ++near_border;
          double d = 0.0;
          value +=
              natmo::firas_potential(r.distance, avoid.potential.eta, rho0, &d);
          if (d == 0.0) continue;
          natmo::point_jacobian(model, data, shape.body, sphere.center,
                                jacobian);
          gradient += jacobian.transpose() * (d * r.normal);
        }
      }
    }
    REQUIRE(pairs == avoid.map.pair_count);
    INFO(robot << " trial " << trial);
    CHECK(law.measured_pairs() >= within);
    CHECK(law.measured_pairs() <= within + near_border);
    Eigen::VectorXd goal_gradient = q;  // the joint goal: K = I, target 0
    CHECK((law.gradient() - goal_gradient - gradient).norm() <=
          1e-9 * (1.0 + gradient.norm()));
    // The one term's value is the sum over its pairs.
    CHECK(law.term_values()[1] == Approx(value).epsilon(1e-12).margin(1e-15));
    measured_total += law.measured_pairs();
  }
  CHECK(measured_total > 0);  // the scene does reach the arm
}

TEST_CASE(
    "the broad phase keeps every primitive pair closer than its margin, and the deepest penetration is the brute-force one") {
  const std::string robot =
      GENERATE(as<std::string>{}, "panda", "iiwa14", "ur5e");
  const auto clusters = GENERATE(natmo::PrimitiveClusters::kPerBody,
                                 natmo::PrimitiveClusters::kPerLink);
  const double margin = GENERATE(0.0, 0.05, -0.01);
  const natmo::ArmModel model = natmo::builtin_robot(robot);
  const natmo::ir::Task task = obstacle_task(model, 0.1);
  std::vector<Solid> solids;
  for (const auto& object : task.objects)
    solids.push_back(natmo::scene_solid(object));
  const natmo::BroadPhase phase =
      natmo::primitive_broad_phase(model, solids, clusters, margin);
  natmo::ArmData data(model);
  std::mt19937 rng(6);
  long kept_total = 0, close_total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    natmo::forward_kinematics(model, data, q);
    const int objects = static_cast<int>(solids.size());
    std::vector<char> kept(model.collisions.size() * solids.size(), 0);
    phase.for_each_candidate(
        data.body_pose, [&](int cluster, const natmo::BroadPhase::Element& e,
                            int object, const Eigen::Isometry3d& pose) {
          const int body = model.collisions[e.id].body;
          CHECK(phase.clusters()[cluster].body == body);
          CHECK((pose.matrix() - data.body_pose[body].matrix()).norm() == 0.0);
          kept[static_cast<size_t>(e.id) * objects + object] = 1;
          ++kept_total;
        });
    // Brute force: every moving primitive against every object.
    natmo::Penetration deepest;
    for (int c = 0; c < static_cast<int>(model.collisions.size()); ++c) {
      const natmo::CollisionShape& shape = model.collisions[c];
      if (shape.body < 0) continue;
      const Solid placed = Solid::placed(shape, data.body_pose[shape.body]);
      const double pair_margin = shape.kind == natmo::ShapeKind::kSphere
                                     ? margin
                                     : std::max(margin, 0.0);
      for (int k = 0; k < objects; ++k) {
        const double d = natmo::distance(placed, solids[k]).distance;
        if (-d > deepest.depth) deepest = {c, k, -d};
        if (!(d < pair_margin)) continue;
        ++close_total;
        INFO(robot << " trial " << trial << " primitive " << c << " object "
                   << k << " distance " << d << " margin " << pair_margin);
        CHECK(kept[static_cast<size_t>(c) * objects + k] == 1);
      }
    }
    if (margin == 0.0 && clusters == natmo::PrimitiveClusters::kPerBody) {
      const natmo::Penetration found =
          natmo::deepest_penetration(model, phase, data);
      CHECK(found.collision == deepest.collision);
      CHECK(found.object == deepest.object);
      CHECK(found.depth == deepest.depth);
      const natmo::Penetration again =
          natmo::deepest_penetration(model, solids, q);
      CHECK(again.collision == deepest.collision);
      CHECK(again.depth == deepest.depth);
    }
  }
  CHECK(close_total > 0);            // the scene does reach the arm
  CHECK(kept_total < 60L * 59 * 4);  // and most pairs are culled
}

TEST_CASE(
    "the broad phase keeps every sphere within its own margin, per cluster object, and follows margin changes") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Solid> solids = random_solids(rng);
  natmo::BroadPhase phase(solids);
  // Two bodies of random spheres; body 0 against every object, body 1 in
  // one cluster per object.
  std::vector<natmo::BroadPhase::Element> elements;
  int id = 0;
  auto random_elements = [&](int count) {
    elements.clear();
    for (int i = 0; i < count; ++i) {
      elements.push_back({id++, 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng)),
                          0.02 + 0.05 * (u(rng) + 1.0), 0.1 * (u(rng) + 1.0)});
    }
    return std::span<const natmo::BroadPhase::Element>(elements);
  };
  phase.add_cluster(0, -1, random_elements(8));
  for (int k = 0; k < static_cast<int>(solids.size()); ++k)
    phase.add_cluster(1, k, random_elements(5), Eigen::Vector3d::Zero());
  // Narrow a few margins, to zero for one.
  phase.set_margin(3, 0.0);
  phase.set_margin(10, 0.01);
  for (const auto& cluster : phase.clusters()) {
    double largest = 0.0;
    for (int e = cluster.begin; e < cluster.end; ++e)
      largest = std::max(largest, phase.elements()[e].margin);
    CHECK(cluster.margin == largest);
  }
  long close_total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::vector<Eigen::Isometry3d> poses = {random_pose(rng, 0.8),
                                                  random_pose(rng, 0.8)};
    std::vector<std::pair<int, int>> kept;
    phase.for_each_candidate(
        poses,
        [&](int, const natmo::BroadPhase::Element& e, int object,
            const Eigen::Isometry3d&) { kept.emplace_back(e.id, object); });
    for (const auto& cluster : phase.clusters()) {
      for (int e = cluster.begin; e < cluster.end; ++e) {
        const natmo::BroadPhase::Element& element = phase.elements()[e];
        for (int k = 0; k < static_cast<int>(solids.size()); ++k) {
          if (cluster.object >= 0 && cluster.object != k) continue;
          const double d =
              natmo::sphere_distance(poses[cluster.body] * element.center,
                                     element.radius, solids[k])
                  .distance;
          if (!(d < element.margin)) continue;
          ++close_total;
          CHECK(std::find(kept.begin(), kept.end(), std::pair(element.id, k)) !=
                kept.end());
        }
      }
    }
  }
  CHECK(close_total > 20);
}
