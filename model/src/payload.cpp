#include "natmo/model/payload.hpp"

#include <fmt/format.h>

namespace natmo {

ArmModel with_payload(const ArmModel& model, const Payload& payload) {
  ArmModel plant = model;
  if (payload.mass == 0.0) return plant;
  if (!(payload.mass > 0.0) || !payload.com.allFinite() ||
      !payload.inertia.allFinite()) {
    throw ModelError(fmt::format(
        "payload: mass {} kg must be positive and its COM and inertia finite",
        payload.mass));
  }
  if (model.tip_frame < 0 ||
      model.tip_frame >= static_cast<int>(model.frames.size()) ||
      model.frames[model.tip_frame].body < 0) {
    throw ModelError(fmt::format(
        "payload: the tip of '{}' is on the fixed base, so a payload there cannot move; choose a tip on a moving link",
        model.name));
  }
  const Frame& tip = model.frames[model.tip_frame];
  Inertial added;
  added.mass = payload.mass;
  added.com = payload.com;
  added.inertia = payload.inertia;
  Joint& joint = plant.joints[tip.body];
  joint.inertial = joint.inertial + added.transformed(tip.placement);
  return plant;
}

}  // namespace natmo
