// The compiled feedback law of one task:
//   tau = g(q) - K2 qd - sum_i w_i J_i(q)^T grad phi_i(y_i(q)),
// evaluated from the IR with one forward-kinematics pass shared by all terms.
// An obstacle term (one per `avoid` statement, a selection of robot spheres
// and scene objects) is expanded into its pairs when the law is built.
// Point terms (point goals, obstacle distances) and orientation terms become
// forces and moments on their bodies, pulled back to joint torques in one
// backward sweep (z_j . ((p - o_j) x f) for a revolute joint, z_j . f for a
// prismatic one): no Jacobian matrix is formed for them. Obstacle pairs
// farther apart than their influence distance are culled by the obstacle
// broad phase (model/broad_phase.hpp: per body and object, then per sphere,
// the margins being the influence distances): only pairs within influence
// reach the exact closed form. Terms without a fast path (expressions) go
// through the IR's generic evaluation.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/broad_phase.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/payload.hpp"
#include "natmo/runtime/potentials.hpp"

namespace natmo {

class LawError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Law {
 public:
  // Keeps references to `model` and `task`: both must outlive the law.
  // Throws LawError when the task does not fit the model.
  Law(const ArmModel& model, const ir::Task& task);

  int dof() const { return dof_; }

  // phi(q) = sum_i w_i phi_i(q) and its gradient, after one FK pass.
  double evaluate(const Eigen::Ref<const Eigen::VectorXd>& q);
  const Eigen::VectorXd& gradient() const { return gradient_; }
  double potential() const { return potential_; }
  // w_i phi_i of each IR term at the last evaluate() (an obstacle term's
  // is the sum over its pairs).
  const Eigen::VectorXd& term_values() const { return term_values_; }
  // The weighted obstacle potential on each scene object at the last
  // evaluate(): every obstacle pair on it, of any term, in Task::objects
  // order.
  const Eigen::VectorXd& object_values() const { return object_values_; }
  // The largest distance of a `follow` term's point from its curve at the
  // last evaluate(), m; -1 when the task follows no curve.
  double curve_distance() const { return curve_distance_; }
  // The arc length s of each `follow` term's closest point on its curve at
  // the last evaluate(), in the order of the task's terms.
  const std::vector<double>& curve_progress() const { return curve_progress_; }

  // The command: gravity (when compensated) minus damping (and the speed
  // profile's brake, ir::SpeedProfile) minus the potential's gradient,
  // clamped at the joints' effort limits.
  const Eigen::VectorXd& torque(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd);
  // Whether the last torque() hit an effort limit.
  bool saturated() const { return saturated_; }

  // A moving attractor (a replanned path tracked in time, see
  // path_following.hpp): the last joint goal of the task, which must span
  // every joint, targets `position`; the damping acts on qd - `velocity`;
  // and `feedforward` (the inertial torque M qdd_ref + C qd) joins the
  // feedback before the effort limits. Throws LawError when the task has no
  // such goal. Allocates nothing.
  void set_reference(const Eigen::Ref<const Eigen::VectorXd>& position,
                     const Eigen::Ref<const Eigen::VectorXd>& velocity,
                     const Eigen::Ref<const Eigen::VectorXd>& feedforward);
  bool tracking() const { return tracking_; }
  // With w > 0 the tracking's feedback is M(q) (w^2 (target - q) + 2 w
  // (velocity - qd)) at the current q, instead of the last joint goal's
  // stiffness and the task's damping (the goal's stiffness then sets only
  // its logged value): every joint tracks at w in any pose, where constant
  // gains shaped by the inertia of one pose couple the joints once the arm
  // has moved away from it. Before set_reference.
  void set_tracking_frequency(double w);
  // How torque() meets the effort limits: false (default) clips each joint
  // on its own; true scales the whole feedback part -(grad phi + K2 qd) by
  // the largest factor in [0, 1] that keeps gravity plus it within every
  // limit, so that the command keeps its direction (a barrier's push stays
  // a push away from the object instead of whatever the clipped joints
  // leave of it). Where gravity alone exceeds a limit it is clipped.
  void set_scaled_saturation(bool scaled) { scaled_saturation_ = scaled; }

