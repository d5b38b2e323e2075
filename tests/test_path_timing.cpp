// Timing a joint-space path under velocity and acceleration limits
// (runtime/path_timing.hpp): the limits hold along the whole motion, the
// motion starts and ends at rest on the path's ends, the rounded corners stay
// within their deviation, and on a straight segment the time is the
// time-optimal trapezoid.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "natmo/runtime/path_timing.hpp"

namespace {

using natmo::PathState;
using natmo::TimedPath;

// The Panda's published limits (joints 1-7).
Eigen::VectorXd panda_velocity() {
  Eigen::VectorXd v(7);
  v << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61;
  return v;
}
Eigen::VectorXd panda_acceleration() {
  Eigen::VectorXd a(7);
  a << 15, 7.5, 10, 12.5, 15, 20, 20;
  return a;
}

// Samples every `dt` and keeps the largest share of each limit, and checks
// that qd is the derivative of q (central differences).
struct Sweep {
  double velocity_share = 0.0, acceleration_share = 0.0;
  double derivative_error = 0.0;  // max |qd - dq/dt| / max |qd|
  std::vector<PathState> states;
};
Sweep sweep(const TimedPath& path, const Eigen::VectorXd& vmax,
            const Eigen::VectorXd& amax, double dt) {
  Sweep out;
  PathState state = path.make_state(), before = path.make_state(),
            after = path.make_state();
  const int n = static_cast<int>(std::ceil(path.duration() / dt));
  double peak = 1e-12;
  for (int k = 0; k <= n; ++k) {
    const double t = std::min(k * dt, path.duration());
    path.sample(t, state);
    out.velocity_share = std::max(
        out.velocity_share, (state.qd.array().abs() / vmax.array()).maxCoeff());
    out.acceleration_share =
        std::max(out.acceleration_share,
                 (state.qdd.array().abs() / amax.array()).maxCoeff());
    peak = std::max(peak, state.qd.cwiseAbs().maxCoeff());
    const double h = 1e-6;
    if (t > h && t < path.duration() - h) {
      path.sample(t - h, before);
      path.sample(t + h, after);
      const Eigen::VectorXd fd = (after.q - before.q) / (2 * h);
      out.derivative_error =
          std::max(out.derivative_error, (fd - state.qd).cwiseAbs().maxCoeff());
    }
    out.states.push_back(state);
  }
  out.derivative_error /= peak;
  return out;
}

// Distance from p to the segment [a, b].
double segment_distance(const Eigen::VectorXd& p, const Eigen::VectorXd& a,
                        const Eigen::VectorXd& b) {
  const Eigen::VectorXd d = b - a;
  const double s = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (a + s * d)).norm();
}

}  // namespace

TEST_CASE("path timing: a straight segment takes the time-optimal trapezoid") {
  const Eigen::VectorXd vmax = panda_velocity(), amax = panda_acceleration();
  Eigen::VectorXd a = Eigen::VectorXd::Zero(7), b(7);
  b << 1.5, -0.8, 0.3, -2.0, 0.5, 1.0, -0.2;
  const TimedPath path({a, b}, vmax, amax);
  // Along the line every joint moves in proportion: the path speed is
  // limited by min v_j / |y_j| and its acceleration by min a_j / |y_j|.
  const Eigen::VectorXd y = (b - a).normalized();
  const double v = (vmax.array() / y.array().abs()).minCoeff();
  const double acc = (amax.array() / y.array().abs()).minCoeff();
  const double length = (b - a).norm();
  REQUIRE(length > v * v / acc);  // it reaches its top speed
  const double optimal = length / v + v / acc;
  CHECK(path.duration() == Approx(optimal).epsilon(0.01));
  CHECK(path.duration() >= optimal * (1 - 1e-9));
  // Never faster than each joint's own trapezoid allows.
  CHECK(path.duration() >= natmo::straight_line_time(a, b, vmax, amax));
}

TEST_CASE("path timing: the limits hold, at rest at both ends") {
  const Eigen::VectorXd vmax = panda_velocity(), amax = panda_acceleration();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::VectorXd> waypoints;
    const int count = 2 + trial % 6;
    for (int i = 0; i < count; ++i) {
      Eigen::VectorXd q(7);
      for (int j = 0; j < 7; ++j) q[j] = u(rng);
      waypoints.push_back(q);
    }
    const TimedPath path(waypoints, vmax, amax);
    INFO("trial " << trial << ", " << count << " waypoints, " << path.duration()
                  << " s, scale " << path.limit_scale());
    const Sweep s = sweep(path, vmax, amax, 1e-3);
    CHECK(s.velocity_share <= 1.005);
    CHECK(s.acceleration_share <= 1.005);
    CHECK(s.velocity_share >= 0.5);  // it does move near the limits
    CHECK(s.derivative_error < 1e-3);
    CHECK((s.states.front().q - waypoints.front()).norm() < 1e-12);
    CHECK((s.states.back().q - waypoints.back()).norm() < 1e-9);
    CHECK(s.states.front().qd.norm() == 0.0);
    CHECK(s.states.back().qd.norm() < 1e-6);
    CHECK(path.limit_scale() < 1.05);
  }
}

