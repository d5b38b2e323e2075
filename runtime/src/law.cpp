#include "natmo/runtime/law.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/scene_geometry.hpp"

namespace natmo {
namespace {

constexpr double kNoLimit = 1e299;  // a limit at or above this is none
// How far a rotation given to an online update may be from orthonormal.
constexpr double kRotationTolerance = 1e-6;

std::string where(const ir::Term& term) {
  return term.loc.valid() ? term.loc.str() + ": " : std::string();
}

// "" when `r` is a rotation (to kRotationTolerance), else what is wrong.
// Allocates only for the message.
std::string rotation_problem(const Eigen::Matrix3d& r) {
  if (!r.allFinite()) return "it is not finite";
  const double off =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > kRotationTolerance) {
    return fmt::format(
        "its rotation is not orthonormal (R^T R differs from I by {:g})", off);
  }
  if (r.determinant() < 0.0) return "its rotation is a reflection (det -1)";
  return {};
}

}  // namespace

Law::Law(const ArmModel& model, const ir::Task& task)
    : model_(model),
      task_(task),
      dof_(model.dof()),
      objects_(task.objects),
      data_(model),
      work_(model.dof()),
      broad_phase_(scene_solids(task.objects)) {
  const int n = dof_;
  if (task.start.size() != n) {
    throw LawError(fmt::format(
        "task '{}' starts from {} joint values, but the arm has {} joints",
        task.name, task.start.size(), n));
  }
  damping_ =
      task.damping.size() == 0 ? Eigen::MatrixXd::Zero(n, n) : task.damping;
  if (damping_.rows() != n || damping_.cols() != n) {
    throw LawError(
        fmt::format("task '{}': damping is {}x{}, but the arm has {} joints",
                    task.name, damping_.rows(), damping_.cols(), n));
  }
  compensate_gravity_ = task.gravity != ir::GravityMode::kNone;
  adaptive_ = task.gravity == ir::GravityMode::kAdaptive;
  adaptation_ = task.adaptation;
  regressor_ = Eigen::MatrixXd::Zero(n, kPayloadParameters);
  tip_jacobian_ = Eigen::MatrixXd::Zero(6, n);
  adapt_signal_ = Eigen::VectorXd::Zero(n);
  compensation_ = Eigen::VectorXd::Zero(n);
  if (adaptive_ &&
      (model.tip_frame < 0 || model.frames[model.tip_frame].body < 0)) {
    throw LawError(fmt::format(
        "task '{}': gravity adaptive estimates a payload at the tip, but the tip of '{}' does not move",
        task.name, model.name));
  }
  if (adaptive_) {
    plant_.data.emplace(model);
    plant_.tip = model.joints[model.frames[model.tip_frame].body].inertial;
    plant_.mass = Eigen::MatrixXd::Identity(n, n);
    plant_.bias = Eigen::VectorXd::Zero(n);
    plant_.factor.compute(plant_.mass);
    for (Eigen::VectorXd* v :
         {&observer_.q, &observer_.qd, &observer_.q_mid, &observer_.qd_mid,
          &observer_.acceleration, &observer_.error, &observer_.filtered,
          &observer_.fit_error})
      v->setZero(n);
    observer_.regressor.setZero(n, kPayloadParameters);
    observer_.fit_regressor.setZero(n, kPayloadParameters);
  }
  speed_profile_ = task.speed_profile;
  excess_speed_ = Eigen::VectorXd::Zero(n);
  brake_ = Eigen::VectorXd::Zero(n);
  effort_limit_.resize(n);
  for (int i = 0; i < n; ++i) effort_limit_[i] = model.joints[i].effort_limit;

  // Sort each term into its fast path, or the generic one.
  auto check_body = [&](const ir::Term& term, int body) {
    if (body < -1 || body >= n) {
      throw LawError(
          fmt::format("{}term '{}' is on body {}, but the arm has {} bodies",
                      where(term), term.name, body, n));
    }
  };

  // The obstacle group of each (body, object), by (body + 1) * objects +
  // object: -1 until its first pair.
  const int object_count = static_cast<int>(task.objects.size());
  std::vector<int> group_of(static_cast<size_t>(n + 1) * object_count, -1);
  std::vector<ObstacleGroup> groups;

  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    const ir::Term& term = task.terms[t];
    const ir::TaskMap& map = term.map;
    const ir::Potential& pot = term.potential;
    if (map.kind == ir::MapKind::kJoints) {
      for (int j : map.joints) {
        if (j < 0 || j >= n) {
          throw LawError(fmt::format(
              "{}term '{}' names joint {}, but the arm has {} joints",
              where(term), term.name, j, n));
        }
      }
    }
    if (map.kind == ir::MapKind::kJoints &&
        pot.kind == ir::PotentialKind::kQuadratic) {
      if (t == task.speed_profile.term)
        speed_goal_ = static_cast<int>(joint_goals_.size());
      joint_goals_.push_back(
          {t, map.joints, pot.target, pot.stiffness, pot.pull_limit});
    } else if (map.kind == ir::MapKind::kJoints &&
               pot.kind == ir::PotentialKind::kBarrier) {
      barriers_.push_back(
          {t, map.joints, pot.lower, pot.upper, pot.margin, pot.gain});
    } else if (map.kind == ir::MapKind::kPoint &&
               pot.kind == ir::PotentialKind::kQuadratic &&
               pot.target.size() == 3 && pot.stiffness.rows() == 3 &&
               pot.stiffness.cols() == 3) {
      check_body(term, map.body);
      point_goals_.push_back(
          {t, map.body, map.point, pot.target, pot.stiffness});
    } else if (map.kind == ir::MapKind::kPoint &&
               pot.kind == ir::PotentialKind::kCurve) {
      check_body(term, map.body);
      curves_.push_back({t, map.body, map.point, &pot});
    } else if (map.kind == ir::MapKind::kOrientation &&
               pot.kind == ir::PotentialKind::kOrientation) {
      check_body(term, map.body);
      if (map.frame_index < 0 ||
          map.frame_index >= static_cast<int>(model.frames.size())) {
        throw LawError(fmt::format(
            "{}term '{}' names frame {}, which the arm does not have",
            where(term), term.name, map.frame_index));
      }
      orientation_goals_.push_back(
          {t, map.body, model.frames[map.frame_index].placement.linear(),
           pot.target_rotation, pot.rotation_stiffness});
    } else if (map.kind == ir::MapKind::kDistance &&
               pot.kind == ir::PotentialKind::kFiras) {
      // A selection (one per `avoid` statement) becomes its pairs here;
      // each keeps the term's index, gain and influence.
      std::vector<natmo::DistancePair> pairs;
      try {
        pairs = natmo::distance_pairs(model, map, object_count);
      } catch (const std::invalid_argument& e) {
        throw LawError(
            fmt::format("{}term '{}': {}", where(term), term.name, e.what()));
      }
      if (map.is_selection() &&
          static_cast<int>(pairs.size()) != map.pair_count) {
        throw LawError(fmt::format(
            "{}term '{}' selects {} pairs of this arm's collision spheres and the scene's objects, but it was lowered with {} pairs (for another robot?)",
            where(term), term.name, pairs.size(), map.pair_count));
      }
      for (const natmo::DistancePair& pair : pairs) {
        check_body(term, pair.body);
        int& group =
            group_of[static_cast<size_t>(pair.body + 1) * object_count +
                     pair.object];
        if (group < 0) {
          group = static_cast<int>(groups.size());
          groups.push_back({pair.body, pair.object, {}, {}});
        }
        groups[group].pairs.push_back({-1, pair.center, pair.radius, pot.rho0});
        groups[group].terms.push_back({t, pot.eta});
      }
    } else {
      generic_terms_.push_back(t);
    }
  }

  if (!task.speed_profile.empty()) {
    const ir::SpeedProfile& p = task.speed_profile;
    if (speed_goal_ < 0 ||
        static_cast<int>(joint_goals_[speed_goal_].joints.size()) != n ||
        p.speed.size() != n || p.deceleration.size() != n ||
        p.approach.size() != n || p.brake_limit.size() != n) {
      throw LawError(fmt::format(
          "task '{}': the speed profile needs a goal on every joint (term {}) and {} speeds, decelerations and approach rates",
          task.name, p.term, n));
    }
  }
  curve_progress_.assign(curves_.size(), 0.0);
  add_obstacle_clusters(groups);
  measured_terms_.reserve(pairs_.size());  // evaluate() never allocates

  body_force_.assign(n, Eigen::Vector3d::Zero());
  body_moment_.assign(n, Eigen::Vector3d::Zero());
  gradient_ = Eigen::VectorXd::Zero(n);
  torque_ = Eigen::VectorXd::Zero(n);
  term_values_ =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(task.terms.size()));
  object_values_ = Eigen::VectorXd::Zero(object_count);
}

