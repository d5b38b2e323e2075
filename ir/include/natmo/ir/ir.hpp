// The natmo IR: what the compiler hands to the runtime, as plain data.
//
// A Program is the arm model reference, the scenes and the tasks. A task is
// a sum of named, weighted terms phi_i(y_i(q)), each a task map y_i (joint
// vector, point position, frame orientation, point-to-obstacle distance or an
// expression over those) and a potential on its output; the runtime applies
//   tau = g(q) - K2 qdot - sum_i w_i J_i(q)^T grad phi_i(y_i(q)).
// Everything is SI (m, rad, s, kg). Source locations say where each part was
// written so that the runtime's messages can point at the task file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "natmo/ir/arm_description.hpp"
#include "natmo/ir/enums.hpp"
#include "natmo/ir/expr.hpp"

namespace natmo::ir {

struct SourceLoc {
  std::string file;  // as the user named it
  int line = 0;      // 1-based; 0: no location (built by code)
  int column = 0;
  std::string str() const;  // "file:line:col"
  bool valid() const { return line > 0; }
};

// ---- The arm ----

enum class RobotSource {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/robot_source.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(RobotSource)

struct RobotRef {
  RobotSource source = RobotSource::kBuiltin;
  std::string name;  // built-in name, URDF path as written, or robot block
  std::string tip;   // the tip frame ("" = the model's default)
  int dof = 0;
  std::vector<std::string> joint_names;  // for messages and printing
  std::optional<DhTable> dh;             // kDh: the table, SI
  // `use robot NAME ... acceleration [...]`: one acceleration limit per
  // joint [rad/s^2 | m/s^2] in place of the model's own; empty: the model's.
  std::vector<double> acceleration_limits;
  // `use robot NAME ... at [..] rpy [..]`: the robot base's frame in the
  // world frame, where the scenes and goals are; the runtime places the
  // model there (natmo::set_base_pose). Identity: the base is the world.
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();
  SourceLoc loc;
};

// ---- The scene ----

enum class ObjectShape {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/object_shape.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(ObjectShape)

struct SceneObject {
  std::string name;
  ObjectShape shape = ObjectShape::kSphere;
  // Object frame in the world frame (the robot's base frame unless
  // RobotRef::base_pose places it); a cylinder's axis is its local z.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double radius = 0.0;                             // sphere, cylinder
  double length = 0.0;                             // cylinder: full length
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full edge lengths
  SourceLoc loc;
};

struct Scene {
  std::string name;
  std::vector<SceneObject> objects;
  SourceLoc loc;
};

// ---- Task maps: y = f(q) ----

enum class MapKind {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/map_kind.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(MapKind)

// Distance selections (TaskMap::collision and ::object): every collision
// primitive on a moving link, or every object of the task's scene ...
inline constexpr int kAll = -1;
// ... or the ones listed in TaskMap::collisions (::objects).
inline constexpr int kListed = -2;

struct TaskMap {
  MapKind kind = MapKind::kJoints;
  std::vector<int> joints;  // kJoints: selected joint indices

  // kPoint, kOrientation: the frame as written and its resolution to a body.
  std::string frame;
  int frame_index = -1;  // ArmModel::frames
  int body = -1;         // moving body (-1: base) that carries the point
  // kPoint: the point in the body frame (frame placement * offset).
  // kDistance, one pair: the sphere's centre in the body frame.
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // kPoint: in `frame`

  // kDistance is either one pair or a selection of pairs, of a robot sphere
  // and a scene object; a term on it sums the pairs' potentials.
  //  - One pair (collision >= 0): sphere `sphere` of the cover of primitive
  //    `collision`, on `body` at `point` with `radius`, and object `object`.
  //  - A selection (collision kAll or kListed), one term per `avoid`
  //    statement: each sphere of the cover of each selected primitive on a
  //    moving link, paired with each selected object (kAll, kListed or one
  //    index), in the order object, primitive, sphere. The runtime expands
  //    it (natmo::distance_pairs); `pair_count` is how many pairs that gives on
  //    the compiler's arm (the avoid_pairs pass; -1 before it).
  int collision = kAll;         // ArmModel::collisions index, kAll, kListed
  std::vector<int> collisions;  // collision == kListed
  int sphere = 0;               // one pair: which sphere of the cover
  double radius = 0.0;          // one pair
  std::string link;             // one pair: the primitive's link, for messages
  int object = kAll;            // Task::objects index, kAll or kListed
  std::vector<int> objects;     // object == kListed
  std::string object_name;      // object >= 0
  int pair_count = -1;          // a selection

