// The velocity and acceleration limits a motion is planned under: the
// joints' published limits, with a rule for a joint that publishes none.
// One place for the path timing of replanned paths (runtime), the speed
// profiles of `speed` goals (compiler) and the limit bound of the benchmark.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "natmo/model/arm_model.hpp"

namespace natmo {

// A joint without a velocity limit is given kUnlimitedVelocity; one without
// an acceleration limit half its effort limit over its inertia M_jj(q), at
// most kUnlimitedAcceleration.
inline constexpr double kUnlimitedVelocity = 3.0;       // rad/s
inline constexpr double kUnlimitedAcceleration = 10.0;  // rad/s^2

// The time of a rest-to-rest move over distance d at speed limit v and
// acceleration limit a (both positive): a trapezoid when the joint reaches
// v, else a triangle.
inline double trapezoid_time(double d, double v, double a) {
  return d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
}

// `fraction` of each joint's velocity and acceleration limits at q.
void motion_limits(const ArmModel& model, const Eigen::VectorXd& q,
                   double fraction, Eigen::VectorXd& velocity,
                   Eigen::VectorXd& acceleration);

}  // namespace natmo