void Law::add_obstacle_clusters(std::vector<ObstacleGroup>& groups) {
  // One body's groups next to each other, the body order kept.
  std::stable_sort(groups.begin(), groups.end(),
                   [](const ObstacleGroup& a, const ObstacleGroup& b) {
                     return a.body < b.body;
                   });
  for (const ObstacleGroup& group : groups) {
    // The ball's centre is the mean of all the body's spheres (against any
    // object): the same for each of the body's groups.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int count = 0;
    for (const ObstacleGroup& other : groups) {
      if (other.body != group.body) continue;
      for (const BroadPhase::Element& pair : other.pairs) mean += pair.center;
      count += static_cast<int>(other.pairs.size());
    }
    mean /= static_cast<double>(count);
    std::vector<BroadPhase::Element> elements = group.pairs;
    for (size_t i = 0; i < elements.size(); ++i) {
      elements[i].id = static_cast<int>(pairs_.size());
      pairs_.push_back(group.terms[i]);
    }
    broad_phase_.add_cluster(group.body, group.object, elements, mean);
  }
}

void Law::add_point_force(int body, const Eigen::Vector3d& point,
                          const Eigen::Vector3d& force) {
  if (body < 0) return;  // the base does not move
  body_force_[body] += force;
  body_moment_[body] += point.cross(force);
}

void Law::pull_back_wrenches() {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // about the base origin
  for (int j = dof_ - 1; j >= 0; --j) {
    force += body_force_[j];
    moment += body_moment_[j];
    const Eigen::Isometry3d& pose = data_.body_pose[j];
    const Eigen::Vector3d z = pose.linear().col(2);
    if (model_.joints[j].type == JointType::kPrismatic) {
      gradient_[j] += z.dot(force);
    } else {
      gradient_[j] += z.dot(moment - pose.translation().cross(force));
    }
  }
}

