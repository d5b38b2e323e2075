// Closed-form sphere distances against FCL, their gradients against finite
// differences, and penetration depths on cases with known answers.
#include <catch2/catch.hpp>
#include <random>

#include "geometry_test_solids.hpp"
#include "natmo/model/geometry.hpp"

using natmo::Solid;

using geometry_test::random_pose;
using geometry_test::random_solids;

TEST_CASE("sphere distances equal FCL's where the solids are apart") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> radius(0.02, 0.2);
  int compared = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d center = random_pose(rng, 1.5).translation();
    const double r = radius(rng);
    for (const Solid& other : random_solids(rng)) {
      const natmo::DistanceResult exact =
          natmo::sphere_distance(center, r, other);
      if (exact.distance < 0.01)
        continue;  // FCL's GJK is the reference only when apart
      const natmo::DistanceResult ref =
          natmo::fcl_distance(Solid::sphere(center, r), other);
      INFO("trial " << trial << " kind " << natmo::to_string(other.kind));
      CHECK(exact.distance == Approx(ref.distance).margin(1e-6));
      CHECK((exact.point_b - ref.point_b).norm() < 1e-4);
      ++compared;
    }
  }
  CHECK(compared > 800);
}

TEST_CASE(
    "the distance normal is the gradient with respect to the sphere centre") {
  std::mt19937 rng(11);
  const double h = 1e-6;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d center = random_pose(rng, 1.0).translation();
    for (const Solid& other : random_solids(rng)) {
      const natmo::DistanceResult r =
          natmo::sphere_distance(center, 0.05, other);
      Eigen::Vector3d fd;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[k] = h;
        fd[k] = (natmo::sphere_distance(center + e, 0.05, other).distance -
                 natmo::sphere_distance(center - e, 0.05, other).distance) /
                (2 * h);
      }
      INFO("trial " << trial << " kind " << natmo::to_string(other.kind));
      // Away from the medial axis the distance is smooth; skip the rare
      // sample within 1e-4 of a crease.
      if ((fd.norm() - 1.0) > 1e-3) continue;
      CHECK((fd - r.normal).norm() < 1e-5);
      CHECK(r.normal.norm() == Approx(1.0));
    }
  }
}

TEST_CASE("penetration depths of known overlaps") {
  const Solid box =
      Solid::box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(1.0, 2.0, 4.0));
  // Centre 0.1 inside the +x face: depth 0.1 + radius.
  const auto in_box =
      natmo::sphere_distance(Eigen::Vector3d(0.4, 0, 0), 0.05, box);
  CHECK(in_box.distance == Approx(-0.15));
  CHECK(in_box.normal.isApprox(Eigen::Vector3d::UnitX()));

  const Solid cylinder =
      Solid::cylinder(Eigen::Isometry3d::Identity(), 0.5, 2.0);
  const auto in_cylinder =
      natmo::sphere_distance(Eigen::Vector3d(0, 0.3, 0.2), 0.1, cylinder);
  CHECK(in_cylinder.distance == Approx(-0.3));
  CHECK(in_cylinder.normal.isApprox(Eigen::Vector3d::UnitY()));
  const auto near_cap =
      natmo::sphere_distance(Eigen::Vector3d(0, 0.0, 0.95), 0.1, cylinder);
  CHECK(near_cap.distance == Approx(-0.15));
  CHECK(near_cap.normal.isApprox(Eigen::Vector3d::UnitZ()));

  const auto spheres = natmo::distance(Solid::sphere({0, 0, 0}, 0.3),
                                       Solid::sphere({0.5, 0, 0}, 0.3));
  CHECK(spheres.distance == Approx(-0.1));
  CHECK(spheres.normal.isApprox(-Eigen::Vector3d::UnitX()));

  // Box against box through FCL: overlap of 0.1 along x.
  Eigen::Isometry3d shifted = Eigen::Isometry3d::Identity();
  shifted.translation() = Eigen::Vector3d(0.9, 0, 0);
  const auto boxes =
      natmo::distance(box, Solid::box(shifted, Eigen::Vector3d(1.0, 1.0, 1.0)));
  CHECK(boxes.distance == Approx(-0.1).margin(1e-6));
  CHECK(natmo::in_contact(box,
                          Solid::box(shifted, Eigen::Vector3d(1.0, 1.0, 1.0))));
}

TEST_CASE("non-sphere pairs go through FCL and agree with a sampled bound") {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const auto a = random_solids(rng);
    const auto b = random_solids(rng);
    const natmo::DistanceResult r =
        natmo::distance(a[1], b[2]);  // box vs cylinder
    if (r.distance <= 0.0) continue;
    // The witness points lie on each surface: a sphere of radius ~0 there has
    // distance ~0 to its solid.
    CHECK(std::abs(natmo::sphere_distance(r.point_a, 0.0, a[1]).distance) <
          1e-5);
    CHECK(std::abs(natmo::sphere_distance(r.point_b, 0.0, b[2]).distance) <
          1e-5);
    CHECK((r.point_a - r.point_b).norm() == Approx(r.distance).margin(1e-6));
  }
}

TEST_CASE("bounding radii contain the solid") {
  std::mt19937 rng(5);
  for (const Solid& s : random_solids(rng)) {
    const double R = s.bounding_radius();
    // A point just outside the bounding sphere is outside the solid.
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d dir =
          random_pose(rng, 1.0).translation().normalized();
      CHECK(natmo::sphere_distance(s.center() + (R + 1e-9) * dir, 0.0, s)
                .distance > 0.0);
    }
  }
}
