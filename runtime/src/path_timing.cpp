// Timing a joint-space path under velocity and acceleration limits (see
// path_timing.hpp): the rounded-corner geometry, the phase-plane passes on a
// grid of arc length, and sampling.
#include "natmo/runtime/path_timing.hpp"

#include "natmo/model/motion_limits.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace natmo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Below these a turn is straight, above pi minus them it turns back.
constexpr double kStraightAngle = 1e-6;
constexpr double kReversalAngle = 1e-3;
// |q'_j| below this puts no bound on the joint's share of sddot.
constexpr double kTangentFloor = 1e-12;

bool positive_finite(const Eigen::VectorXd& v) {
  return v.size() > 0 && v.allFinite() && (v.array() > 0.0).all();
}

// The range [lo, hi] of sddot at squared speed x that keeps every joint's
// |q'_j sddot + q''_j x| within a_j.
struct AccelRange {
  double lo = -kInf, hi = kInf;
};
AccelRange accel_range(const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq,
                       const Eigen::VectorXd& amax, double x) {
  AccelRange range;
  for (Eigen::Index j = 0; j < dq.size(); ++j) {
    if (std::abs(dq[j]) < kTangentFloor) continue;
    double a = (-amax[j] - ddq[j] * x) / dq[j];
    double b = (amax[j] - ddq[j] * x) / dq[j];
    if (a > b) std::swap(a, b);
    range.lo = std::max(range.lo, a);
    range.hi = std::min(range.hi, b);
  }
  return range;
}

// The largest squared speed with sddot = 0 feasible: within the velocity
// limits and with the centripetal term q'' sdot^2 within the accelerations.
double speed2_limit(const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq,
                    const Eigen::VectorXd& vmax, const Eigen::VectorXd& amax) {
  double x = kInf;
  for (Eigen::Index j = 0; j < dq.size(); ++j) {
    if (std::abs(dq[j]) > kTangentFloor)
      x = std::min(x, (vmax[j] / dq[j]) * (vmax[j] / dq[j]));
    if (std::abs(ddq[j]) > 0.0) x = std::min(x, amax[j] / std::abs(ddq[j]));
  }
  return x;
}

void check_corner_deviations(const std::vector<Eigen::VectorXd>& waypoints,
                             const PathTimingOptions& options) {
  const std::vector<double>& d = options.corner_deviations;
  if (d.empty()) return;
  const std::size_t corners = waypoints.size() >= 2 ? waypoints.size() - 2 : 0;
  if (d.size() != corners ||
      !std::all_of(d.begin(), d.end(), [](double v) { return v > 0.0; })) {
    throw PathTimingError(fmt::format(
        "path timing: {} positive corner deviations for {} waypoints, not {}",
        corners, waypoints.size(), d.size()));
  }
}

}  // namespace

TimedPath::TimedPath(const std::vector<Eigen::VectorXd>& waypoints,
                     const Eigen::VectorXd& velocity_limits,
                     const Eigen::VectorXd& acceleration_limits,
                     const PathTimingOptions& options) {
  if (waypoints.size() < 2)
    throw PathTimingError("a timed path needs at least two waypoints");
  dof_ = static_cast<int>(waypoints.front().size());
  for (const Eigen::VectorXd& q : waypoints) {
    if (q.size() != dof_ || !q.allFinite())
      throw PathTimingError(
          fmt::format("path waypoints must all have {} finite entries", dof_));
  }
  if (velocity_limits.size() != dof_ || !positive_finite(velocity_limits) ||
      acceleration_limits.size() != dof_ ||
      !positive_finite(acceleration_limits)) {
    throw PathTimingError(fmt::format(
        "path timing needs {} positive, finite velocity and acceleration limits",
        dof_));
  }
  if (!(options.max_deviation > 0.0) || !(options.grid_step > 0.0))
    throw PathTimingError(
        "path timing: max_deviation and grid_step must be positive");
  check_corner_deviations(waypoints, options);
  build_geometry(waypoints, options);
  time_grid(velocity_limits, acceleration_limits, options.grid_step);
  stretch_to_limits(velocity_limits, acceleration_limits);
}