// The obstacle pairs' values and their forces on the bodies, at the body
// poses of the last forward kinematics.
void Law::evaluate_obstacles() {
  const std::vector<ir::Term>& terms = task_.terms;
  // Pairs farther apart than their influence distance are exactly zero:
  // the broad phase hands on only the others.
  measured_pairs_ = 0;
  broad_phase_.for_each_candidate(
      data_.body_pose, [&](int cluster, const BroadPhase::Element& element,
                           int object, const Eigen::Isometry3d& pose) {
        const ObstaclePair& pair = pairs_[element.id];
        ++measured_pairs_;
        const Eigen::Vector3d c = pose * element.center;
        const DistanceResult r =
            broad_phase_.objects()[object].sphere_distance(c, element.radius);
        double d = 0.0;
        const double value =
            natmo::firas_potential(r.distance, pair.eta, element.margin, &d);
        const double w = terms[pair.term].weight;
        term_values_[pair.term] += w * value;
        object_values_[object] += w * value;
        measured_terms_.push_back(pair.term);
        if (d != 0.0) {
          add_point_force(broad_phase_.clusters()[cluster].body, c,
                          (w * d) * r.normal);
        }
      });
}

double Law::evaluate(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != dof_) {
    throw std::invalid_argument(fmt::format(
        "Law::evaluate: q has {} values, expected {}", q.size(), dof_));
  }
  forward_kinematics(model_, data_, q);
  gradient_.setZero();
  // Every term but the obstacle terms writes its value below; those sum
  // their measured pairs, and only the ones measured last time can be
  // non-zero.
  for (int t : measured_terms_) term_values_[t] = 0.0;
  measured_terms_.clear();
  object_values_.setZero();
  for (int j = 0; j < dof_; ++j) {
    body_force_[j].setZero();
    body_moment_[j].setZero();
  }
  const std::vector<ir::Term>& terms = task_.terms;
  auto world = [&](int body, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return body < 0 ? p : Eigen::Vector3d(data_.body_pose[body] * p);
  };

  for (const JointGoal& goal : joint_goals_) {
    const double w = terms[goal.term].weight;
    double value = 0.0;
    const int m = static_cast<int>(goal.joints.size());
    if (goal.pull_limit.size() == m) {  // diagonal stiffness (validated)
      for (int a = 0; a < m; ++a) {
        const int j = goal.joints[a];
        double dphi = 0.0;
        value +=
            pull_limited_potential(q[j] - goal.target[a], goal.stiffness(a, a),
                                   goal.pull_limit[a], &dphi);
        gradient_[j] += w * dphi;
      }
      term_values_[goal.term] = w * value;
      continue;
    }
    for (int a = 0; a < m; ++a) {
      double row = 0.0;
      for (int b = 0; b < m; ++b) {
        row += goal.stiffness(a, b) * (q[goal.joints[b]] - goal.target[b]);
      }
      if (!goal.logged_only) gradient_[goal.joints[a]] += w * row;
      value += 0.5 * (q[goal.joints[a]] - goal.target[a]) * row;
    }
    term_values_[goal.term] = w * value;
  }

  for (const Barrier& barrier : barriers_) {
    const double w = terms[barrier.term].weight;
    double value = 0.0;
    for (size_t a = 0; a < barrier.joints.size(); ++a) {
      const int j = barrier.joints[a];
      double d = 0.0;
      value +=
          natmo::barrier_potential(q[j], barrier.lower[a], barrier.upper[a],
                                   barrier.margin, barrier.gain, &d);
      gradient_[j] += w * d;
    }
    term_values_[barrier.term] = w * value;
  }

  for (const PointGoal& goal : point_goals_) {
    const double w = terms[goal.term].weight;
    const Eigen::Vector3d p = world(goal.body, goal.point);
    const Eigen::Vector3d error = p - goal.target;
    const Eigen::Vector3d force = goal.stiffness * error;
    term_values_[goal.term] = w * 0.5 * error.dot(force);
    add_point_force(goal.body, p, w * force);
  }

  curve_distance_ = curves_.empty() ? -1.0 : 0.0;
  for (size_t c = 0; c < curves_.size(); ++c) {
    const CurveTerm& curve = curves_[c];
    const double w = terms[curve.term].weight;
    const Eigen::Vector3d p = world(curve.body, curve.point);
    Eigen::Vector3d grad;
    CurveProjection projection;
    term_values_[curve.term] =
        w * natmo::curve_potential(*curve.potential, p, &grad, &projection);
    curve_distance_ = std::max(curve_distance_, projection.distance);
    curve_progress_[c] = projection.s;
    add_point_force(curve.body, p, w * grad);
  }

  for (const OrientationGoal& goal : orientation_goals_) {
    const double w = terms[goal.term].weight;
    const Eigen::Matrix3d R =
        goal.body < 0 ? goal.placement
                      : Eigen::Matrix3d(data_.body_pose[goal.body].linear() *
                                        goal.placement);
    Eigen::Vector3d g;
    term_values_[goal.term] =
        w * natmo::orientation_potential(R, goal.target, goal.stiffness, &g);
    if (goal.body >= 0) body_moment_[goal.body] += w * g;
  }

  evaluate_obstacles();
  pull_back_wrenches();

  for (int t : generic_terms_) {
    const ir::Term& term = terms[t];
    term_values_[t] =
        term.weight * natmo::term_potential(model_, data_, term, objects_, q,
                                            term.weight, gradient_, work_);
  }

  potential_ = term_values_.sum();
  return potential_;
}

