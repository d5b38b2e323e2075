// A rigid payload at the arm's tip: the simulated plant's (an unknown mass
// the law does not compensate) and the analysis's estimate of its effect.
#pragma once

#include <Eigen/Core>

#include "natmo/model/arm_model.hpp"

namespace natmo {

struct Payload {
  double mass = 0.0;                                  // kg; 0: no payload
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // in the tip frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM
};

// The model with `payload` rigidly added to the tip body. Throws ModelError
// for a mass that is not positive, a COM or inertia that is not finite, or a
// tip on the fixed base.
ArmModel with_payload(const ArmModel& model, const Payload& payload);

}  // namespace natmo
