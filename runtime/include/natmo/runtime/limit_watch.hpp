// The limit watch: how close a run came to the arm's published limits.
//
// The run loop (simulation.cpp) feeds it
//  - at every integration step, the plant's joint acceleration qdd at the
//    step's start state under the applied torque: forward dynamics (with
//    friction and the stops' reaction when the plant has them), the first
//    RK4 stage (or the Euler step's) of Stepper. It is never a finite
//    difference of velocities, which would see a hard-stop impact as an
//    infinite acceleration;
//  - at every control sample, the true qd and the command tau the law has
//    just computed (the one applied from that sample on).
// Per joint it keeps the peak |qd|, |qdd| and |tau|, each against the
// joint's limit (ArmModel: velocity_limit, acceleration_limit,
// effort_limit; 1e300 is none), and per kind the number of control samples
// at which some joint was beyond its limit (for acceleration: some step
// since the previous sample) and the first violation. The command never
// exceeds the effort limits (Law saturates it at them), so effort
// violations are only possible for a law without saturation.
//
// Usage:
//   LimitWatch watch(model);   // sizes everything; step()/sample() do not
//   watch.reset();             // allocate
//   watch.step(t, qdd);   ...  watch.sample(t, qd, tau);   ...
//   LimitReport report = watch.report();
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "natmo/ir/enum_list.hpp"
#include "natmo/model/arm_model.hpp"

namespace natmo {

enum class LimitKind {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/runtime/enums/limit_kind.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(LimitKind)

// One kind of limit (velocity, acceleration or effort) over a run.
struct LimitPeaks {
  Eigen::VectorXd peak;   // per joint: max |x_j| over the run
  Eigen::VectorXd limit;  // per joint: the limit (1e300: none)
  // per joint: peak / limit; 0 when the joint has no such limit
  Eigen::VectorXd ratio;
  double max_ratio = 0.0;  // over the joints
  int max_joint = -1;      // where (-1: no joint has such a limit)
  // Control samples where some joint was beyond its limit.
  long violation_samples = 0;
  bool within() const { return violation_samples == 0; }
};

// The first joint found beyond a limit.
struct LimitViolation {
  double t = 0.0;
  int joint = -1;
  std::string joint_name;
  LimitKind kind = LimitKind::kVelocity;
  double value = 0.0;  // |qd_j|, |qdd_j| or |tau_j|
  double limit = 0.0;
};

// RunResult::limits.
struct LimitReport {
  LimitPeaks velocity, acceleration, effort;
  std::optional<LimitViolation> first_violation;
  const LimitPeaks& of(LimitKind kind) const;
  // Every peak at or below its limit.
  bool within() const {
    return velocity.within() && acceleration.within() && effort.within();
  }
};

class LimitWatch {
 public:
  explicit LimitWatch(const ArmModel& model);

  void reset();
  // An integration step starting at time t with the plant's acceleration.
  void step(double t, const Eigen::VectorXd& qdd);
  // A control sample at time t: the true velocity and the applied command.
  // True when some joint is beyond its velocity limit at it.
  bool sample(double t, const Eigen::VectorXd& qd, const Eigen::VectorXd& tau);
  // The velocity violation of the last sample (valid when sample() was
  // true; its joint_name is left empty, so that sampling never allocates).
  const LimitViolation& last_velocity_violation() const { return last_; }

  LimitReport report() const;

 private:
  void note(LimitKind kind, double t, int joint, double value, double limit);

  const ArmModel& model_;
  LimitReport r_;
  bool acceleration_since_sample_ = false;
  LimitViolation last_;
};

}  // namespace natmo