int Law::cap_influence_at(const Eigen::Ref<const Eigen::VectorXd>& q_ref,
                          double fraction) {
  if (q_ref.size() != dof_) {
    throw std::invalid_argument(
        fmt::format("Law::cap_influence_at: q has {} values, expected {}",
                    q_ref.size(), dof_));
  }
  if (!(fraction >= 0.0)) {
    throw std::invalid_argument(fmt::format(
        "Law::cap_influence_at: fraction {} must be >= 0", fraction));
  }
  forward_kinematics(model_, data_, q_ref);
  static const Eigen::Isometry3d kBasePose = Eigen::Isometry3d::Identity();
  int narrowed = 0;
  for (const BroadPhase::Cluster& cluster : broad_phase_.clusters()) {
    const PreparedSolid& object = broad_phase_.objects()[cluster.object];
    const Eigen::Isometry3d& pose =
        cluster.body < 0 ? kBasePose : data_.body_pose[cluster.body];
    for (int e = cluster.begin; e < cluster.end; ++e) {
      const BroadPhase::Element& element = broad_phase_.elements()[e];
      const DistanceResult r =
          object.sphere_distance(pose * element.center, element.radius);
      const double cap = fraction * std::max(0.0, r.distance);
      if (cap < element.margin) {
        // The barrier keeps its shape (a far stiffer narrow one would make
        // the sampled controller chatter against it).
        pairs_[element.id].eta =
            narrowed_firas_eta(pairs_[element.id].eta, element.margin, cap);
        broad_phase_.set_margin(e, cap);
        ++narrowed;
      }
    }
  }
  return narrowed;
}

const Eigen::VectorXd& Law::torque(
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd) {
  if (qd.size() != dof_) {
    throw std::invalid_argument(fmt::format(
        "Law::torque: qd has {} values, expected {}", qd.size(), dof_));
  }
  evaluate(q);
  if (tracking_) {
    relative_velocity_ = qd - reference_velocity_;
    if (tracking_frequency_ > 0.0) {
      const double w = tracking_frequency_;
      const JointGoal& goal = joint_goals_.back();
      for (int a = 0; a < dof_; ++a) {
        const int j = goal.joints[a];
        tracking_acceleration_[j] =
            w * w * (q[j] - goal.target[a]) + 2.0 * w * relative_velocity_[j];
      }
      torque_.noalias() =
          -mass_matrix(model_, data_, q) * tracking_acceleration_;
    } else {
      torque_.noalias() = -damping_ * relative_velocity_;
    }
    torque_ += feedforward_;
  } else {
    torque_.noalias() = -damping_ * qd;
    if (speed_goal_ >= 0) add_speed_brake(q, qd);
  }
  torque_ -= gradient_;
  saturated_ = false;
  const Eigen::VectorXd* g = nullptr;
  if (compensate_gravity_) {
    compensation_ = gravity(model_, data_, q);
    if (adaptive_ || !known_.isZero(0.0)) {
      payload_gravity_regressor(model_, data_, tip_jacobian_, regressor_);
      compensation_.noalias() += regressor_ * (estimate_ + known_);
    }
    g = &compensation_;
  }
  if (scaled_saturation_) {
    // The largest s in [0, 1] with |g_j + s u_j| <= limit_j for every j.
    double s = 1.0;
    for (int j = 0; j < dof_; ++j) {
      const double g_j = g ? (*g)[j] : 0.0;
      const double u_j = torque_[j];
      const double limit = effort_limit_[j];
      if (std::abs(g_j + u_j) <= limit) continue;
      const double bound = (u_j > 0.0 ? limit : -limit) - g_j;
      s = std::min(s, std::max(0.0, bound / u_j));
    }
    if (s < 1.0) {
      torque_ *= s;
      saturated_ = true;
    }
    if (g) torque_ += *g;
  } else if (g) {
    torque_ += *g;
  }
  governed_ = false;
  if (governor_.on) govern(q, qd);
  for (int j = 0; j < dof_; ++j) {
    const double limit = effort_limit_[j];
    if (torque_[j] > limit) {
      torque_[j] = limit;
      saturated_ = true;
    } else if (torque_[j] < -limit) {
      torque_[j] = -limit;
      saturated_ = true;
    }
  }
  return torque_;
}

Inertial Law::estimated_tip(PayloadParameters& beyond_point) const {
  // The estimated payload and a known one together as a point at their
  // centre (the rotational inertia is not estimated); a centre beyond the
  // COM bound is not one yet (m c / m at a small m), and the point sits at
  // the tip. What the point leaves out is still in the command's gravity
  // compensation, so the model has it as a weight.
  const PayloadParameters payload = estimate_ + known_;
  const double m = payload[0];
  const Frame& tip = model_.frames[model_.tip_frame];
  Inertial point;
  if (m > 1e-6) {
    point.mass = m;
    point.com = payload.tail<3>() / m;
    if (point.com.norm() > adaptation_.com_bound) point.com.setZero();
  }
  beyond_point[0] = payload[0] - point.mass;
  beyond_point.tail<3>() = payload.tail<3>() - point.mass * point.com;
  return point.mass > 0.0 ? plant_.tip + point.transformed(tip.placement)
                          : plant_.tip;
}

void Law::model_plant(const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd) {
  PayloadParameters beyond_point;
  ArmData& data = *plant_.data;
  data.set_body_inertial(model_.frames[model_.tip_frame].body,
                         estimated_tip(beyond_point));
  plant_.mass = mass_matrix(model_, data, q);
  plant_.bias = nonlinear_effects(model_, data, q, qd);
  plant_.bias.noalias() += regressor_ * beyond_point;
  plant_.factor.compute(plant_.mass);
}

