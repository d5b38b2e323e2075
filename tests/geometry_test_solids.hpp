// Seeded random poses and solids (one of each shape kind) for the geometry
// and culling tests.
#pragma once

#include <Eigen/Geometry>
#include <random>
#include <vector>

#include "natmo/model/geometry.hpp"

namespace geometry_test {

inline Eigen::Isometry3d random_pose(std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng))
                   .normalized()
                   .toRotationMatrix();
  T.translation() = spread * Eigen::Vector3d(u(rng), u(rng), u(rng));
  return T;
}

inline std::vector<natmo::Solid> random_solids(std::mt19937& rng) {
  std::uniform_real_distribution<double> size(0.05, 0.4);
  return {
      natmo::Solid::sphere(random_pose(rng, 0.5).translation(), size(rng)),
      natmo::Solid::box(random_pose(rng, 0.5),
                        Eigen::Vector3d(size(rng), size(rng), size(rng))),
      natmo::Solid::cylinder(random_pose(rng, 0.5), size(rng), 2 * size(rng)),
      natmo::Solid::capsule(random_pose(rng, 0.5), size(rng), 2 * size(rng))};
}

}  // namespace geometry_test