  // The limit governor (`on limit govern`): torque() predicts the arm's
  // acceleration under its command, a = M^-1 (tau - C qd - g), and bends it
  // into what `fraction` of the joints' limits allow over one control
  // period. A joint asking for more speed than its velocity limit, or than
  // the speed from which it can still stop at its position limit (braking
  // at its acceleration limit, or at half of what its effort limit gives
  // its own inertia M_jj(q) if that is less), is held at the edge of that
  // range; the other joints keep their torques and accelerate as the arm
  // with those joints held does, scaled as a whole into their limits (so
  // that it keeps its direction: a barrier's push stays a push away), and
  // further where the command would pass an effort limit. The bend never
  // adds energy to E = 1/2 qd^T M qd + phi (outside tracking, whose moving
  // reference brings energy in by design): where it would, the drive is
  // scaled back and every joint braked along -qd, within the acceleration
  // limits (at them, when a fast approach to a barrier leaves no room to take
  // all of the excess out); an arm at rest to within one period at those
  // limits is not braked for it (what the period adds is then of second
  // order, and the bent pull takes it out). A joint without
  // a published limit is not bent for it. Throws std::invalid_argument
  // unless the period is positive and the fraction in (0, 1]. Allocates
  // only here.
  void govern_limits(double control_period, double fraction);
  // Whether the last torque() was bent by the governor.
  bool governed() const { return governed_; }

  // ---- The tip payload's gravity (natmo::payload_gravity_regressor) ----
  // torque() adds Y(q) (estimate + known) to the arm's gravity when the
  // task compensates it. The estimate is the law's state under `gravity
  // adaptive` (zero at first); `known` is a payload the law is told of.
  bool adaptive() const { return adaptive_; }
  const PayloadParameters& payload_estimate() const { return estimate_; }
  void set_payload_estimate(const PayloadParameters& estimate);
  void set_known_payload(const PayloadParameters& known);
  // One step of the adaptation law over `period` at the q, qd of the last
  // torque() (ir::GravityAdaptation, docs/adaptive_gravity.md):
  //   theta <- Proj(theta - period (Gamma Y^T (qd + lambda grad phi)
  //                 + rho (W^T W + eps I)^-1 W^T e)),
  // the gradient law plus the prediction error e = W theta~ the last
  // observe() measured, both e and W low-passed over kIdentificationTime,
  // fitted at the identification rate rho in every direction W sees (eps:
  // 1e-3 of W^T W's mean eigenvalue). The estimate is then projected onto
  // the physical payloads within the bounds (natmo::project_onto_payloads).
  // Does nothing unless the task's gravity is adaptive. Allocates nothing.
  void adapt(const Eigen::Ref<const Eigen::VectorXd>& qd, double period);
  // ---- The plant's response, measured (adaptive laws) ----
  // The law's model of the plant is the arm plus the payload it estimates
  // and a known one: their weight Y (theta_hat + theta_known) and the
  // inertia of their mass as a point at their centre. At a control sample at
  // time t, before torque(): over the last `period` the plant went from the
  // last sample's (q, qd) to this one's under the command held; at the period's
  // midpoint state and its mean acceleration (qd - qd_last) / period, the
  // model's inverse dynamics less that command is the prediction error e [N m]:
  // what the payload's error (and anything else unmodelled) costs, e = W theta~
  // with W the payload's dynamics regressor (natmo::payload_dynamics_regressor)
  // there. The adaptation fits the estimate to it, and the limit governor takes
  // e, low-passed over kObserverTime, from the model's bias. Without a sample
  // `period` earlier (the first, or after another law drove) nothing is
  // measured. Does nothing unless the task's gravity is adaptive. Allocates
  // nothing.
  void observe(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& qd, double period);
  const Eigen::VectorXd& prediction_error() const { return observer_.error; }
  const Eigen::VectorXd& filtered_prediction_error() const {
    return observer_.filtered;
  }
  static constexpr double kObserverTime = 0.01;        // s
  static constexpr double kIdentificationTime = 0.03;  // s
  // Y(q) at the last torque() (zero before the first and when the law
  // has no payload term).
  const Eigen::MatrixXd& payload_regressor() const { return regressor_; }

  // ---- Online updates, between torque() calls ----
  // The index of the IR term or scene object named `name`
  // (ir::Term::name, ir::SceneObject::name), or -1.
  int term_index(std::string_view name) const;
  int object_index(std::string_view name) const;
  // Moves scene object `object` (Task::objects index) to `pose` (base
  // frame): every obstacle term and the potential see it there from the
  // next evaluate() on. Influence caps (cap_influence_at) stay as they
  // were. Throws std::out_of_range for an index outside the scene and
  // std::invalid_argument for a pose that is not finite or whose rotation
  // is not orthonormal with determinant 1 (to 1e-6). Allocates nothing.
  void set_object_pose(int object, const Eigen::Isometry3d& pose);
  const std::vector<ir::SceneObject>& objects() const { return objects_; }
  // Retargets goal term `term` (Task::terms index): a joint goal to one value
  // per joint it names [rad | m], a point goal to a point in the base frame
  // [m]. Throws std::out_of_range for an index outside the task,
  // std::invalid_argument for a term that is not such a goal, a wrong size
  // or a value that is not finite. Allocates nothing.
  void set_goal_target(int term,
                       const Eigen::Ref<const Eigen::VectorXd>& target);
  // Retargets orientation goal `term` to `rotation` (base frame), checked
  // as set_object_pose checks a rotation. Allocates nothing.
  void set_goal_rotation(int term, const Eigen::Matrix3d& rotation);
  // Changes the stiffness of goal `term` (joint, point or orientation), with
  // the compiler's checks: square, of the goal's size, finite, symmetric
  // and positive definite (diagonal for a goal with a speed limit, whose
  // pull limits are per joint). Throws as set_goal_target does. Allocates
  // (the positive-definiteness test).
  void set_goal_stiffness(int term,
                          const Eigen::Ref<const Eigen::MatrixXd>& stiffness);
  // The target of goal `term`: a joint goal's values, a point goal's point,
  // an orientation goal's rotation matrix by columns (9 values).
  Eigen::VectorXd goal_target(int term) const;