void TimedPath::build_geometry(const std::vector<Eigen::VectorXd>& waypoints,
                               const PathTimingOptions& options) {
  // Repeated waypoints add nothing; `origin`: each point's waypoint index.
  std::vector<Eigen::VectorXd> points{waypoints.front()};
  std::vector<int> origin{0};
  for (std::size_t k = 0; k < waypoints.size(); ++k) {
    if ((waypoints[k] - points.back()).norm() > 1e-12) {
      points.push_back(waypoints[k]);
      origin.push_back(static_cast<int>(k));
    }
  }
  auto add_segment = [&](const Eigen::VectorXd& from,
                         const Eigen::VectorXd& to) {
    const double length = (to - from).norm();
    if (length <= 0.0) return;
    Piece piece;
    piece.s0 = length_;
    piece.length = length;
    piece.start = from;
    piece.direction = (to - from) / length;
    pieces_.push_back(std::move(piece));
    length_ += length;
  };
  if (points.size() == 1) {
    // At rest where it is: a path of no length.
    add_segment(points.front(), points.front());
    Piece piece;
    piece.start = points.front();
    piece.direction = Eigen::VectorXd::Zero(dof_);
    pieces_.push_back(std::move(piece));
    return;
  }
  // Where the previous piece ended.
  Eigen::VectorXd from = points.front();
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    const Eigen::VectorXd in = points[i] - points[i - 1];
    const Eigen::VectorXd out = points[i + 1] - points[i];
    const Eigen::VectorXd y1 = in.normalized(), y2 = out.normalized();
    const double angle = std::acos(std::clamp(y1.dot(y2), -1.0, 1.0));
    if (angle < kStraightAngle) continue;
    if (angle > M_PI - kReversalAngle) {
      add_segment(from, points[i]);
      stops_.push_back(length_);
      from = points[i];
      continue;
    }
    const double half = angle / 2.0;
    const int corner = origin[i] - 1;
    const double deviation = options.corner_deviations.empty()
                                 ? options.max_deviation
                                 : options.corner_deviations[corner];
    const double reach =
        std::min({in.norm() / 2.0, out.norm() / 2.0,
                  deviation * std::sin(half) / (1.0 - std::cos(half))});
    const double radius = reach / std::tan(half);
    const Eigen::VectorXd arc_start = points[i] - reach * y1;
    add_segment(from, arc_start);
    Piece arc;
    arc.arc = true;
    arc.s0 = length_;
    arc.length = radius * angle;
    arc.radius = radius;
    arc.center = points[i] + (y2 - y1).normalized() * (reach / std::sin(half));
    arc.x = (arc_start - arc.center) / radius;
    arc.y = y1;
    arc.start = arc_start;
    arc.corner = corner;
    pieces_.push_back(arc);
    length_ += arc.length;
    from = points[i] + reach * y2;
  }
  add_segment(from, points.back());
}

std::vector<std::vector<Eigen::VectorXd>> TimedPath::corner_points(
    const std::vector<Eigen::VectorXd>& waypoints,
    const PathTimingOptions& options, double step) {
  if (!(step > 0.0) || !(options.max_deviation > 0.0))
    throw PathTimingError("corner_points: step and max_deviation must be > 0");
  check_corner_deviations(waypoints, options);
  std::vector<std::vector<Eigen::VectorXd>> corners(
      waypoints.size() >= 2 ? waypoints.size() - 2 : 0);
  if (waypoints.size() < 3) return corners;
  TimedPath path;
  path.dof_ = static_cast<int>(waypoints.front().size());
  path.build_geometry(waypoints, options);
  Eigen::VectorXd q(path.dof_), dq(path.dof_), ddq(path.dof_);
  for (const Piece& piece : path.pieces_) {
    if (!piece.arc) continue;
    const int count =
        std::max(1, static_cast<int>(std::ceil(piece.length / step)));
    for (int k = 0; k <= count; ++k) {
      path.geometry(piece.s0 + piece.length * k / count, q, dq, ddq);
      corners[piece.corner].push_back(q);
    }
  }
  return corners;
}

int TimedPath::piece_at(double s) const {
  auto it = std::upper_bound(
      pieces_.begin(), pieces_.end(), s,
      [](double value, const Piece& piece) { return value < piece.s0; });
  const int index = static_cast<int>(it - pieces_.begin()) - 1;
  return std::clamp(index, 0, static_cast<int>(pieces_.size()) - 1);
}

