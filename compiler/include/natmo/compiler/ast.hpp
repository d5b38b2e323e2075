// The syntax tree of a natmo task file: plain structs, one per construct of
// grammar/natmo.ebnf, each with its source range. The parser builds it; the
// semantic checks (sema.hpp) read it and fill the few fields marked
// "filled by sema"; the lowering (lower.hpp) turns it into IR; the formatter
// prints it back. Statements keep their source order (std::variant lists) so
// that the formatter and the messages follow the file.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace natmo::ast {

// ---- Source positions ----

// A position in a source file: `file` indexes SourceManager's files; line and
// column are 1-based (column counts bytes); offset is the 0-based byte offset.
struct SourceLoc {
  int file = -1;
  int line = 0;
  int column = 0;
  int offset = 0;
};
// [begin, end): `end` is one past the last character.
struct SourceRange {
  SourceLoc begin;
  SourceLoc end;
};

// ---- Values ----

// J, Nm and N only bound expectations (`expect max torque <= 87 Nm`); kg
// weighs a payload (`plant payload 2 kg`) or a link (`mass 2 kg`).
enum class Unit { kNone, kRad, kDeg, kM, kCm, kMm, kS, kMs, kJ, kNm, kN, kKg };
// What a unit measures. kNone: a bare number, taken as SI of whatever the
// place expects ("dimensionless numbers are SI").
enum class Dimension {
  kNone,
  kAngle,
  kLength,
  kTime,
  kEnergy,
  kTorque,
  kForce,
  kMass
};

const char* unit_name(Unit unit);  // "deg", ... ("" for kNone)
Dimension unit_dimension(Unit unit);
const char* dimension_name(Dimension dimension);  // "angle", "length", ...
double unit_to_si(Unit unit);                     // deg -> pi/180, cm -> 0.01
std::optional<Unit> unit_from_name(const std::string& name);

// A number as written, with its optional sign and unit: `-45 deg`.
struct Quantity {
  double value = 0.0;  // as written, sign applied (-45 for `-45 deg`)
  Unit unit = Unit::kNone;
  std::string text;  // the literal as written, sign included ("-45")
  SourceRange range;
  double si() const { return value * unit_to_si(unit); }
  Dimension dimension() const { return unit_dimension(unit); }
};

// `[a, b, c]`
struct Vector {
  std::vector<Quantity> elements;
  SourceRange range;
};

// `[[a, b], [c, d]]`: rows.
struct Matrix {
  std::vector<Vector> rows;
  SourceRange range;
};

// A stiffness, damping or inertia: `10`, `diag(30, 30, 20)` or a full matrix.
struct Gain {
  enum class Kind { kScalar, kDiag, kMatrix };
  Kind kind = Kind::kScalar;
  Quantity scalar;             // kScalar
  std::vector<Quantity> diag;  // kDiag
  Matrix matrix;               // kMatrix
  SourceRange range;
};

// An identifier or string where a name is expected.
struct Name {
  std::string text;
  SourceRange range;
};

// ---- Expressions (potential bodies) ----

enum class ExprKind {
  kNumber,  // number, unit
  kName,    // name: a variable or constant (q, pi, tip, ...)
  kCall,    // name(args...)
  kIndex,   // args[0][args[1]]: q[6]
  kMember,  // args[0].name: tip.x
  kUnary,   // op args[0]; op is '-' or '+'
  kBinary,  // args[0] op args[1]; op is one of + - * / ^
};

struct Expr {
  ExprKind kind = ExprKind::kNumber;
  SourceRange range;
  double number = 0.0;      // kNumber: the value as written
  Unit unit = Unit::kNone;  // kNumber
  std::string text;  // kNumber: literal as written; kName/kCall/kMember: name
  SourceRange name_range;  // kCall/kMember: where the name is
  char op = 0;             // kUnary, kBinary
  std::vector<Expr> args;
};

// ---- Robots ----