  // The workspace after the last evaluate() (body poses at that q).
  const ArmData& data() const { return data_; }
  const ArmModel& model() const { return model_; }
  const ir::Task& task() const { return task_; }

  // Caps each obstacle pair's influence distance at `fraction` of that
  // pair's clearance at q_ref (a pair touching there gets no influence), and
  // returns how many pairs it narrowed; a narrowed pair's eta is scaled by
  // (new rho0 / old rho0)^2, which keeps the barrier's shape (see law.cpp).
  // With q_ref the task's joint goal,
  // every obstacle term is exactly zero near the goal, so the goal stays the
  // minimum of phi: the obstacle terms cannot move it, however strong eta is
  // (a grasp goal 1 cm from a shelf otherwise becomes a stall 1 cm short of
  // it). Pairs far from the goal keep their full influence. Allocates
  // nothing; call before the run.
  int cap_influence_at(const Eigen::Ref<const Eigen::VectorXd>& q_ref,
                       double fraction);

  // How many obstacle pairs the last evaluate() measured exactly (the rest
  // were culled: they are farther than their influence distance), for
  // benchmarks and tests.
  int measured_pairs() const { return measured_pairs_; }

 private:
  struct JointGoal {  // quadratic on a joint vector
    int term;
    std::vector<int> joints;
    Eigen::VectorXd target;
    Eigen::MatrixXd stiffness;
    Eigen::VectorXd pull_limit;  // empty: plain quadratic (see ir::Potential)
    bool logged_only = false;    // set_tracking_frequency: no gradient
  };
  struct PointGoal {  // quadratic on a point position
    int term, body;
    Eigen::Vector3d point;
    Eigen::Vector3d target;
    Eigen::Matrix3d stiffness;
  };
  struct CurveTerm {  // `follow`: a curve potential on a point
    int term, body;
    Eigen::Vector3d point;
    const ir::Potential* potential;  // of the task's term
  };
  struct OrientationGoal {
    int term, body;
    Eigen::Matrix3d placement;  // frame rotation in the body frame
    Eigen::Matrix3d target, stiffness;
  };
  struct Barrier {
    int term;
    std::vector<int> joints;
    Eigen::VectorXd lower, upper;
    double margin, gain;
  };
  struct ObstaclePair {  // one robot sphere against an object
    int term;            // the IR term it belongs to (one of its pairs)
    double eta;          // its gain (the influence distance is its margin)
  };
  // The pairs of one body against one object, while the law is built: the
  // spheres as broad-phase elements (margin rho0), and their terms.
  struct ObstacleGroup {
    int body, object;
    std::vector<BroadPhase::Element> pairs;
    std::vector<ObstaclePair> terms;
  };

  // One broad-phase cluster per group, a body's next to each other.
  void add_obstacle_clusters(std::vector<ObstacleGroup>& groups);
  void add_point_force(int body, const Eigen::Vector3d& point,
                       const Eigen::Vector3d& force);
  void evaluate_obstacles();
  // The speed profile's brake into torque_ (see ir::SpeedProfile).
  void add_speed_brake(const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& qd);
  void pull_back_wrenches();
  // The governor's bend of torque_ (govern_limits).
  void govern(const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& qd);
  // plant_ at (q, qd), for an adaptive law (see observe()).
  void model_plant(const Eigen::Ref<const Eigen::VectorXd>& q,
                   const Eigen::Ref<const Eigen::VectorXd>& qd);
  // The tip body's inertial with the estimated and known payload as a point
  // at its centre, and the parameters that point leaves out (a weight only).
  Inertial estimated_tip(PayloadParameters& beyond_point) const;
  // The goal term `term` as the online updates find it: its kind and index
  // in joint_goals_, point_goals_ or orientation_goals_.
  enum class GoalKind { kJoint, kPoint, kOrientation };
  struct GoalRef {
    GoalKind kind;
    int index;
  };
  GoalRef find_goal(int term, const char* caller) const;