TEST_CASE("path timing: rounded corners stay within the deviation") {
  const Eigen::VectorXd vmax = panda_velocity(), amax = panda_acceleration();
  std::vector<Eigen::VectorXd> waypoints(4, Eigen::VectorXd::Zero(7));
  waypoints[1] << 1.0, 0, 0, 0, 0, 0, 0;
  waypoints[2] << 1.0, 1.0, 0, 0, 0, 0, 0;
  waypoints[3] << 1.0, 1.0, 0.8, 0.4, 0, 0, 0;
  natmo::PathTimingOptions options;
  options.max_deviation = 0.05;
  const TimedPath path(waypoints, vmax, amax, options);
  const Sweep s = sweep(path, vmax, amax, 1e-3);
  double farthest = 0.0;
  for (const PathState& state : s.states) {
    double d = 1e9;
    for (std::size_t i = 0; i + 1 < waypoints.size(); ++i)
      d = std::min(d,
                   segment_distance(state.q, waypoints[i], waypoints[i + 1]));
    farthest = std::max(farthest, d);
  }
  CHECK(farthest <= options.max_deviation + 1e-9);
  CHECK(farthest > 0.5 * options.max_deviation);  // the corners are rounded
  // Each corner is passed within the deviation, without stopping.
  for (std::size_t i = 1; i + 1 < waypoints.size(); ++i) {
    double nearest = 1e9, speed = 0.0;
    for (const PathState& state : s.states) {
      const double d = (state.q - waypoints[i]).norm();
      if (d < nearest) {
        nearest = d;
        speed = state.qd.norm();
      }
    }
    INFO("corner " << i);
    CHECK(nearest <= options.max_deviation * 1.01);
    CHECK(speed > 0.1);
  }
  // Shorter than stopping at each corner.
  double stop_and_go = 0.0;
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i)
    stop_and_go +=
        TimedPath({waypoints[i], waypoints[i + 1]}, vmax, amax).duration();
  CHECK(path.duration() < stop_and_go);
}

TEST_CASE("path timing: each corner rounded as deep as its own deviation") {
  const Eigen::VectorXd vmax = panda_velocity(), amax = panda_acceleration();
  // Two corners of the same angle, a repeated waypoint between them.
  std::vector<Eigen::VectorXd> waypoints(5, Eigen::VectorXd::Zero(7));
  waypoints[1] << 1.0, 0, 0, 0, 0, 0, 0;
  waypoints[2] = waypoints[1];
  waypoints[3] << 1.0, 1.0, 0, 0, 0, 0, 0;
  waypoints[4] << 2.0, 1.0, 0, 0, 0, 0, 0;
  natmo::PathTimingOptions options;
  options.max_deviation = 0.2;
  options.corner_deviations = {0.2, 0.01, 0.01};
  const double step = 0.005;
  const std::vector<std::vector<Eigen::VectorXd>> arcs =
      TimedPath::corner_points(waypoints, options, step);
  REQUIRE(arcs.size() == 3);
  CHECK(!arcs[0].empty());
  CHECK(arcs[1].empty());  // the repeated waypoint: no corner of its own
  CHECK(!arcs[2].empty());
  // Each arc within its corner's deviation, and reaching most of it.
  // The path's segments: w0-w1, w1-w3 (w2 repeats w1), w3-w4.
  for (const int corner : {0, 2}) {
    const int before = corner == 0 ? 0 : 1, at = corner == 0 ? 1 : 3,
              after = corner == 0 ? 3 : 4;
    double farthest = 0.0;
    for (const Eigen::VectorXd& q : arcs[corner]) {
      farthest = std::max(
          farthest,
          std::min(segment_distance(q, waypoints[before], waypoints[at]),
                   segment_distance(q, waypoints[at], waypoints[after])));
    }
    INFO("corner " << corner);
    CHECK(farthest <= options.corner_deviations[corner] + 1e-9);
    CHECK(farthest > 0.5 * options.corner_deviations[corner]);
    CHECK((arcs[corner].front() - arcs[corner].back()).norm() > step);
  }
  // A deeper corner is a faster one: the path with both corners at 0.01 is
  // slower, and the one with both at 0.2 faster.
  const TimedPath mixed(waypoints, vmax, amax, options);
  options.corner_deviations = {0.01, 0.01, 0.01};
  const TimedPath shallow(waypoints, vmax, amax, options);
  options.corner_deviations.clear();
  const TimedPath deep(waypoints, vmax, amax, options);
  CHECK(deep.duration() < mixed.duration());
  CHECK(mixed.duration() < shallow.duration());
  // The limits hold with per-corner roundings too.
  const Sweep s = sweep(mixed, vmax, amax, 1e-3);
  CHECK(s.velocity_share <= 1.005);
  CHECK(s.acceleration_share <= 1.005);
  // One deviation per interior waypoint, each positive.
  options.corner_deviations = {0.1, 0.1};
  CHECK_THROWS_AS(TimedPath(waypoints, vmax, amax, options),
                  natmo::PathTimingError);
  CHECK_THROWS_AS(TimedPath::corner_points(waypoints, options, step),
                  natmo::PathTimingError);
  options.corner_deviations = {0.1, 0.0, 0.1};
  CHECK_THROWS_AS(TimedPath(waypoints, vmax, amax, options),
                  natmo::PathTimingError);
}