void Law::observe(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& qd, double period) {
  if (!adaptive_) return;
  if (q.size() != dof_ || qd.size() != dof_) {
    throw std::invalid_argument(
        fmt::format("Law::observe: q has {} and qd {} values, expected {}",
                    q.size(), qd.size(), dof_));
  }
  Observer& o = observer_;
  if (o.time >= 0.0 && period > 0.0 &&
      std::abs(t - o.time - period) <= 1e-6 * period) {
    // At the midpoint the mean acceleration is the plant's to second order
    // in the period (the zero-order hold's first-order term cancels), so e
    // holds what the model lacks, not the hold's error.
    o.q_mid = 0.5 * (o.q + q);
    o.qd_mid = 0.5 * (o.qd + qd);
    o.acceleration = (qd - o.qd) / period;
    PayloadParameters beyond_point;
    payload_dynamics_regressor(model_, *plant_.data,
                               estimated_tip(beyond_point), o.q_mid, o.qd_mid,
                               o.acceleration, o.error, o.regressor);
    // Less the command held (torque_, the last sent).
    o.error -= torque_;
    o.error.noalias() += regressor_ * beyond_point;
    const double smoothing = period / (period + kObserverTime);
    o.filtered += smoothing * (o.error - o.filtered);
    // For the fit both sides are low-passed alike, so that e = W theta~
    // still holds for a steady estimate while the noise of the measured
    // acceleration, which W and e share, is averaged before they meet in
    // W^T e (their product's mean would otherwise drift the estimate).
    const double fit_smoothing = period / (period + kIdentificationTime);
    o.fit_error += fit_smoothing * (o.error - o.fit_error);
    o.fit_regressor += fit_smoothing * (o.regressor - o.fit_regressor);
    o.fresh = true;
  }
  o.time = t;
  o.q = q;
  o.qd = qd;
}

void Law::set_payload_estimate(const PayloadParameters& estimate) {
  if (!estimate.allFinite())
    throw std::invalid_argument("Law::set_payload_estimate: not finite");
  estimate_ = estimate;
}

void Law::set_known_payload(const PayloadParameters& known) {
  if (!known.allFinite())
    throw std::invalid_argument("Law::set_known_payload: not finite");
  known_ = known;
}

void Law::adapt(const Eigen::Ref<const Eigen::VectorXd>& qd, double period) {
  if (!adaptive_) return;
  adapt_signal_ = qd + adaptation_.position_gain * gradient_;
  estimate_.noalias() -=
      (period * adaptation_.rate) * (regressor_.transpose() * adapt_signal_);
  // The prediction error e = W theta~ (observe(), low-passed), fitted
  // as a damped least-squares step so that every direction W sees converges
  // at the identification rate, the others untouched. W has the payload's
  // inertia and Coriolis terms, so motion shows what the weight at one pose
  // does not (the centre's height along gravity).
  if (adaptation_.identification_rate > 0.0 && observer_.fresh) {
    const Eigen::MatrixXd& w = observer_.fit_regressor;
    Eigen::Matrix4d gram;
    gram.noalias() = w.transpose() * w;
    const double ridge = 1e-3 * gram.trace() / 4.0 + 1e-12;
    gram.diagonal().array() += ridge;
    PayloadParameters seen;
    seen.noalias() = w.transpose() * observer_.fit_error;
    estimate_.noalias() -=
        (period * adaptation_.identification_rate) * gram.ldlt().solve(seen);
  }
  observer_.fresh = false;
  project_onto_payloads(estimate_, adaptation_.mass_bound,
                        adaptation_.com_bound);
}

void Law::govern_limits(double control_period, double fraction) {
  if (!(control_period > 0.0) || !std::isfinite(control_period) ||
      !(fraction > 0.0 && fraction <= 1.0)) {
    throw std::invalid_argument(fmt::format(
        "Law::govern_limits: the control period {} must be positive and the fraction {} in (0, 1]",
        control_period, fraction));
  }
  Governor& g = governor_;
  const int n = dof_;
  g.on = true;
  g.period = control_period;
  g.velocity.resize(n);
  g.acceleration.resize(n);
  g.lower.resize(n);
  g.upper.resize(n);
  for (int j = 0; j < n; ++j) {
    const Joint& joint = model_.joints[j];
    auto scaled = [&](double limit) {
      return limit < kNoLimit ? fraction * limit : 1e300;
    };
    g.velocity[j] = scaled(joint.velocity_limit);
    g.acceleration[j] = scaled(joint.acceleration_limit);
    g.lower[j] = joint.lower;
    g.upper[j] = joint.upper;
  }
  g.predicted.setZero(n);
  g.allowed.setZero(n);
  g.low.setZero(n);
  g.high.setZero(n);
  g.brake.setZero(n);
  g.bias.setZero(n);
  g.command.setZero(n);
  g.payload.setZero(n);
  g.rhs.setZero(n);
  g.system.setZero(n, n);
  g.cholesky.compute(Eigen::MatrixXd::Identity(n, n));
  g.held.assign(n, false);
}