  const ArmModel& model_;
  const ir::Task& task_;
  int dof_ = 0;
  // The task's scene objects as the online updates place them
  // (set_object_pose): the generic terms measure distances to these.
  std::vector<ir::SceneObject> objects_;
  ArmData data_;
  natmo::TermWorkspace work_;

  std::vector<JointGoal> joint_goals_;
  std::vector<PointGoal> point_goals_;
  std::vector<CurveTerm> curves_;
  double curve_distance_ = -1.0;
  std::vector<double> curve_progress_;
  std::vector<OrientationGoal> orientation_goals_;
  std::vector<Barrier> barriers_;
  // The obstacle pairs, by broad-phase element id.
  BroadPhase broad_phase_;
  std::vector<ObstaclePair> pairs_;
  std::vector<int> generic_terms_;   // evaluated by natmo::term_potential
  std::vector<int> measured_terms_;  // obstacle terms set by evaluate(),
                                     // once per measured pair

  Eigen::MatrixXd damping_;
  // The task's speed profile (ir::SpeedProfile): its goal's index in
  // joint_goals_ (-1: none) and the profile.
  int speed_goal_ = -1;
  ir::SpeedProfile speed_profile_;
  Eigen::VectorXd excess_speed_, brake_;
  bool compensate_gravity_ = true;
  Eigen::VectorXd effort_limit_;
  // The payload's gravity: adaptive_ estimates it, known_ is given.
  bool adaptive_ = false;
  ir::GravityAdaptation adaptation_;
  PayloadParameters estimate_ = PayloadParameters::Zero();
  PayloadParameters known_ = PayloadParameters::Zero();
  Eigen::MatrixXd regressor_, tip_jacobian_;
  Eigen::VectorXd adapt_signal_, compensation_;
  // An adaptive law's model of the plant at the last governed torque()
  // (model_plant): the arm's data with the estimated and known payload as a
  // point at its centre on the tip body (the tip body's own inertial kept
  // in `tip`), its mass matrix and factor, and the bias C qd + g +
  // Y (theta_hat + theta_known).
  struct PlantModel {
    PlantModel() { factor.compute(Eigen::MatrixXd()); }  // see Governor
    std::optional<ArmData> data;
    Inertial tip;
    Eigen::MatrixXd mass;
    Eigen::VectorXd bias;
    Eigen::LLT<Eigen::MatrixXd> factor;
  } plant_;
  // observe(): the last sample's time and state; the period's midpoint
  // state and mean acceleration, the prediction error e and the regressor
  // W, e low-passed for the governor, e and W low-passed for the fit, and
  // whether adapt() has yet to fit them.
  struct Observer {
    double time = -1.0;
    Eigen::VectorXd q, qd, q_mid, qd_mid, acceleration, error, filtered,
        fit_error;
    Eigen::MatrixXd regressor, fit_regressor;
    bool fresh = false;
  } observer_;

  // Per-body force and moment (about the base origin), base frame.
  std::vector<Eigen::Vector3d> body_force_, body_moment_;
  Eigen::VectorXd gradient_, term_values_, object_values_, torque_;
  double potential_ = 0.0;
  bool saturated_ = false;
  bool scaled_saturation_ = false;
  int measured_pairs_ = 0;
  // govern_limits: the period, the limits it keeps (kNoLimit: none), the
  // predicted acceleration and the governed one.
  struct Governor {
    // Eigen leaves an unfactored LLT's status unset, and copying a Law
    // reads it: factor the empty matrix so that it is set.
    Governor() { cholesky.compute(Eigen::MatrixXd()); }
    bool on = false;
    double period = 0.0;
    Eigen::VectorXd velocity, acceleration, lower, upper;
    Eigen::VectorXd predicted, allowed, low, high, bias, command, rhs;
    Eigen::VectorXd brake;    // step 1's braking acceleration per joint
    Eigen::VectorXd payload;  // the payload weight the command compensates:
                              // Y theta_known, Y (theta_hat + theta_known)
                              // for an adaptive law
    Eigen::MatrixXd system;   // M with the held joints' rows made identity
    Eigen::LLT<Eigen::MatrixXd> cholesky;
    std::vector<bool> held;
  } governor_;
  bool governed_ = false;
  // set_reference: the reference velocity, the feedforward and qd - it.
  bool tracking_ = false;
  double tracking_frequency_ = 0.0;
  Eigen::VectorXd reference_velocity_, feedforward_, relative_velocity_;
  Eigen::VectorXd tracking_acceleration_;
};

}  // namespace natmo