void TimedPath::geometry(double s, Eigen::Ref<Eigen::VectorXd> q,
                         Eigen::Ref<Eigen::VectorXd> dq,
                         Eigen::Ref<Eigen::VectorXd> ddq) const {
  const Piece& piece = pieces_[piece_at(s)];
  const double local = std::clamp(s - piece.s0, 0.0, piece.length);
  if (!piece.arc) {
    q = piece.start + local * piece.direction;
    dq = piece.direction;
    ddq.setZero();
    return;
  }
  const double phi = local / piece.radius;
  const double c = std::cos(phi), n = std::sin(phi);
  q = piece.center + piece.radius * (c * piece.x + n * piece.y);
  dq = -n * piece.x + c * piece.y;
  ddq = -(c * piece.x + n * piece.y) / piece.radius;
}

void TimedPath::time_grid(const Eigen::VectorXd& vmax,
                          const Eigen::VectorXd& amax, double step) {
  // Grid points: uniform, plus every piece boundary and stop, so that each
  // interval lies on one piece.
  const int uniform = std::max(1, static_cast<int>(std::ceil(length_ / step)));
  for (int k = 0; k <= uniform; ++k) grid_.push_back(length_ * k / uniform);
  for (const Piece& piece : pieces_) grid_.push_back(piece.s0);
  // The points where the arm is at rest (the ends and the stops), with a
  // point between each two, so that no interval is at rest at both ends.
  std::vector<double> rest{0.0};
  rest.insert(rest.end(), stops_.begin(), stops_.end());
  rest.push_back(length_);
  for (std::size_t i = 0; i < rest.size(); ++i) {
    grid_.push_back(rest[i]);
    if (i + 1 < rest.size()) grid_.push_back(0.5 * (rest[i] + rest[i + 1]));
  }
  std::sort(grid_.begin(), grid_.end());
  grid_.erase(std::unique(grid_.begin(), grid_.end(),
                          [](double a, double b) { return b - a < 1e-12; }),
              grid_.end());
  const int n = static_cast<int>(grid_.size());
  if (n < 2) {
    // A path of no length: at rest, no time.
    grid_ = {0.0, 0.0};
    speed2_ = {0.0, 0.0};
    times_ = {0.0, 0.0};
    accel_ = {0.0};
    return;
  }

  // Tangent and curvature of each interval, at its midpoint.
  std::vector<Eigen::VectorXd> dq(n - 1, Eigen::VectorXd(dof_)),
      ddq(n - 1, Eigen::VectorXd(dof_));
  Eigen::VectorXd q(dof_);
  for (int k = 0; k + 1 < n; ++k)
    geometry(0.5 * (grid_[k] + grid_[k + 1]), q, dq[k], ddq[k]);

  // The speed limit at each point: that of both intervals beside it.
  std::vector<double> limit(n, kInf);
  for (int k = 0; k + 1 < n; ++k) {
    const double x = speed2_limit(dq[k], ddq[k], vmax, amax);
    limit[k] = std::min(limit[k], x);
    limit[k + 1] = std::min(limit[k + 1], x);
  }
  limit.front() = limit.back() = 0.0;
  for (double s : stops_) {
    const auto it = std::lower_bound(grid_.begin(), grid_.end(), s - 1e-12);
    limit[it - grid_.begin()] = 0.0;
  }

  // Forward: accelerate as hard as the limits allow at both ends of the
  // interval; backward: brake likewise. The second look at the far end is
  // capped at its speed limit, where sddot = 0 is always feasible.
  speed2_.assign(n, 0.0);
  for (int k = 0; k + 1 < n; ++k) {
    const double ds = grid_[k + 1] - grid_[k];
    double u = accel_range(dq[k], ddq[k], amax, speed2_[k]).hi;
    const double guess = std::min(limit[k + 1], speed2_[k] + 2.0 * u * ds);
    u = std::min(u, accel_range(dq[k], ddq[k], amax, guess).hi);
    speed2_[k + 1] = std::clamp(speed2_[k] + 2.0 * u * ds, 0.0, limit[k + 1]);
  }
  speed2_.back() = 0.0;
  for (int k = n - 2; k >= 0; --k) {
    const double ds = grid_[k + 1] - grid_[k];
    double u = accel_range(dq[k], ddq[k], amax, speed2_[k + 1]).lo;
    const double guess = std::min(limit[k], speed2_[k + 1] - 2.0 * u * ds);
    u = std::max(u, accel_range(dq[k], ddq[k], amax, guess).lo);
    speed2_[k] = std::min(speed2_[k], speed2_[k + 1] - 2.0 * u * ds);
  }

  // Times and the constant sddot of each interval.
  times_.assign(n, 0.0);
  accel_.assign(n - 1, 0.0);
  for (int k = 0; k + 1 < n; ++k) {
    const double ds = grid_[k + 1] - grid_[k];
    const double u = (speed2_[k + 1] - speed2_[k]) / (2.0 * ds);
    const double v0 = std::sqrt(speed2_[k]), v1 = std::sqrt(speed2_[k + 1]);
    accel_[k] = u;
    times_[k + 1] = times_[k] + 2.0 * ds / (v0 + v1);
  }
}