// The governor's steps (govern_limits): the ranges, the joints held at
// their edges with the others' acceleration under that constraint, the scale
// into the acceleration limits, and the fit into the effort limits.
void Law::govern(const Eigen::Ref<const Eigen::VectorXd>& q,
                 const Eigen::Ref<const Eigen::VectorXd>& qd) {
  Governor& g = governor_;
  // The command is b + M a (b: C qd + g); the CRBA's forward dynamics leaves
  // both b and M behind, which every step below uses.
  // A known payload's compensation is the plant's weight, not a drive:
  // b = C qd + g + Y theta_known.
  // An adaptive law's model is the arm with its estimate, whose weight is
  // the plant's too, less the prediction error measured (observe()): the
  // bias becomes b - e, low-passed.
  if (adaptive_) {
    model_plant(q, qd);
    g.payload.noalias() = regressor_ * (estimate_ + known_);
    g.bias = plant_.bias - observer_.filtered;
    g.predicted = torque_ - g.bias;
    plant_.factor.solveInPlace(g.predicted);
  } else {
    const bool payload = compensate_gravity_ && !known_.isZero(0.0);
    if (payload) {
      g.payload.noalias() = regressor_ * known_;
      torque_ -= g.payload;
    } else {
      g.payload.setZero();
    }
    g.predicted = forward_dynamics_crba(model_, data_, q, qd, torque_);
    g.bias = data_.nonlinear;
    torque_ += g.payload;
    g.bias += g.payload;
  }
  const Eigen::MatrixXd& mass = adaptive_ ? plant_.mass : data_.mass_matrix;

  // 1. Each joint's range of acceleration over one period: its speed kept
  // below its velocity limit and below the speed from which it can still
  // stop at its position limit, braking at its acceleration limit or at
  // half what its effort limit gives its own inertia, whichever is less.
  bool any_held = false;
  for (int j = 0; j < dof_; ++j) {
    const double a = g.acceleration[j];
    const double brake = std::min(a, 0.5 * effort_limit_[j] / mass(j, j));
    g.brake[j] = brake;
    double up = g.velocity[j], down = g.velocity[j];
    if (brake < kNoLimit) {
      up = std::min(up,
                    std::sqrt(2.0 * brake * std::max(0.0, g.upper[j] - q[j])));
      down = std::min(
          down, std::sqrt(2.0 * brake * std::max(0.0, q[j] - g.lower[j])));
    }
    const double high = up < kNoLimit ? (up - qd[j]) / g.period : kNoLimit;
    const double low = down < kNoLimit ? (-down - qd[j]) / g.period : -kNoLimit;
    // Never past the acceleration limit, even to brake.
    g.high[j] = std::clamp(high, -a, a);
    g.low[j] = std::min(std::clamp(low, -a, a), g.high[j]);
    g.held[j] = g.predicted[j] > g.high[j] || g.predicted[j] < g.low[j];
    any_held = any_held || g.held[j];
  }

  // 2. A joint that asks to pass its range is held at its edge; the others
  // keep their torques and accelerate as the arm with those joints held
  // does: M_ff a_f = tau_f - b_f - M_fh a_h (through the whole mass
  // matrix, with the held rows and columns made the identity).
  g.allowed = g.predicted;
  if (any_held) {
    g.system = mass;
    g.rhs.noalias() = mass * g.predicted;  // tau - b
    for (int h = 0; h < dof_; ++h) {
      if (!g.held[h]) continue;
      const double edge = std::clamp(g.predicted[h], g.low[h], g.high[h]);
      g.rhs -= mass.col(h) * (edge - g.predicted[h]);
      g.system.row(h).setZero();
      g.system.col(h).setZero();
      g.system(h, h) = 1.0;
    }
    for (int h = 0; h < dof_; ++h) {
      if (g.held[h]) g.rhs[h] = std::clamp(g.predicted[h], g.low[h], g.high[h]);
    }
    g.cholesky.compute(g.system);
    g.allowed = g.rhs;
    g.cholesky.solveInPlace(g.allowed);
  }

  // 3. The free joints' acceleration scaled as a whole into their
  // acceleration limits and ranges, so that it keeps its direction (a
  // barrier's push stays a push away).
  double scale = 1.0;
  for (int j = 0; j < dof_; ++j) {
    if (g.held[j]) continue;
    const double a = g.allowed[j];
    if (a > g.high[j]) scale = std::min(scale, std::max(0.0, g.high[j] / a));
    if (a < g.low[j]) scale = std::min(scale, std::max(0.0, g.low[j] / a));
  }
  bool bent = any_held || scale < 1.0;
  for (int j = 0; j < dof_; ++j) {
    if (g.held[j]) continue;
    // A range that excludes zero (a joint braking from beyond its cap)
    // still clips it on its own.
    g.allowed[j] = std::clamp(scale * g.allowed[j], g.low[j], g.high[j]);
  }
  bool over_effort = false;
  for (int j = 0; j < dof_; ++j)
    over_effort = over_effort || std::abs(torque_[j]) > effort_limit_[j];
  if (!bent && !over_effort) return;

  // 4. Clipped at the effort limits one joint at a time, the command would
  // accelerate the others through M past their limits: the acceleration is
  // scaled as a whole until b + s M a fits.
  g.command.noalias() = mass * g.allowed;
  double fit = 1.0;
  for (int j = 0; j < dof_; ++j) {
    const double b = g.bias[j], u = g.command[j], limit = effort_limit_[j];
    if (std::abs(b + u) <= limit) continue;
    const double bound = (u > 0.0 ? limit : -limit) - b;
    fit = std::min(fit, std::max(0.0, bound / u));
  }
  torque_ = g.bias + fit * g.command;
  governed_ = true;

  // 5. The bend never adds energy: with E = 1/2 qd^T M qd + phi,
  // dE/dt = qd^T (tau - g(q) + grad phi), which holding a joint and scaling
  // the rest can make positive (the held joint's neighbours thrown through M
  // into an object). The acceleration becomes sigma a - lambda qd: the drive
  // scaled back (sigma in [0, 1]) and a brake that slows every joint, the
  // least brake that takes the excess out, with the largest sigma for which
  // that stays within the acceleration limits. A tracked reference moves the
  // potential's minimum and brings energy in by design: not then.
  if (tracking_) return;
  const Eigen::VectorXd& weight = gravity(model_, data_, q);
  const double rest = qd.dot(g.bias - weight - g.payload + gradient_);
  const double drive = fit * qd.dot(g.command);
  g.rhs.noalias() = mass * qd;
  const double kinetic2 = qd.dot(g.rhs);
  if (rest + drive <= 0.0 || !(kinetic2 > 0.0)) return;
  // At rest to within one period at the braking limits (step 1), dE/dt is of
  // the order of qd and what the period adds is of second order, where the
  // bent drive takes energy out (it is the goal's pull, scaled): braking
  // there would hold an arm that drifts by a hair, sample after sample,
  // instead of letting the pull take it back.
  // (A joint with neither an acceleration nor an effort limit never rests
  // in this sense: the rule stays.)
  bool resting = true;
  for (int j = 0; j < dof_; ++j) {
    resting = resting && g.brake[j] < kNoLimit &&
              std::abs(qd[j]) < g.brake[j] * g.period;
  }
  if (resting) return;
  auto fits = [&](double sigma, double lambda) {
    for (int j = 0; j < dof_; ++j) {
      const double a = sigma * fit * g.allowed[j] - lambda * qd[j];
      if (std::abs(a) > g.acceleration[j]) return false;
    }
    return lambda * g.period <= 1.0;  // slows a joint, never reverses it
  };
  double sigma = 0.0, lambda = 0.0;
  bool found = false;
  for (const double s : {1.0, 0.5, 0.25, 0.125, 0.0}) {
    sigma = s;
    lambda = std::max(0.0, (rest + s * drive) / kinetic2);
    if (fits(sigma, lambda)) {
      found = true;
      break;
    }
  }
  if (!found) {
    // The brake alone, as strong as the acceleration limits let it be.
    for (int j = 0; j < dof_; ++j) {
      if (qd[j] != 0.0)
        lambda = std::min(lambda, g.acceleration[j] / std::abs(qd[j]));
    }
    lambda = std::min(lambda, 1.0 / g.period);
  }
  torque_ = g.bias + (sigma * fit) * g.command - lambda * g.rhs;
}