// `use robot panda tip "tcp"`: a built-in robot, a URDF path (a string) or
// the name of a `robot` block.
struct UseRobot {
  Name robot;
  bool robot_is_string = false;  // written "..." (a path)
  std::optional<Name> tip;
  // `at [x, y, z] rpy [r, p, y]`: the base's pose in the world frame.
  std::optional<Vector> at, rpy;
  // `acceleration [...]`: one acceleration limit per joint.
  std::optional<Vector> acceleration;
  SourceRange range;
};

// A collision primitive or scene object's shape and placement.
enum class ShapeKind { kBox, kSphere, kCylinder };
const char* shape_name(ShapeKind kind);

// One property of a shape: `at [..]`, `radius 8 cm`, ...
struct ShapeProperty {
  std::string key;  // "at", "size", "axis", "rpy", "radius", "length"
  SourceRange key_range;
  std::optional<Vector> vector;      // at, size, axis, rpy
  std::optional<Quantity> quantity;  // radius, length
  SourceRange range;
};

struct Shape {
  ShapeKind kind = ShapeKind::kSphere;
  Name name;  // scene objects only; empty for robot collision primitives
  std::vector<ShapeProperty> properties;
  SourceRange range;
  // Convenience lookups (nullptr when absent).
  const ShapeProperty* find(const std::string& key) const;
};

// A statement of a DH joint's `{ ... }` body.
struct LinkProperty {
  // mass com inertia limits velocity effort acceleration armature
  std::string key;
  SourceRange key_range;
  std::optional<Quantity>
      quantity;                  // mass velocity effort acceleration armature
  std::optional<Vector> vector;  // com; inertia as 6 numbers
  std::optional<Matrix> matrix;  // inertia as 3x3
  std::optional<Quantity> lower, upper;  // limits
  SourceRange range;
};

// `joint revolute a 0 alpha -90 deg d 0.333 theta 0 { ... }`
struct DhJoint {
  bool prismatic = false;
  struct Param {
    std::string key;  // a alpha d theta
    SourceRange key_range;
    Quantity value;
  };
  std::vector<Param> params;
  std::vector<LinkProperty> properties;
  std::vector<Shape> collisions;
  SourceRange range;
};

// A statement of a `robot NAME { ... }` block other than a joint.
struct RobotSetting {
  std::string key;  // "dh", "gravity", "tool"
  SourceRange key_range;
  std::string word;              // dh: "standard" | "modified"
  std::optional<Vector> vector;  // gravity; tool position
  std::optional<Vector> rpy;     // tool orientation
  SourceRange range;
};

using RobotStmt = std::variant<RobotSetting, DhJoint>;

struct RobotDecl {
  Name name;
  std::vector<RobotStmt> body;
  SourceRange range;
};

// ---- Scenes ----

struct SceneDecl {
  Name name;
  std::optional<Name> from_file;  // `scene x from "file.yaml"`
  std::vector<Shape> objects;     // inline; or filled by sema from the file
  SourceRange range;
};

// ---- Tasks ----

// `scene shelf`
struct SceneRef {
  Name scene;
  SourceRange range;
};

// `start q [...]`
struct Start {
  Vector q;
  SourceRange range;
};

// A point of the robot: a frame's origin (`tip`, `link4`) or a point fixed to
// a link (`point on link4 offset [0, 0, 0.1]`).
struct PointRef {
  Name frame;
  bool explicit_point = false;  // written `point on ...`
  std::optional<Vector> offset;
  SourceRange range;
  int frame_index = -1;  // filled by sema: index into ArmModel::frames
};

// `goal q [...] stiffness K` (Theorem 1).
// `speed limits` | `speed V [rad/s | deg/s]` after a goal's stiffness.
struct SpeedClause {
  bool limits = false;            // each joint at its own limits
  std::optional<Quantity> value;  // one speed for every joint
  bool per_second = false;        // written with `/s`
  SourceRange range;
};

