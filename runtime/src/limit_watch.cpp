// The limit watch (see limit_watch.hpp).
#include "natmo/runtime/limit_watch.hpp"

#include <cmath>

namespace natmo {

namespace {

constexpr double kNoLimit = 1e299;  // a limit at or above this is none

void size_peaks(LimitPeaks& p, const ArmModel& model, double Joint::*limit) {
  const int n = model.dof();
  p.peak.setZero(n);
  p.limit.resize(n);
  for (int j = 0; j < n; ++j) p.limit[j] = model.joints[j].*limit;
  p.ratio.setZero(n);
  p.max_ratio = 0.0;
  p.max_joint = -1;
  p.violation_samples = 0;
}

// Updates the peaks with |x|; the first joint beyond its limit, or -1.
int update(LimitPeaks& p, const Eigen::VectorXd& x) {
  int beyond = -1;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double v = std::abs(x[j]);
    if (v > p.peak[j]) p.peak[j] = v;
    if (beyond < 0 && p.limit[j] < kNoLimit && v > p.limit[j])
      beyond = static_cast<int>(j);
  }
  return beyond;
}

void finish(LimitPeaks& p) {
  p.max_ratio = 0.0;
  p.max_joint = -1;
  for (Eigen::Index j = 0; j < p.peak.size(); ++j) {
    p.ratio[j] = p.limit[j] < kNoLimit ? p.peak[j] / p.limit[j] : 0.0;
    if (p.limit[j] < kNoLimit &&
        (p.max_joint < 0 || p.ratio[j] > p.max_ratio)) {
      p.max_ratio = p.ratio[j];
      p.max_joint = static_cast<int>(j);
    }
  }
}

}  // namespace

constexpr detail::EnumEntry<LimitKind> kLimitKindEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {LimitKind::name, text},
#include "natmo/runtime/enums/limit_kind.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DEFINE_ENUM_FUNCTIONS(LimitKind, kLimitKindEntries)

const LimitPeaks& LimitReport::of(LimitKind kind) const {
  switch (kind) {
    case LimitKind::kVelocity:
      return velocity;
    case LimitKind::kAcceleration:
      return acceleration;
    case LimitKind::kEffort:
      break;
  }
  return effort;
}

LimitWatch::LimitWatch(const ArmModel& model) : model_(model) { reset(); }

void LimitWatch::reset() {
  size_peaks(r_.velocity, model_, &Joint::velocity_limit);
  size_peaks(r_.acceleration, model_, &Joint::acceleration_limit);
  size_peaks(r_.effort, model_, &Joint::effort_limit);
  r_.first_violation.reset();
  acceleration_since_sample_ = false;
}

void LimitWatch::note(LimitKind kind, double t, int joint, double value,
                      double limit) {
  if (r_.first_violation) return;
  // Once per run: the name's copy is the one allocation of the watch.
  LimitViolation v;
  v.t = t;
  v.joint = joint;
  v.joint_name = model_.joints[joint].name;
  v.kind = kind;
  v.value = value;
  v.limit = limit;
  r_.first_violation = std::move(v);
}

void LimitWatch::step(double t, const Eigen::VectorXd& qdd) {
  const int j = update(r_.acceleration, qdd);
  if (j < 0) return;
  acceleration_since_sample_ = true;
  note(LimitKind::kAcceleration, t, j, std::abs(qdd[j]),
       r_.acceleration.limit[j]);
}

bool LimitWatch::sample(double t, const Eigen::VectorXd& qd,
                        const Eigen::VectorXd& tau) {
  if (acceleration_since_sample_) ++r_.acceleration.violation_samples;
  acceleration_since_sample_ = false;
  const int e = update(r_.effort, tau);
  if (e >= 0) {
    ++r_.effort.violation_samples;
    note(LimitKind::kEffort, t, e, std::abs(tau[e]), r_.effort.limit[e]);
  }
  const int v = update(r_.velocity, qd);
  if (v < 0) return false;
  ++r_.velocity.violation_samples;
  note(LimitKind::kVelocity, t, v, std::abs(qd[v]), r_.velocity.limit[v]);
  last_.t = t;
  last_.joint = v;
  last_.kind = LimitKind::kVelocity;
  last_.value = std::abs(qd[v]);
  last_.limit = r_.velocity.limit[v];
  return true;
}

LimitReport LimitWatch::report() const {
  LimitReport out = r_;
  finish(out.velocity);
  finish(out.acceleration);
  finish(out.effort);
  return out;
}

}  // namespace natmo