void Law::add_speed_brake(const Eigen::Ref<const Eigen::VectorXd>& q,
                          const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const JointGoal& goal = joint_goals_[speed_goal_];
  const ir::SpeedProfile& p = speed_profile_;
  bool braking = false;
  for (int a = 0; a < static_cast<int>(goal.joints.size()); ++a) {
    const int j = goal.joints[a];
    const double error = std::abs(q[j] - goal.target[a]);
    const double allowed =
        std::min({p.speed[j], std::sqrt(2.0 * p.deceleration[j] * error),
                  p.approach[j] * error});
    const double excess =
        std::min(std::abs(qd[j]) - allowed, p.brake_limit[j] / p.rate);
    excess_speed_[j] = excess > 0.0 ? std::copysign(excess, qd[j]) : 0.0;
    braking = braking || excess > 0.0;
  }
  if (!braking) return;
  // Through the whole mass matrix, so that a joint's brake does not throw its
  // coupled neighbours; its diagonal where that would add energy.
  const Eigen::MatrixXd& mass = mass_matrix(model_, data_, q);
  brake_.noalias() = mass * excess_speed_;
  brake_ *= -p.rate;
  if (qd.dot(brake_) > 0.0) {
    brake_ = -p.rate * mass.diagonal().cwiseProduct(excess_speed_);
  }
  torque_ += brake_;
}

void Law::set_tracking_frequency(double w) {
  if (!(w > 0.0) || !std::isfinite(w)) {
    throw std::invalid_argument(fmt::format(
        "Law::set_tracking_frequency: {} must be positive and finite", w));
  }
  if (joint_goals_.empty() ||
      static_cast<int>(joint_goals_.back().joints.size()) != dof_ ||
      joint_goals_.back().pull_limit.size() != 0) {
    throw LawError(fmt::format(
        "task '{}': a moving attractor needs a quadratic joint goal on every joint, last",
        task_.name));
  }
  tracking_frequency_ = w;
  tracking_acceleration_.setZero(dof_);
  joint_goals_.back().logged_only = true;
}

void Law::set_reference(const Eigen::Ref<const Eigen::VectorXd>& position,
                        const Eigen::Ref<const Eigen::VectorXd>& velocity,
                        const Eigen::Ref<const Eigen::VectorXd>& feedforward) {
  if (position.size() != dof_ || velocity.size() != dof_ ||
      feedforward.size() != dof_) {
    throw std::invalid_argument(fmt::format(
        "Law::set_reference: {}, {} and {} values, expected {} each",
        position.size(), velocity.size(), feedforward.size(), dof_));
  }
  if (joint_goals_.empty() ||
      static_cast<int>(joint_goals_.back().joints.size()) != dof_) {
    throw LawError(fmt::format(
        "task '{}': a moving attractor needs a joint goal on every joint, last",
        task_.name));
  }
  if (!tracking_) {
    reference_velocity_.resize(dof_);
    feedforward_.resize(dof_);
    relative_velocity_.resize(dof_);
    tracking_ = true;
  }
  joint_goals_.back().target = position;
  reference_velocity_ = velocity;
  feedforward_ = feedforward;
}

int Law::term_index(std::string_view name) const {
  for (int t = 0; t < static_cast<int>(task_.terms.size()); ++t) {
    if (task_.terms[t].name == name) return t;
  }
  return -1;
}

int Law::object_index(std::string_view name) const {
  for (int k = 0; k < static_cast<int>(objects_.size()); ++k) {
    if (objects_[k].name == name) return k;
  }
  return -1;
}

void Law::set_object_pose(int object, const Eigen::Isometry3d& pose) {
  if (object < 0 || object >= static_cast<int>(objects_.size())) {
    throw std::out_of_range(fmt::format(
        "Law::set_object_pose: object {}, but task '{}' has {} scene objects",
        object, task_.name, objects_.size()));
  }
  if (!pose.translation().allFinite()) {
    throw std::invalid_argument(
        fmt::format("Law::set_object_pose: the position of '{}' is not finite",
                    objects_[object].name));
  }
  if (const std::string problem = rotation_problem(pose.linear());
      !problem.empty()) {
    throw std::invalid_argument(
        fmt::format("Law::set_object_pose: the pose of '{}': {}",
                    objects_[object].name, problem));
  }
  objects_[object].pose = pose;
  broad_phase_.set_object_pose(object, pose);
}

