#include "natmo/model/motion_limits.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"

namespace natmo {
namespace {

bool published(double limit) { return std::isfinite(limit) && limit < 1e299; }

}  // namespace

void motion_limits(const ArmModel& model, const Eigen::VectorXd& q,
                   double fraction, Eigen::VectorXd& velocity,
                   Eigen::VectorXd& acceleration) {
  const int n = model.dof();
  if (q.size() != n) {
    throw std::invalid_argument("motion_limits: q does not fit the model");
  }
  ArmData data(model);
  const Eigen::MatrixXd& mass = mass_matrix(model, data, q);
  velocity.resize(n);
  acceleration.resize(n);
  for (int j = 0; j < n; ++j) {
    const Joint& joint = model.joints[j];
    velocity[j] =
        fraction * (published(joint.velocity_limit) ? joint.velocity_limit
                                                    : kUnlimitedVelocity);
    double limit = kUnlimitedAcceleration;
    if (published(joint.acceleration_limit)) {
      limit = joint.acceleration_limit;
    } else if (published(joint.effort_limit) && mass(j, j) > 0.0) {
      limit = std::min(limit, 0.5 * joint.effort_limit / mass(j, j));
    }
    acceleration[j] = fraction * limit;
  }
}

}  // namespace natmo