struct JointGoal {
  Vector q;
  Gain stiffness;
  std::optional<SpeedClause> speed;
  SourceRange range;
};

// `goal tip at [...] stiffness K` (Theorem 2).
struct PointGoal {
  PointRef point;
  Vector target;
  Gain stiffness;
  std::optional<SpeedClause> speed;  // rejected by the checks (joint goals)
  SourceRange range;
};

// `orient tip to rpy [...] stiffness k`
struct Orient {
  Name frame;
  Vector rpy;
  Gain stiffness;
  SourceRange range;
  int frame_index = -1;  // filled by sema
};

// `follow tip along [[0.4, 0, 0.5], ...] stiffness 2000 pull 20 N`: the
// point drawn onto the curve through the rows (world frame) and along it to
// its last point.
struct Follow {
  PointRef point;
  Matrix curve;  // one row [x, y, z] per point
  Quantity stiffness;
  Quantity pull;
  SourceRange range;
};

// `avoid scene influence 12 cm gain 0.05` or `avoid ball influence ...`
struct Avoid {
  Name target;  // "scene" (every object of the task's scene) or an object
  bool whole_scene = false;
  Quantity influence;
  Quantity gain;
  SourceRange range;
};

// `limits margin 10 deg gain 2`
struct LimitsBarrier {
  Quantity margin;
  Quantity gain;
  SourceRange range;
};

// `potential wrist = 2.0 * (q[6] - 45 deg)^2`
struct Potential {
  Name name;
  Expr body;
  SourceRange range;
};

// `damping diag(...)`
struct Damping {
  Gain gain;
  SourceRange range;
};

// `gravity compensate` | `gravity none` | `gravity adaptive [rate G]
// [identify R] [bound M kg]`
struct GravityMode {
  bool compensate = true;
  bool adaptive = false;  // compensates, and estimates a tip payload online
  std::optional<Quantity> rate;      // adaptive: the gradient law's Gamma
  std::optional<Quantity> identify;  // adaptive: the prediction error's rate
  std::optional<Quantity> bound;     // adaptive: the largest payload mass
  SourceRange range;
};

// `on stall replan [ahead] [with rrtconnect] [within 2 s] [attempts 3]`
struct OnStall {
  bool ahead = false;  // `ahead`: plan at the start when the way is blocked
  Name planner;        // empty text: not written (the default planner)
  std::optional<Quantity> within;
  std::optional<Quantity> attempts;
  SourceRange range;
};

// `on limit stop | report | govern`: what the run does at the joints'
// limits (ir::LimitAction).
struct OnLimit {
  Name action;  // stop, report or govern
  SourceRange range;
};

// `from 100 random starts within limits seed 7` after an expectation.
struct Sampling {
  Quantity count;
  bool within_limits = false;
  Quantity seed;
  SourceRange range;
};

// `expect ...`: what the run must show (grammar rule `expect`).
struct Expect {
  enum class Kind {
    kConverged,    // converged [within T] [tolerance E [, E2]] [sampling]
    kNoCollision,  // no collision [sampling]
    kStalled,      // stalled [as CLASS]
    kEnergyNonincreasing,  // energy nonincreasing [tolerance X]
    kReplans,              // replans <= N
    kStatus,               // status S
    kFinalQNear,           // final q near [...] tolerance E
    kMaxTorque,            // max torque <= X
    kTube,                 // tube <= X (follow: the largest distance)
    kWithinLimits,         // within limits
    kEstimate,             // estimate tolerance X [sampling]
    kOutcome,              // outcome WORD (a sequence's)
  };
  Kind kind = Kind::kConverged;
  std::optional<Quantity> within;     // kConverged
  std::optional<Quantity> tolerance;  // kConverged, kEnergy..., kFinalQNear
  // kConverged: `tolerance 5 mm, 1 deg`, a length and an angle for a task
  // with goals of both units.
  std::optional<Quantity> second_tolerance;
  std::optional<Name> word;          // kStalled: the class; kStatus: S
  std::optional<Quantity> bound;     // kReplans: N; kMaxTorque, kTube: X
  std::optional<Vector> q;           // kFinalQNear
  std::optional<Sampling> sampling;  // kConverged, kNoCollision
  // In a sequence, `expect in STEP ...`: checked on that step's run.
  std::optional<Name> step;
  SourceRange range;
};