Law::GoalRef Law::find_goal(int term, const char* caller) const {
  if (term < 0 || term >= static_cast<int>(task_.terms.size())) {
    throw std::out_of_range(
        fmt::format("Law::{}: term {}, but task '{}' has {} terms", caller,
                    term, task_.name, task_.terms.size()));
  }
  for (int i = 0; i < static_cast<int>(joint_goals_.size()); ++i) {
    if (joint_goals_[i].term == term) return {GoalKind::kJoint, i};
  }
  for (int i = 0; i < static_cast<int>(point_goals_.size()); ++i) {
    if (point_goals_[i].term == term) return {GoalKind::kPoint, i};
  }
  for (int i = 0; i < static_cast<int>(orientation_goals_.size()); ++i) {
    if (orientation_goals_[i].term == term) return {GoalKind::kOrientation, i};
  }
  throw std::invalid_argument(fmt::format(
      "Law::{}: term '{}' ({}) is not a joint, point or orientation goal",
      caller, task_.terms[term].name, task_.terms[term].statement));
}

void Law::set_goal_target(int term,
                          const Eigen::Ref<const Eigen::VectorXd>& target) {
  const GoalRef goal = find_goal(term, "set_goal_target");
  const std::string& name = task_.terms[term].name;
  if (goal.kind == GoalKind::kOrientation) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_target: '{}' is an orientation goal: give it a rotation (set_goal_rotation)",
        name));
  }
  const Eigen::Index size =
      goal.kind == GoalKind::kJoint
          ? static_cast<Eigen::Index>(joint_goals_[goal.index].joints.size())
          : 3;
  if (target.size() != size) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_target: '{}' takes {} values ({}), not {}", name, size,
        goal.kind == GoalKind::kJoint ? "one per joint it names, rad or m"
                                      : "a point in the base frame, m",
        target.size()));
  }
  if (!target.allFinite()) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_target: the target of '{}' is not finite", name));
  }
  if (goal.kind == GoalKind::kJoint) {
    joint_goals_[goal.index].target = target;
  } else {
    point_goals_[goal.index].target = target;
  }
}

void Law::set_goal_rotation(int term, const Eigen::Matrix3d& rotation) {
  const GoalRef goal = find_goal(term, "set_goal_rotation");
  const std::string& name = task_.terms[term].name;
  if (goal.kind != GoalKind::kOrientation) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_rotation: '{}' is not an orientation goal", name));
  }
  if (const std::string problem = rotation_problem(rotation);
      !problem.empty()) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_rotation: the rotation for '{}': {}", name, problem));
  }
  orientation_goals_[goal.index].target = rotation;
}

void Law::set_goal_stiffness(
    int term, const Eigen::Ref<const Eigen::MatrixXd>& stiffness) {
  const GoalRef goal = find_goal(term, "set_goal_stiffness");
  const std::string& name = task_.terms[term].name;
  const Eigen::Index size =
      goal.kind == GoalKind::kJoint
          ? static_cast<Eigen::Index>(joint_goals_[goal.index].joints.size())
          : 3;
  if (stiffness.rows() != size || stiffness.cols() != size) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_stiffness: '{}' takes a {}x{} stiffness, not {}x{}",
        name, size, size, stiffness.rows(), stiffness.cols()));
  }
  if (!stiffness.allFinite()) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_stiffness: the stiffness of '{}' is not finite", name));
  }
  const double scale = std::max(stiffness.cwiseAbs().maxCoeff(), 1.0);
  if ((stiffness - stiffness.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * scale) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_stiffness: the stiffness of '{}' is not symmetric",
        name));
  }
  // What the compiler requires of a written stiffness
  // (MatrixNotPositiveDefinite): positive eigenvalues.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(
      stiffness, Eigen::EigenvaluesOnly);
  const double smallest = eigen.eigenvalues().minCoeff();
  if (!(smallest > 0.0)) {
    throw std::invalid_argument(fmt::format(
        "Law::set_goal_stiffness: the stiffness of '{}' is not positive definite (smallest eigenvalue {:g}): the goal would not attract",
        name, smallest));
  }
  switch (goal.kind) {
    case GoalKind::kJoint: {
      JointGoal& joint = joint_goals_[goal.index];
      if (joint.pull_limit.size() > 0 && !stiffness.isDiagonal(1e-12 * scale)) {
        throw std::invalid_argument(fmt::format(
            "Law::set_goal_stiffness: '{}' has a speed limit, whose pull limits are per joint: its stiffness must be diagonal",
            name));
      }
      joint.stiffness = stiffness;
      break;
    }
    case GoalKind::kPoint:
      point_goals_[goal.index].stiffness = stiffness;
      break;
    case GoalKind::kOrientation:
      orientation_goals_[goal.index].stiffness = stiffness;
      break;
  }
}

Eigen::VectorXd Law::goal_target(int term) const {
  const GoalRef goal = find_goal(term, "goal_target");
  switch (goal.kind) {
    case GoalKind::kJoint:
      return joint_goals_[goal.index].target;
    case GoalKind::kPoint:
      return point_goals_[goal.index].target;
    case GoalKind::kOrientation:
      break;
  }
  return orientation_goals_[goal.index].target.reshaped();
}

}  // namespace natmo