void TimedPath::stretch_to_limits(const Eigen::VectorXd& vmax,
                                  const Eigen::VectorXd& amax) {
  // The largest share of each limit at the grid points, on both sides.
  double velocity = 0.0, acceleration = 0.0;
  Eigen::VectorXd q(dof_), dq(dof_), ddq(dof_);
  const int n = static_cast<int>(grid_.size());
  for (int k = 0; k + 1 < n; ++k) {
    for (const double s : {grid_[k], grid_[k + 1]}) {
      geometry(std::clamp(s, grid_[k] + 1e-12, grid_[k + 1] - 1e-12), q, dq,
               ddq);
      const double x = s == grid_[k] ? speed2_[k] : speed2_[k + 1];
      const Eigen::ArrayXd qd = dq.array() * std::sqrt(x);
      const Eigen::ArrayXd qdd = dq.array() * accel_[k] + ddq.array() * x;
      velocity = std::max(velocity, (qd.abs() / vmax.array()).maxCoeff());
      acceleration =
          std::max(acceleration, (qdd.abs() / amax.array()).maxCoeff());
    }
  }
  scale_ = std::max({1.0, velocity, std::sqrt(acceleration)});
  if (scale_ == 1.0) return;
  for (double& t : times_) t *= scale_;
  for (double& x : speed2_) x /= scale_ * scale_;
  for (double& u : accel_) u /= scale_ * scale_;
}

PathState TimedPath::make_state() const {
  return {Eigen::VectorXd::Zero(dof_), Eigen::VectorXd::Zero(dof_),
          Eigen::VectorXd::Zero(dof_)};
}

void TimedPath::sample(double t, PathState& state) const {
  t = std::clamp(t, 0.0, duration());
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const int k = std::clamp(static_cast<int>(it - times_.begin()) - 1, 0,
                           static_cast<int>(accel_.size()) - 1);
  const double tau = t - times_[k];
  const double v0 = std::sqrt(speed2_[k]);
  const double u = accel_[k];
  const double s = std::clamp(grid_[k] + v0 * tau + 0.5 * u * tau * tau,
                              grid_[k], grid_[k + 1]);
  const double sdot = std::max(0.0, v0 + u * tau);
  geometry(s, state.q, state.qd, state.qdd);
  // state.qd holds q'(s) and state.qdd q''(s) here.
  state.qdd = state.qd * u + state.qdd * (sdot * sdot);
  state.qd *= sdot;
}

double straight_line_time(const Eigen::VectorXd& from,
                          const Eigen::VectorXd& to,
                          const Eigen::VectorXd& velocity_limits,
                          const Eigen::VectorXd& acceleration_limits) {
  if (from.size() != to.size() || velocity_limits.size() != from.size() ||
      acceleration_limits.size() != from.size() ||
      !positive_finite(velocity_limits) ||
      !positive_finite(acceleration_limits)) {
    throw PathTimingError(
        "straight_line_time: configurations and limits of one size, limits positive and finite");
  }
  double time = 0.0;
  for (Eigen::Index j = 0; j < from.size(); ++j) {
    time = std::max(
        time, trapezoid_time(std::abs(to[j] - from[j]), velocity_limits[j],
                             acceleration_limits[j]));
  }
  return time;
}

}  // namespace natmo
