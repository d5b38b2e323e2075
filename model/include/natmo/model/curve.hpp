// Curves in space for `follow ... along [...]`: a centripetal Catmull-Rom
// spline through the user's points, sampled densely into a polyline, and the
// closest point of such a polyline to a point. The compiler samples (lower
// pass `terms`), the runtime projects (the curve potential, potentials.hpp),
// the analysis does both.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace natmo {

// The curve through the rows of `points` (n x 3, n >= 2, consecutive points
// distinct): a centripetal Catmull-Rom spline (knot spacing |P_i+1 - P_i|^0.5,
// so no cusps or self-intersections within a segment), with the end tangents
// of mirrored end points (a 2-point curve is its straight segment). Sampled
// at least 16 times per segment and at most every `spacing` m; the rows of
// the result are the samples, the user's points among them.
Eigen::MatrixXd sample_curve(const Eigen::Ref<const Eigen::MatrixXd>& points,
                             double spacing = 0.004);

// The arc length of each sample from the first (m entries, first 0).
Eigen::VectorXd curve_arc_lengths(
    const Eigen::Ref<const Eigen::MatrixXd>& samples);

// The smallest radius of curvature of the sampled curve: the smallest
// circumradius of three consecutive samples (kStraightRadius when straight).
inline constexpr double kStraightRadius = 1e9;
double curve_min_radius(const Eigen::Ref<const Eigen::MatrixXd>& samples);

// The closest point of the polyline to p (the first of equals).
struct CurveProjection {
  Eigen::Vector3d closest = Eigen::Vector3d::Zero();
  double s = 0.0;         // its arc length
  double distance = 0.0;  // |p - closest|
  // The gradient of s(p): the segment's unit direction where p projects
  // into a segment's inside, zero where the closest point is a sample (a
  // corner of the polyline, or an end).
  Eigen::Vector3d ds_dp = Eigen::Vector3d::Zero();
  int segment = 0;  // samples [segment, segment + 1]
};
CurveProjection project_on_curve(
    const Eigen::Ref<const Eigen::MatrixXd>& samples,
    const Eigen::Ref<const Eigen::VectorXd>& arc, const Eigen::Vector3d& p);

}  // namespace natmo