// `plant payload 2 kg com [0, 0, 0.05] inertia diag(...)`: a mass the
// simulated plant carries at the tip and the law does not know (a model
// mismatch on purpose: gravity compensation misses it).
struct PlantPayload {
  Quantity mass;
  std::optional<Vector> com;    // in the tip frame
  std::optional<Gain> inertia;  // about the COM, in the tip frame [kg m^2]
  SourceRange range;
};

// `plant stops` (hard stops at the joint limits) and `plant friction` (the
// model's viscous and Coulomb friction): the simulated arm has them, the
// law does not know of them.
struct PlantFeature {
  enum class Kind { kStops, kFriction };
  Kind kind = Kind::kStops;
  SourceRange range;
};

using TaskStmt =
    std::variant<SceneRef, Start, JointGoal, PointGoal, Orient, Follow, Avoid,
                 LimitsBarrier, Potential, Damping, GravityMode, OnStall,
                 OnLimit, Expect, PlantPayload, PlantFeature>;

struct TaskDecl {
  Name name;
  std::vector<TaskStmt> body;
  SourceRange range;

  // The first statement of type T, or nullptr.
  template <class T>
  const T* find() const {
    for (const TaskStmt& stmt : body) {
      if (const T* found = std::get_if<T>(&stmt)) return found;
    }
    return nullptr;
  }
  template <class T>
  std::vector<const T*> find_all() const {
    std::vector<const T*> found;
    for (const TaskStmt& stmt : body) {
      if (const T* item = std::get_if<T>(&stmt)) found.push_back(item);
    }
    return found;
  }
};

// ---- Sequences ----

// `grasp 2 kg com [0, 0, 5 cm] [inertia ...] [known]` in a step: from the
// step's start the plant carries the payload at its tip (unknown to the law
// unless `known`).
struct Grasp {
  PlantPayload payload;
  bool known = false;
  SourceRange range;
};

// `until converged [within T] | time T | stalled [as CLASS]`
struct StepCriterion {
  enum class Kind { kConverged, kTime, kStalled };
  Kind kind = Kind::kConverged;
  std::optional<Quantity> time;     // kConverged: within; kTime: the time
  std::optional<Name> stall_class;  // kStalled
  SourceRange range;
};

// `step TASK [grasp ... | release] [until ...] [then STEP | end]
//  [else STEP | stop]`
struct Step {
  Name task;
  std::optional<Grasp> grasp;
  bool release = false;
  std::optional<StepCriterion> until;  // none: converged
  std::optional<Name> then;       // a later step or `end`; none: the next step
  std::optional<Name> otherwise;  // a later step or `stop`; none: stop
  SourceRange range;
};

using SequenceStmt = std::variant<Step, Expect>;

struct SequenceDecl {
  Name name;
  std::vector<SequenceStmt> body;
  SourceRange range;
};

// ---- Files ----

// `import "other.natmo"`
struct Import {
  Name path;
  SourceRange range;
};

using Item = std::variant<Import, UseRobot, RobotDecl, SceneDecl, TaskDecl,
                          SequenceDecl>;

// A `# ...` comment, kept for the formatter.
struct Comment {
  std::string text;  // from '#' to the end of the line, '#' included
  SourceRange range;
  bool own_line = false;  // nothing but blanks before it on its line
};

struct File {
  int file_id = -1;  // SourceManager index
  std::vector<Item> items;
  std::vector<Comment> comments;
};

}  // namespace natmo::ast
