// Sampling and projection of curves (curve.hpp).
#include "natmo/model/curve.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace natmo {
namespace {

// Barry and Goldman's pyramid for the Catmull-Rom segment P1 -> P2 with
// knots t0 < t1 < t2 < t3, at t in [t1, t2].
Eigen::Vector3d catmull_rom(const Eigen::Vector3d& p0,
                            const Eigen::Vector3d& p1,
                            const Eigen::Vector3d& p2,
                            const Eigen::Vector3d& p3, double t0, double t1,
                            double t2, double t3, double t) {
  const Eigen::Vector3d a1 =
      (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1;
  const Eigen::Vector3d a2 =
      (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2;
  const Eigen::Vector3d a3 =
      (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3;
  const Eigen::Vector3d b1 =
      (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2;
  const Eigen::Vector3d b2 =
      (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3;
  return (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2;
}

}  // namespace

Eigen::MatrixXd sample_curve(const Eigen::Ref<const Eigen::MatrixXd>& points,
                             double spacing) {
  const Eigen::Index n = points.rows();
  if (n < 2) return points;
  auto point = [&](Eigen::Index i) -> Eigen::Vector3d {
    if (i < 0)
      return 2.0 * points.row(0).transpose() - points.row(1).transpose();
    if (i >= n)
      return 2.0 * points.row(n - 1).transpose() -
             points.row(n - 2).transpose();
    return points.row(i).transpose();
  };
  std::vector<Eigen::Vector3d> out;
  out.push_back(point(0));
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    const Eigen::Vector3d p0 = point(i - 1), p1 = point(i), p2 = point(i + 1),
                          p3 = point(i + 2);
    const double t0 = 0.0;
    const double t1 = t0 + std::sqrt((p1 - p0).norm());
    const double t2 = t1 + std::sqrt((p2 - p1).norm());
    const double t3 = t2 + std::sqrt((p3 - p2).norm());
    const double chord = (p2 - p1).norm();
    const int count = std::clamp(
        static_cast<int>(std::ceil(1.5 * chord / spacing)), 16, 2000);
    for (int k = 1; k < count; ++k) {
      const double t = t1 + (t2 - t1) * k / count;
      out.push_back(catmull_rom(p0, p1, p2, p3, t0, t1, t2, t3, t));
    }
    out.push_back(p2);
  }
  Eigen::MatrixXd samples(static_cast<Eigen::Index>(out.size()), 3);
  for (size_t k = 0; k < out.size(); ++k) {
    samples.row(static_cast<Eigen::Index>(k)) = out[k].transpose();
  }
  return samples;
}

Eigen::VectorXd curve_arc_lengths(
    const Eigen::Ref<const Eigen::MatrixXd>& samples) {
  Eigen::VectorXd arc = Eigen::VectorXd::Zero(samples.rows());
  for (Eigen::Index k = 1; k < samples.rows(); ++k) {
    arc[k] = arc[k - 1] + (samples.row(k) - samples.row(k - 1)).norm();
  }
  return arc;
}

double curve_min_radius(const Eigen::Ref<const Eigen::MatrixXd>& samples) {
  double radius = kStraightRadius;
  for (Eigen::Index k = 1; k + 1 < samples.rows(); ++k) {
    const Eigen::Vector3d a = samples.row(k - 1).transpose();
    const Eigen::Vector3d b = samples.row(k).transpose();
    const Eigen::Vector3d c = samples.row(k + 1).transpose();
    const double twice_area = (b - a).cross(c - a).norm();
    const double product = (b - a).norm() * (c - b).norm() * (c - a).norm();
    if (twice_area <= 1e-15 * product) continue;
    radius = std::min(radius, product / (2.0 * twice_area));
  }
  return radius;
}

CurveProjection project_on_curve(
    const Eigen::Ref<const Eigen::MatrixXd>& samples,
    const Eigen::Ref<const Eigen::VectorXd>& arc, const Eigen::Vector3d& p) {
  CurveProjection best;
  double best_sq = std::numeric_limits<double>::infinity();
  const Eigen::Index m = samples.rows();
  if (m == 1) {
    best.closest = samples.row(0).transpose();
    best.distance = (p - best.closest).norm();
    return best;
  }
  for (Eigen::Index k = 0; k + 1 < m; ++k) {
    const Eigen::Vector3d a = samples.row(k).transpose();
    const Eigen::Vector3d e = samples.row(k + 1).transpose() - a;
    const double length_sq = e.squaredNorm();
    if (!(length_sq > 0.0)) continue;
    const double u = (p - a).dot(e) / length_sq;
    const double clamped = std::clamp(u, 0.0, 1.0);
    const Eigen::Vector3d c = a + clamped * e;
    const double sq = (p - c).squaredNorm();
    if (sq < best_sq) {
      best_sq = sq;
      const double length = std::sqrt(length_sq);
      best.closest = c;
      best.s = arc[k] + clamped * length;
      best.segment = static_cast<int>(k);
      best.ds_dp = u > 0.0 && u < 1.0 ? Eigen::Vector3d(e / length)
                                      : Eigen::Vector3d::Zero();
    }
  }
  best.distance = std::sqrt(best_sq);
  return best;
}

}  // namespace natmo