  bool is_selection() const {
    return kind == MapKind::kDistance && collision < 0;
  }

  // kExpression: expr's variable v is component vars[v].component of
  // inputs[vars[v].input] (never itself an expression or orientation).
  Expr expr;
  std::vector<TaskMap> inputs;

  int dim() const;
};

// ---- Potentials on y ----

enum class PotentialKind {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/potential_kind.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(PotentialKind)

struct Potential {
  PotentialKind kind = PotentialKind::kQuadratic;
  // kQuadratic
  Eigen::VectorXd target;
  Eigen::MatrixXd stiffness;
  // kQuadratic with a diagonal stiffness, from a goal's `speed`: the pull on
  // coordinate i is bounded by pull_limit_i (F_i), a pseudo-Huber potential
  //   phi_i = F_i^2 / K_ii (sqrt(1 + (K_ii e_i / F_i)^2) - 1),
  // quadratic near the target (1/2 K_ii e_i^2), linear far from it (slope
  // F_i): still proper, positive definite and radially unbounded. Empty:
  // the plain quadratic.
  Eigen::VectorXd pull_limit;
  // kFiras
  double eta = 0.0;
  double rho0 = 0.0;
  // kBarrier: one limit pair per selected joint
  double margin = 0.0;
  double gain = 0.0;
  Eigen::VectorXd lower, upper;
  // kOrientation: K is the stiffness on the rotation error (in the target
  // frame), so that phi ~ 1/2 theta^T K theta near the goal.
  Eigen::Matrix3d target_rotation = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d rotation_stiffness = Eigen::Matrix3d::Zero();
  // kCurve (`follow`, on a kPoint map): the curve through curve_points (n x
  // 3, world frame) sampled into the polyline `curve` (m x 3, natmo::
  // sample_curve) with arc lengths curve_arc (curve_arc[m-1] = L); `target`
  // is its last point. phi = 1/2 k d^2 + F^2 / k (sqrt(1 + (k r / F)^2) - 1),
  // d the distance from the polyline, r = L - s the arc length left past its
  // closest point, k = tube_stiffness [N/m], F = pull [N]: the point is drawn
  // onto the curve at k and along it at F, a quadratic goal near the end.
  // curve_radius: the polyline's smallest radius of curvature [m], within
  // which the closest point is unique.
  Eigen::MatrixXd curve_points;
  Eigen::MatrixXd curve;
  Eigen::VectorXd curve_arc;
  double tube_stiffness = 0.0;
  double pull = 0.0;
  double curve_radius = 0.0;
};

struct Term {
  std::string name;
  double weight = 1.0;
  TaskMap map;
  Potential potential;
  std::string statement;  // the statement kind it came from ("goal", ...)
  SourceLoc loc;
};

// ---- Task settings ----

enum class GravityMode {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/gravity_mode.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(GravityMode)

// What a run does when a joint exceeds its velocity limit (`on limit ...`).
enum class LimitAction {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/limit_action.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(LimitAction)

// The arm has stalled when, over `window` seconds, the joint speed stayed
// below `velocity` and the total potential fell by less than `progress`
// (a fraction of its value at the window's start) while no expectation of
// convergence is met.
struct StallSettings {
  double velocity = 1e-3;  // rad/s (norm of qdot)
  double window = 0.5;     // s
  double progress = 1e-3;  // fraction
};

struct ReplanSettings {
  bool enabled = false;  // `on stall replan ...` present
  Planner planner = Planner::kRrtConnect;
  double time = 1.0;  // s, planning time per attempt
  int attempts = 3;
  // `on stall replan ahead`: at t = 0, a task whose goal is a full joint
  // goal plans at once (replan 1, cause blocked) when the straight
  // joint-space segment from the start to the goal is not valid for the
  // planner (Replanner::check_segment); a clear segment runs as without.
  bool ahead = false;
  SourceLoc loc;
};

// What a task file expects of its run (`expect ...`); natmo test checks them.
enum class ExpectKind {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/expect_kind.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(ExpectKind)

// What ends a step of a sequence, and how a sequence ended (ir::Sequence).
enum class StepCriterion {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/step_criterion.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(StepCriterion)

enum class SequenceOutcome {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/sequence_outcome.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(SequenceOutcome)

struct Expectation {
  ExpectKind kind = ExpectKind::kConverged;
  double within = 0.0;     // s (kConverged; 0: no time limit)
  double tolerance = 0.0;  // kConverged: m at a goal point, or rad for a
                           // joint goal (0: default); kEnergyNonincreasing:
                           // J allowed rise per sample (0: default);
                           // kFinalQNear: rad (norm of q - q_near);
                           // kEstimate: the payload estimate's gravity
                           // torque error relative to the payload's
  // kConverged with a length and an angle (`tolerance 5 mm, 1 deg`): rad at
  // joint and orientation goals, `tolerance` then being the point goals' m;
  // 0: `tolerance` applies to every goal in its own unit.
  double angle_tolerance = 0.0;
  SourceLoc loc;
  std::optional<StallClass> stall_class;     // kStalled: none (any) or one
  RunStatus status = RunStatus::kConverged;  // kStatus
  SequenceOutcome outcome = SequenceOutcome::kCompleted;  // kOutcome
  int max_replans = 0;                                    // kReplans
  Eigen::VectorXd q_near;     // kFinalQNear, dof entries, SI
  double max_torque = 0.0;    // kMaxTorque: N m (N for prismatic), max |tau_j|
  double max_distance = 0.0;  // kTube: m, the largest distance from a curve
  // Sampled form (kConverged, kNoCollision): `from N random starts [within
  // limits] seed S` runs N simulations from seeded random starts; 0: the
  // task's own start only. Starts are uniform inside the joint limits with
  // `within limits`, else the task's start plus uniform noise of +-0.5 rad
  // per joint, clipped to the limits.
  int random_starts = 0;
  bool within_limits = false;
  std::uint64_t seed = 0;
  std::string text;  // the expectation as written, for reports
  // In a sequence, `expect in STEP`: that step's index (-1: the whole).
  int step = -1;
};

// `plant payload ...`: a rigid mass the simulated plant carries at the tip
// and the law does not know (its gravity compensation misses it); the
// runtime simulates with it unless told otherwise (natmo run --payload).
struct PlantPayload {
  double mass = 0.0;                                  // kg, > 0
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // m, in the tip frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // kg m^2, about the COM
  SourceLoc loc;
};

// The speed profile of a `speed` goal (a full joint goal): besides the
// damping, the joints are braked by
//   tau_b = -rate M(q) x,  x_j = (|qd_j| - v_j) sign(qd_j) while |qd_j| > v_j
//   (else 0),  v_j = min(speed_j, sqrt(2 deceleration_j e_j), approach_j e_j),
// which takes each joint's excess speed down at `rate` whatever the
// coupling (M^-1 tau_b = -rate x); where that would add energy
// (qd . tau_b > 0) the diagonal -rate M_jj x_j is used instead.
// e_j = |q_j - q*_j|, so that it cruises at most at speed_j, brakes into its
// goal at deceleration_j and closes the last stretch no faster than
// exponentially at rate approach_j (no ringing about the goal). The brake
// only takes energy out (qd_j tau_j <= 0).
struct SpeedProfile {
  int term = -1;  // the goal term whose target q* it brakes into; -1: none
  Eigen::VectorXd speed, deceleration, approach;
  // The brake decelerates each joint at most at brake_limit_j (x_j is
  // clipped at brake_limit_j / rate), so that it keeps the joint within its
  // acceleration limit.
  Eigen::VectorXd brake_limit;
  double rate = 0.0;  // 1/s
  bool empty() const { return term < 0; }
};

// `gravity adaptive [rate G] [bound M]`: the law compensates the arm's
// gravity and estimates a tip payload's, theta = [m, m c] (natmo::
// payload_gravity_regressor), online by the gradient law
//   theta_hat' = -rate Y(q)^T (qd + position_gain grad phi(q)),
// projected onto 0 <= m <= mass_bound, |c| <= com_bound
// (docs/adaptive_gravity.md says what it guarantees and when).
struct GravityAdaptation {
  double rate = 1e-5;           // Gamma [kg^2 s / (N m)] (times identity)
  double position_gain = 0.03;  // lambda [rad / (N m s)]
  double mass_bound = 20.0;     // kg
  double com_bound = 0.3;       // m
  // The prediction-error term (Law::adapt): the error of the model's
  // inverse dynamics against the plant's measured motion, fitted at
  // identification_rate [1/s] in every direction the payload's dynamics
  // regressor sees.
  double identification_rate = 20.0;
  SourceLoc loc;
};

struct Task {
  std::string name;
  SourceLoc loc;
  std::string scene;                 // the scene's name ("" = none)
  std::vector<SceneObject> objects;  // that scene's objects, resolved
  Eigen::VectorXd start;             // q at t = 0 [rad | m]
  std::vector<Term> terms;
  Eigen::MatrixXd damping;  // K2, dof x dof (zero when not given)
  SourceLoc damping_loc;
  SpeedProfile speed_profile;
  GravityMode gravity = GravityMode::kCompensate;
  GravityAdaptation adaptation;  // gravity kAdaptive
  // The simulated plant's payload (none: the plant is the law's model).
  std::optional<PlantPayload> plant_payload;
  // `plant stops`: hard stops at the joint limits; `plant friction`: the
  // model's joint friction. The simulated arm has them, the law does not.
  // Each is the statement's place when present.
  std::optional<SourceLoc> plant_stops;
  std::optional<SourceLoc> plant_friction;
  // The arm's effort limits (1e300: none, as in ArmModel), for the analysis.
  Eigen::VectorXd effort_limits;
  StallSettings stall;
  ReplanSettings replan;
  // `on limit stop` (default) / `on limit report`: whether a joint speed
  // beyond its velocity limit ends the run (as limit_exceeded); and where
  // the statement is (empty file: not written).
  LimitAction on_limit = LimitAction::kStop;
  SourceLoc on_limit_loc;
  std::vector<Expectation> expectations;
  // Remarks of the lowering for the user (e.g. an avoid statement that
  // found no collision geometry), shown by the analysis.
  std::vector<std::string> notes;
};

// ---- Sequences: tasks one after another (`sequence NAME { step ... }`) ----

// Step::next and Step::on_failure: the step that follows in order / no step
// (the sequence ends: met, it is done; failed, it fails).
inline constexpr int kNextStep = -1;
inline constexpr int kEndSequence = -2;

// One step: task `task` runs from the state the last step left (the first
// step from the task's start, at rest) until its criterion decides.
struct Step {
  std::string name;  // the task's name (a sequence names each task once)
  int task = -1;     // Program::tasks index
  // From the step's start the plant carries `grasp` at the tip (replacing
  // any payload it carried), unknown to the law unless `known`; `release`:
  // the plant carries nothing from the step's start. Neither: the payload
  // carries over from the last step.
  std::optional<PlantPayload> grasp;
  bool known = false;
  bool release = false;
  StepCriterion until = StepCriterion::kConverged;
  // kConverged: the time limit [s] (0: the task's run time,
  // default_duration); kTime: the step's duration [s].
  double time = 0.0;
  std::optional<StallClass> stall_class;  // kStalled: none (any) or one
  int next = kNextStep;           // met: a later step's index, or kEndSequence
  int on_failure = kEndSequence;  // not met: a later step's index, or fail
  SourceLoc loc;
};

struct Sequence {
  std::string name;
  std::vector<Step> steps;
  // Checked on the whole sequence (status and final state of its last run
  // step, limits, collisions and stalls of all, `outcome`).
  std::vector<Expectation> expectations;
  SourceLoc loc;
};

struct Program {
  std::string source;  // the main file, as named
  RobotRef robot;
  std::vector<Scene> scenes;
  std::vector<Task> tasks;
  std::vector<Sequence> sequences;

  const Task* find_task(std::string_view name) const;
  const Sequence* find_sequence(std::string_view name) const;
};

// The IR as stable text (same IR, same bytes): for `natmo compile --emit ir`,
// golden tests and diffs. Numbers print in their shortest exact form.
std::string to_text(const Program& program);
std::string to_text(const Task& task);

// The IR as JSON text (pretty-printed) and back; from_json throws
// std::runtime_error naming the offending field.
std::string to_json(const Program& program);
Program from_json(const std::string& json_text);

// Checks the invariants the runtime relies on (sizes vs dof, indices in
// range, SPD gains, differentiated expressions); empty when valid, else one
// message per problem.
std::vector<std::string> validate(const Program& program);

}  // namespace natmo::ir