TEST_CASE("path timing: a path that turns back stops at the turn") {
  const Eigen::VectorXd vmax = Eigen::VectorXd::Constant(2, 1.0);
  const Eigen::VectorXd amax = Eigen::VectorXd::Constant(2, 2.0);
  const std::vector<Eigen::VectorXd> waypoints = {
      Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(0.5, 0)};
  const TimedPath path(waypoints, vmax, amax);
  const Sweep s = sweep(path, vmax, amax, 1e-4);
  double slowest_near_turn = 1e9;
  for (const PathState& state : s.states) {
    if ((state.q - waypoints[1]).norm() < 1e-3)
      slowest_near_turn = std::min(slowest_near_turn, state.qd.norm());
  }
  CHECK(slowest_near_turn < 0.1);
  // Two rest-to-rest moves at 1 rad/s and 2 rad/s^2: 1 rad in 1 + 0.5 s,
  // then 0.5 rad (just reaching top speed) in 0.5 + 0.5 s.
  CHECK(path.duration() == Approx(1.5 + 1.0).epsilon(0.01));
  CHECK(s.velocity_share <= 1.005);
  CHECK(s.acceleration_share <= 1.005);
}

TEST_CASE("path timing: bad input is refused") {
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(2),
                        a = Eigen::VectorXd::Ones(2);
  const Eigen::VectorXd q = Eigen::Vector2d(0, 0), r = Eigen::Vector2d(1, 0);
  CHECK_THROWS_AS(TimedPath({q}, v, a), natmo::PathTimingError);
  CHECK_THROWS_AS(TimedPath({q, Eigen::Vector3d(1, 0, 0)}, v, a),
                  natmo::PathTimingError);
  CHECK_THROWS_AS(TimedPath({q, r}, Eigen::Vector2d(1, 0), a),
                  natmo::PathTimingError);
  CHECK_THROWS_AS(TimedPath({q, r}, v, Eigen::Vector2d(1, NAN)),
                  natmo::PathTimingError);
  CHECK_THROWS_AS(natmo::straight_line_time(q, r, v, Eigen::Vector2d(0, 1)),
                  natmo::PathTimingError);
  // A path of no length is at rest, with no time.
  const TimedPath still({q, q}, v, a);
  CHECK(still.duration() == 0.0);
  PathState state = still.make_state();
  still.sample(1.0, state);
  CHECK(state.q == q);
  CHECK(state.qd.norm() == 0.0);
}

TEST_CASE("straight_line_time: each joint's trapezoid, the slowest sets it") {
  const Eigen::Vector2d v(2.0, 1.0), a(4.0, 4.0);
  // Joint 1: 3 rad at 2 rad/s, 4 rad/s^2: 1.5 + 0.5 s; joint 2: 0.25 rad,
  // a triangle of 2 sqrt(0.25 / 4) = 0.5 s.
  CHECK(natmo::straight_line_time(Eigen::Vector2d(0, 0),
                                  Eigen::Vector2d(3, 0.25), v,
                                  a) == Approx(2.0).epsilon(1e-12));
  CHECK(natmo::straight_line_time(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0),
                                  v, a) == 0.0);
}
