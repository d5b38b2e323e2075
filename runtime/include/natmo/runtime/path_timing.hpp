// A joint-space path timed under the arm's velocity and acceleration limits:
// what a replanned path becomes before a moving attractor tracks it.
//
// The geometry. The waypoints q_0 ... q_n are joined by straight segments,
// and each interior corner is rounded by a circular arc in the plane of its
// two segments, tangent to both, whose distance from the corner is at most
// `max_deviation` and which takes at most half of either segment. The path
// is C1 (its tangent is continuous) except at a corner that turns back on
// itself (angle near pi), where the arm stops. It is parameterised by its
// arc length s in joint space [rad].
//
// The timing. The speed along the path sdot(s) is the largest that keeps
// every joint within |qd_j| <= v_j and |qdd_j| <= a_j, with
//   qd = q'(s) sdot,   qdd = q'(s) sddot + q''(s) sdot^2,
// starting and ending at rest. On a grid of s, a forward pass accelerates as
// hard as the limits allow, a backward pass brakes as hard as they allow,
// and the speed is the smaller of the two and of the curve where the
// centripetal term alone uses the whole acceleration (the classic phase-plane
// bang-bang profile of Bobrow et al. and Kunz and Stilman, here on a grid).
// Between grid points sddot is constant. The grid's discretisation can
// exceed a limit by a fraction of a percent; the timing is then stretched
// uniformly until every sample is within the limits (`limit_scale`).
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <vector>

namespace natmo {

class PathTimingError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct PathTimingOptions {
  double max_deviation = 0.05;  // rad: how far a rounded corner may cut it
  // Per corner, when not empty: one deviation [rad] for each interior
  // waypoint (waypoint k + 1 for entry k) in place of max_deviation, so that
  // a corner whose deep rounding is not valid does not make the others
  // shallow too.
  std::vector<double> corner_deviations;
  double grid_step = 1e-3;  // rad of arc length between grid points
};

// One state of the timed path.
struct PathState {
  Eigen::VectorXd q, qd, qdd;
};

class TimedPath {
 public:
  // Throws PathTimingError for fewer than two waypoints, waypoints of
  // different sizes, limits that are not positive and finite, or options
  // that are not positive.
  TimedPath(const std::vector<Eigen::VectorXd>& waypoints,
            const Eigen::VectorXd& velocity_limits,
            const Eigen::VectorXd& acceleration_limits,
            const PathTimingOptions& options = {});

  double duration() const { return times_.back(); }  // s
  double length() const { return length_; }          // rad (arc length)
  // The state at time t (clamped to [0, duration]); `state` must have been
  // made by make_state (no allocation here).
  void sample(double t, PathState& state) const;
  PathState make_state() const;
  // The time stretch applied so that the grid's samples meet the limits
  // (1: none).
  double limit_scale() const { return scale_; }
  // Configurations on the rounded corners of the path through `waypoints`
  // with `options`, the only places where it leaves the waypoints'
  // segments, at most `step` [rad] of arc apart (each arc's ends included):
  // what a planner that checked the segments has still to check. One list
  // per interior waypoint (entry k for waypoint k + 1), empty where the path
  // is not rounded (straight on, turning back, a repeated waypoint).
  // Geometry only: no timing.
  static std::vector<std::vector<Eigen::VectorXd>> corner_points(
      const std::vector<Eigen::VectorXd>& waypoints,
      const PathTimingOptions& options, double step);
  int dof() const { return dof_; }

 private:
  TimedPath() = default;
  // One piece of the geometry: a segment from `start` along `direction`, or
  // an arc of `radius` about `center` from `start` (angle 0) in the plane
  // spanned by the unit vectors `x` (towards the start) and `y`.
  struct Piece {
    bool arc = false;
    double s0 = 0.0, length = 0.0;
    Eigen::VectorXd start, direction;  // segment
    Eigen::VectorXd center, x, y;      // arc
    double radius = 0.0;
    int corner = -1;  // arc: the interior waypoint it rounds (index - 1)
  };
  void build_geometry(const std::vector<Eigen::VectorXd>& waypoints,
                      const PathTimingOptions& options);
  void time_grid(const Eigen::VectorXd& vmax, const Eigen::VectorXd& amax,
                 double step);
  void stretch_to_limits(const Eigen::VectorXd& vmax,
                         const Eigen::VectorXd& amax);
  int piece_at(double s) const;
  // q(s), q'(s) and q''(s).
  void geometry(double s, Eigen::Ref<Eigen::VectorXd> q,
                Eigen::Ref<Eigen::VectorXd> dq,
                Eigen::Ref<Eigen::VectorXd> ddq) const;

  int dof_ = 0;
  double length_ = 0.0;
  double scale_ = 1.0;
  std::vector<Piece> pieces_;
  std::vector<double> stops_;  // arc lengths where the path turns back
  // The grid: arc length, squared speed sdot^2 and time at each point, and
  // the constant sddot on each interval.
  std::vector<double> grid_, speed2_, times_, accel_;
};

// The time of a straight joint-space move from `from` to `to`, at rest at
// both ends, when each joint follows a trapezoidal velocity profile at its
// limits and the slowest sets the time: a lower bound on any motion between
// them that respects the limits (obstacles ignored).
double straight_line_time(const Eigen::VectorXd& from,
                          const Eigen::VectorXd& to,
                          const Eigen::VectorXd& velocity_limits,
                          const Eigen::VectorXd& acceleration_limits);

}  // namespace natmo
