// AST -> IR, one named pass at a time (see lower.hpp for the passes).
#include "natmo/compiler/lower.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <concepts>
#include <map>
#include <set>
#include <string_view>

#include "natmo/compiler/overloaded.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/curve.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/motion_limits.hpp"
#include "natmo/model/scene_geometry.hpp"

namespace natmo::compiler {

LowerError::LowerError(const std::string& message, ir::SourceLoc loc)
    : std::runtime_error(loc.valid()
                             ? fmt::format("{}: error: {}", loc.str(), message)
                             : message),
      message_(message),
      loc_(std::move(loc)) {}

namespace {

// Defaults of statements that leave a value out.
constexpr double kDefaultTolerance = 1e-3;  // m, or rad for joint goals
constexpr double kDefaultReplanTime = 1.0;  // s per attempt
constexpr int kDefaultReplanAttempts = 3;
constexpr ir::Planner kDefaultPlanner = ir::Planner::kRrtConnect;

// A `speed` goal (pass `speed`): the fraction of the joints' limits it plans
// with (the rest is for the feedback); the least share of its own limits a
// joint keeps when the synchronised profile gives it almost nothing to do;
// the brake's rate [1/s] (rate T stays well below 1 for the sampled loop).
constexpr double kSpeedLimitFraction = 0.85;
constexpr double kSpeedFloorFraction = 0.05;
constexpr double kBrakeRate = 100.0;
// The acceleration budget a_j of a joint: the pull starts it at
// kPullFraction a_j, and the brake, at most a_j, brakes it on a profile of
// kPullFraction a_j against that pull.
constexpr double kPullFraction = 0.5;

struct LowerState {
  const Compilation& c;
  const ArmModel& arm;
  std::vector<const ast::TaskDecl*> tasks;  // the tasks to lower, in order
  std::vector<const ast::SequenceDecl*> sequences;  // and the sequences
  ir::Program program;
};

using Pass = void (*)(LowerState&);

// ---- Helpers ----

ir::SourceLoc loc(const LowerState& s, const ast::SourceRange& range) {
  const ast::SourceLoc& b = range.begin;
  ir::SourceLoc out;
  if (b.file >= 0 && b.file < s.c.sources.size()) {
    out.file = s.c.sources.file(b.file).name;
  }
  out.line = b.line;
  out.column = b.column;
  return out;
}

// The checks (sema) are the one place for the user's mistakes; lowering
// only asserts what they guarantee.
[[noreturn]] void unchecked(const LowerState& s, const ast::SourceRange& range,
                            const std::string& what) {
  throw InternalError(
      fmt::format("{}: internal error: {} (the checks should have caught it)",
                  loc(s, range).str(), what));
}

void assert_checked(bool holds, const LowerState& s,
                    const ast::SourceRange& range, const char* what) {
  if (!holds) unchecked(s, range, what);
}

// A word of one of the IR's lists (natmo/ir/enums/*.def), which sema has
// checked.
template <typename E>
E checked_word(const LowerState& s, const ast::Name& word) {
  if (const std::optional<E> value = parse_enum<E>(word.text)) return *value;
  unchecked(s, word.range, fmt::format("the word '{}'", word.text));
}

Eigen::VectorXd si_vector(const ast::Vector& v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.elements.size()));
  for (std::size_t i = 0; i < v.elements.size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = v.elements[i].si();
  }
  return out;
}

Eigen::Vector3d si_vector3(const LowerState& s, const ast::Vector& v) {
  assert_checked(v.elements.size() == 3, s, v.range, "a vector of 3");
  return si_vector(v);
}

Eigen::VectorXd si_joint_vector(const LowerState& s, const ast::Vector& v) {
  assert_checked(static_cast<int>(v.elements.size()) == s.arm.dof(), s, v.range,
                 "a joint vector of the robot's size");
  return si_vector(v);
}

Eigen::MatrixXd si_gain(const LowerState& s, const ast::Gain& g, int n) {
  switch (g.kind) {
    case ast::Gain::Kind::kScalar:
      return g.scalar.si() * Eigen::MatrixXd::Identity(n, n);
    case ast::Gain::Kind::kDiag: {
      if (static_cast<int>(g.diag.size()) != n) break;
      Eigen::VectorXd d(n);
      for (int i = 0; i < n; ++i) d[i] = g.diag[i].si();
      return d.asDiagonal();
    }
    case ast::Gain::Kind::kMatrix: {
      if (static_cast<int>(g.matrix.rows.size()) != n) break;
      Eigen::MatrixXd m(n, n);
      for (int r = 0; r < n; ++r) {
        const ast::Vector& row = g.matrix.rows[r];
        assert_checked(static_cast<int>(row.elements.size()) == n, s, row.range,
                       "a square gain");
        for (int c = 0; c < n; ++c) m(r, c) = row.elements[c].si();
      }
      return m;
    }
  }
  unchecked(s, g.range, "a gain of the place's size");
}

Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The frame a name refers to: a model frame, or `tip` for the tip frame.
int frame_index(const LowerState& s, const ast::Name& frame, int checked) {
  if (checked >= 0) return checked;
  if (auto index = s.arm.find_frame(frame.text)) return *index;
  if (frame.text == "tip" && s.arm.tip_frame >= 0) return s.arm.tip_frame;
  unchecked(s, frame.range, fmt::format("the frame '{}'", frame.text));
}

ir::SceneObject lower_shape(const LowerState& s, const ast::Shape& shape) {
  ir::SceneObject o;
  o.name = shape.name.text;
  o.loc = loc(s, shape.range);
  switch (shape.kind) {
    case ast::ShapeKind::kSphere:
      o.shape = ir::ObjectShape::kSphere;
      break;
    case ast::ShapeKind::kBox:
      o.shape = ir::ObjectShape::kBox;
      break;
    case ast::ShapeKind::kCylinder:
      o.shape = ir::ObjectShape::kCylinder;
      break;
  }
  Eigen::Vector3d at = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> axis;
  for (const ast::ShapeProperty& p : shape.properties) {
    if (p.key == "at" && p.vector) at = si_vector3(s, *p.vector);
    if (p.key == "rpy" && p.vector) rpy = si_vector3(s, *p.vector);
    if (p.key == "axis" && p.vector) axis = si_vector3(s, *p.vector);
    if (p.key == "size" && p.vector) o.size = si_vector3(s, *p.vector);
    if (p.key == "radius" && p.quantity) o.radius = p.quantity->si();
    if (p.key == "length" && p.quantity) o.length = p.quantity->si();
  }
  o.pose = Eigen::Isometry3d::Identity();
  o.pose.translation() = at;
  o.pose.linear() = rpy_matrix(rpy);
  if (axis) {
    assert_checked(axis->norm() != 0.0, s, shape.range, "a nonzero axis");
    o.pose.linear() = Eigen::Quaterniond::FromTwoVectors(
                          Eigen::Vector3d::UnitZ(), axis->normalized())
                          .toRotationMatrix();
  }
  return o;
}

// Gives each term a unique name: the second "goal_tip" becomes "goal_tip_2".
std::string unique_name(std::set<std::string>& used, const std::string& base) {
  std::string name = base;
  for (int k = 2; !used.insert(name).second; ++k) {
    name = fmt::format("{}_{}", base, k);
  }
  return name;
}

// ---- Expressions ----

class ExprLowering {
 public:
  ExprLowering(const LowerState& s, ir::TaskMap& map)
      : s_(s), map_(map), b_(map.expr) {}

  ir::NodeId lower(const ast::Expr& e) {
    switch (e.kind) {
      case ast::ExprKind::kNumber:
        return b_.constant(e.number * ast::unit_to_si(e.unit));
      case ast::ExprKind::kName:
        if (e.text == "pi") return b_.constant(M_PI);
        unchecked(s_, e.range, fmt::format("the variable '{}'", e.text));
      case ast::ExprKind::kIndex: {
        const ast::Expr& base = e.args[0];
        const ast::Expr& index = e.args[1];
        assert_checked(base.kind == ast::ExprKind::kName && base.text == "q" &&
                           index.kind == ast::ExprKind::kNumber &&
                           index.number == std::floor(index.number) &&
                           index.number >= 0 && index.number < s_.arm.dof(),
                       s_, e.range, "an index of q in range");
        const int i = static_cast<int>(index.number);
        return b_.variable(fmt::format("q[{}]", i), joints_input(), i);
      }
      case ast::ExprKind::kMember: {
        const ast::Expr& base = e.args[0];
        const int component = e.text == "x"   ? 0
                              : e.text == "y" ? 1
                              : e.text == "z" ? 2
                                              : -1;
        assert_checked(base.kind == ast::ExprKind::kName && component >= 0, s_,
                       e.range, "FRAME.x, .y or .z");
        const int frame = frame_index(s_, ast::Name{base.text, base.range}, -1);
        return b_.variable(fmt::format("{}.{}", base.text, e.text),
                           point_input(base.text, frame), component);
      }
      case ast::ExprKind::kCall: {
        ir::Op op{};
        assert_checked(ir::function_op(e.text, &op) &&
                           static_cast<int>(e.args.size()) == ir::arity(op),
                       s_, e.name_range, "a known function and its arguments");
        const ir::NodeId a = lower(e.args[0]);
        if (ir::arity(op) == 1) return b_.unary(op, a);
        return b_.binary(op, a, lower(e.args[1]));
      }
      case ast::ExprKind::kUnary: {
        const ir::NodeId a = lower(e.args[0]);
        return e.op == '-' ? b_.neg(a) : a;
      }
      case ast::ExprKind::kBinary: {
        const ir::NodeId a = lower(e.args[0]);
        const ir::NodeId b = lower(e.args[1]);
        switch (e.op) {
          case '+':
            return b_.add(a, b);
          case '-':
            return b_.sub(a, b);
          case '*':
            return b_.mul(a, b);
          case '/':
            return b_.div(a, b);
          case '^':
            return b_.pow(a, b);
          default:
            break;
        }
        unchecked(s_, e.range, fmt::format("the operator '{}'", e.op));
      }
    }
    unchecked(s_, e.range, "the expression kind");
  }

 private:
  int joints_input() {
    if (joints_ < 0) {
      ir::TaskMap in;
      in.kind = ir::MapKind::kJoints;
      for (int j = 0; j < s_.arm.dof(); ++j) in.joints.push_back(j);
      joints_ = add_input(std::move(in));
    }
    return joints_;
  }
  int point_input(const std::string& name, int frame) {
    auto it = points_.find(name);
    if (it != points_.end()) return it->second;
    ir::TaskMap in;
    in.kind = ir::MapKind::kPoint;
    in.frame = name;
    in.frame_index = frame;
    const int index = add_input(std::move(in));
    points_.emplace(name, index);
    return index;
  }
  int add_input(ir::TaskMap in) {
    map_.inputs.push_back(std::move(in));
    return static_cast<int>(map_.inputs.size()) - 1;
  }

  const LowerState& s_;
  ir::TaskMap& map_;
  ir::ExprBuilder b_;
  int joints_ = -1;
  std::map<std::string, int> points_;
};

// ---- Passes ----

// One `expect` statement; sema has checked its words, sizes and units.
ir::Expectation lower_expectation(const LowerState& s, const ast::Expect& x) {
  using Kind = ast::Expect::Kind;
  ir::Expectation e;
  e.loc = loc(s, x.range);
  e.text = s.c.sources.statement_text(x.range);
  auto count = [](const ast::Quantity& q) {
    return static_cast<int>(std::lround(std::min(q.si(), 2e9)));
  };
  switch (x.kind) {
    case Kind::kConverged:
      e.kind = ir::ExpectKind::kConverged;
      e.within = x.within ? x.within->si() : 0.0;
      e.tolerance = x.tolerance ? x.tolerance->si() : kDefaultTolerance;
      // A length and an angle, in either order (sema checked the units).
      if (x.second_tolerance) {
        const bool angle_first =
            x.tolerance->dimension() == ast::Dimension::kAngle;
        e.tolerance =
            angle_first ? x.second_tolerance->si() : x.tolerance->si();
        e.angle_tolerance =
            angle_first ? x.tolerance->si() : x.second_tolerance->si();
      }
      break;
    case Kind::kNoCollision:
      e.kind = ir::ExpectKind::kNoCollision;
      break;
    case Kind::kStalled:
      e.kind = ir::ExpectKind::kStalled;
      if (x.word) e.stall_class = checked_word<ir::StallClass>(s, *x.word);
      break;
    case Kind::kEnergyNonincreasing:
      e.kind = ir::ExpectKind::kEnergyNonincreasing;
      e.tolerance = x.tolerance ? x.tolerance->si() : 0.0;  // 0: the default
      break;
    case Kind::kReplans:
      e.kind = ir::ExpectKind::kReplans;
      e.max_replans = count(*x.bound);
      break;
    case Kind::kStatus:
      e.kind = ir::ExpectKind::kStatus;
      e.status = checked_word<ir::RunStatus>(s, *x.word);
      break;
    case Kind::kFinalQNear:
      e.kind = ir::ExpectKind::kFinalQNear;
      e.q_near = si_joint_vector(s, *x.q);
      e.tolerance = x.tolerance->si();
      break;
    case Kind::kMaxTorque:
      e.kind = ir::ExpectKind::kMaxTorque;
      e.max_torque = x.bound->si();
      break;
    case Kind::kTube:
      e.kind = ir::ExpectKind::kTube;
      e.max_distance = x.bound->si();
      break;
    case Kind::kWithinLimits:
      e.kind = ir::ExpectKind::kWithinLimits;
      break;
    case Kind::kEstimate:
      e.kind = ir::ExpectKind::kEstimate;
      e.tolerance = x.tolerance->si();
      break;
    case Kind::kOutcome:
      e.kind = ir::ExpectKind::kOutcome;
      e.outcome = checked_word<ir::SequenceOutcome>(s, *x.word);
      break;
  }
  if (x.sampling) {
    e.random_starts = count(x.sampling->count);
    e.within_limits = x.sampling->within_limits;
    const std::string& seed = x.sampling->seed.text;  // digits (sema)
    std::from_chars(seed.data(), seed.data() + seed.size(), e.seed);
  }
  return e;
}

ir::Task build_task(const LowerState& s, const ast::TaskDecl& decl);

ir::PlantPayload lower_payload(const LowerState& s,
                               const ast::PlantPayload& payload);

// A step's `then` / `else`: its target's index (sema: a later step), or
// the end.
int step_target(const std::vector<std::string>& names,
                const std::optional<ast::Name>& target, int otherwise) {
  if (!target) return otherwise;
  const auto it = std::find(names.begin(), names.end(), target->text);
  return it == names.end() ? ir::kEndSequence
                           : static_cast<int>(it - names.begin());
}

ir::Sequence build_sequence(const LowerState& s,
                            const ast::SequenceDecl& decl) {
  ir::Sequence sequence;
  sequence.name = decl.name.text;
  sequence.loc = loc(s, decl.name.range);
  std::vector<std::string> names;
  for (const ast::SequenceStmt& stmt : decl.body) {
    if (const auto* step = std::get_if<ast::Step>(&stmt))
      names.push_back(step->task.text);
  }
  for (const ast::SequenceStmt& stmt : decl.body) {
    const auto* x = std::get_if<ast::Step>(&stmt);
    if (!x) continue;
    ir::Step step;
    step.name = x->task.text;
    for (std::size_t i = 0; i < s.tasks.size(); ++i) {
      if (s.tasks[i]->name.text == step.name) step.task = static_cast<int>(i);
    }
    assert_checked(step.task >= 0, s, x->task.range, "a known task");
    if (x->grasp) {
      step.grasp = lower_payload(s, x->grasp->payload);
      step.known = x->grasp->known;
    }
    step.release = x->release;
    if (x->until) {
      using Kind = ast::StepCriterion::Kind;
      switch (x->until->kind) {
        case Kind::kConverged:
          step.until = ir::StepCriterion::kConverged;
          break;
        case Kind::kTime:
          step.until = ir::StepCriterion::kTime;
          break;
        case Kind::kStalled:
          step.until = ir::StepCriterion::kStalled;
          break;
      }
      if (x->until->time) step.time = x->until->time->si();
      if (x->until->stall_class)
        step.stall_class =
            checked_word<ir::StallClass>(s, *x->until->stall_class);
    }
    step.next = step_target(names, x->then, ir::kNextStep);
    step.on_failure = step_target(names, x->otherwise, ir::kEndSequence);
    step.loc = loc(s, x->range);
    sequence.steps.push_back(std::move(step));
  }
  for (const ast::SequenceStmt& stmt : decl.body) {
    const auto* x = std::get_if<ast::Expect>(&stmt);
    if (!x) continue;
    ir::Expectation e = lower_expectation(s, *x);
    if (x->step) {
      const auto it = std::find(names.begin(), names.end(), x->step->text);
      e.step = static_cast<int>(it - names.begin());
    }
    sequence.expectations.push_back(std::move(e));
  }
  return sequence;
}

void pass_build(LowerState& s) {
  const Compilation& c = s.c;
  ir::Program& p = s.program;
  p.source = c.sources.size() > 0 ? c.sources.file(0).name : "";
  ir::RobotRef& r = p.robot;
  if (c.robot_decl) {
    r.source = ir::RobotSource::kDh;
    r.name = c.robot_decl->name.text;
    r.loc = loc(s, c.robot_decl->range);
    r.dh = c.dh_table;
  } else {
    r.source = is_builtin_robot(c.robot_source) ? ir::RobotSource::kBuiltin
                                                : ir::RobotSource::kUrdf;
    r.name = c.robot_source;
  }
  if (c.use_robot) {
    r.loc = loc(s, c.use_robot->range);
    if (c.use_robot->tip) r.tip = c.use_robot->tip->text;
    r.base_pose = c.base_pose;
    if (c.use_robot->acceleration) {
      for (const ast::Quantity& a : c.use_robot->acceleration->elements)
        r.acceleration_limits.push_back(a.si());
    }
  }
  r.dof = s.arm.dof();
  for (const Joint& j : s.arm.joints) r.joint_names.push_back(j.name);

  for (const ast::SceneDecl* decl : c.scenes) {
    ir::Scene scene;
    scene.name = decl->name.text;
    scene.loc = loc(s, decl->range);
    for (const ast::Shape& shape : decl->objects) {
      scene.objects.push_back(lower_shape(s, shape));
    }
    p.scenes.push_back(std::move(scene));
  }

  for (const ast::TaskDecl* decl : s.tasks) {
    p.tasks.push_back(build_task(s, *decl));
  }
  for (const ast::SequenceDecl* decl : s.sequences) {
    p.sequences.push_back(build_sequence(s, *decl));
  }
}

// The statements that become terms (pass `terms`) and those that set the
// task up (pass `build`): each pass takes one group and skips the other, and
// a statement kind in neither group fails to compile.
template <class T, class... Ts>
concept OneOf = (std::same_as<T, Ts> || ...);
template <class T>
concept TermStmt =
    OneOf<T, ast::JointGoal, ast::PointGoal, ast::Orient, ast::Follow,
          ast::Avoid, ast::LimitsBarrier, ast::Potential>;
template <class T>
concept SettingStmt =
    OneOf<T, ast::SceneRef, ast::Start, ast::Damping, ast::GravityMode,
          ast::PlantPayload, ast::PlantFeature, ast::OnStall, ast::OnLimit,
          ast::Expect>;

ir::PlantPayload lower_payload(const LowerState& s,
                               const ast::PlantPayload& payload) {
  ir::PlantPayload plant;
  plant.mass = payload.mass.si();
  if (payload.com) {
    for (int i = 0; i < 3; ++i) plant.com[i] = payload.com->elements[i].si();
  }
  if (payload.inertia) plant.inertia = si_gain(s, *payload.inertia, 3);
  plant.loc = loc(s, payload.range);
  return plant;
}

ir::ReplanSettings lower_on_stall(const LowerState& s,
                                  const ast::OnStall& stall) {
  ir::ReplanSettings replan;
  replan.enabled = true;
  replan.planner = stall.planner.text.empty()
                       ? kDefaultPlanner
                       : checked_word<ir::Planner>(s, stall.planner);
  replan.time = stall.within ? stall.within->si() : kDefaultReplanTime;
  replan.attempts = stall.attempts
                        ? static_cast<int>(std::lround(stall.attempts->si()))
                        : kDefaultReplanAttempts;
  replan.ahead = stall.ahead;
  replan.loc = loc(s, stall.range);
  return replan;
}

ir::Task build_task(const LowerState& s, const ast::TaskDecl& decl) {
  const int dof = s.arm.dof();
  ir::Task t;
  t.name = decl.name.text;
  t.loc = loc(s, decl.name.range);
  t.start = Eigen::VectorXd::Zero(dof);
  t.damping = Eigen::MatrixXd::Zero(dof, dof);
  for (const ast::TaskStmt& stmt : decl.body) {
    std::visit(
        overloaded{
            [&](const ast::SceneRef& ref) {
              t.scene = ref.scene.text;
              const auto& scenes = s.program.scenes;
              auto it = std::find_if(
                  scenes.begin(), scenes.end(),
                  [&](const ir::Scene& sc) { return sc.name == t.scene; });
              assert_checked(it != scenes.end(), s, ref.scene.range,
                             "a known scene");
              t.objects = it->objects;
            },
            [&](const ast::Start& start) {
              t.start = si_joint_vector(s, start.q);
            },
            [&](const ast::Damping& damping) {
              t.damping = si_gain(s, damping.gain, dof);
              t.damping_loc = loc(s, damping.range);
            },
            [&](const ast::GravityMode& gravity) {
              t.gravity = gravity.adaptive     ? ir::GravityMode::kAdaptive
                          : gravity.compensate ? ir::GravityMode::kCompensate
                                               : ir::GravityMode::kNone;
              if (gravity.rate) t.adaptation.rate = gravity.rate->si();
              if (gravity.identify)
                t.adaptation.identification_rate = gravity.identify->si();
              if (gravity.bound) t.adaptation.mass_bound = gravity.bound->si();
              t.adaptation.loc = loc(s, gravity.range);
            },
            [&](const ast::PlantPayload& payload) {
              t.plant_payload = lower_payload(s, payload);
            },
            [&](const ast::PlantFeature& feature) {
              (feature.kind == ast::PlantFeature::Kind::kStops
                   ? t.plant_stops
                   : t.plant_friction) = loc(s, feature.range);
            },
            [&](const ast::OnStall& stall) {
              t.replan = lower_on_stall(s, stall);
            },
            [&](const ast::OnLimit& on_limit) {
              t.on_limit = checked_word<ir::LimitAction>(s, on_limit.action);
              t.on_limit_loc = loc(s, on_limit.range);
            },
            [&](const ast::Expect& expect) {
              t.expectations.push_back(lower_expectation(s, expect));
            },
            [](const TermStmt auto&) {},  // pass `terms`
        },
        stmt);
  }
  return t;
}

// ---- The terms, one per goal, orient, avoid, limits or potential ----

void lower_term(const LowerState& s, const ir::Task&,
                const ast::JointGoal& goal, ir::Term& term) {
  const int dof = s.arm.dof();
  term.name = "goal_q";
  term.statement = "goal";
  term.loc = loc(s, goal.range);
  term.map.kind = ir::MapKind::kJoints;
  for (int j = 0; j < dof; ++j) term.map.joints.push_back(j);
  term.potential.kind = ir::PotentialKind::kQuadratic;
  term.potential.target = si_joint_vector(s, goal.q);
  term.potential.stiffness = si_gain(s, goal.stiffness, dof);
}

// A point on the arm (`tip`, `link4`, `point on LINK offset [...]`) as the
// task map of a point goal or a curve to follow.
void lower_point_map(const LowerState& s, const ast::PointRef& point,
                     ir::TaskMap& map) {
  map.kind = ir::MapKind::kPoint;
  map.frame = point.frame.text;
  map.frame_index = frame_index(s, point.frame, point.frame_index);
  if (point.offset) map.offset = si_vector3(s, *point.offset);
}

void lower_term(const LowerState& s, const ir::Task&,
                const ast::PointGoal& goal, ir::Term& term) {
  term.name = "goal_" + goal.point.frame.text;
  term.statement = "goal";
  term.loc = loc(s, goal.range);
  lower_point_map(s, goal.point, term.map);
  term.potential.kind = ir::PotentialKind::kQuadratic;
  term.potential.target = si_vector3(s, goal.target);
  term.potential.stiffness = si_gain(s, goal.stiffness, 3);
}

void lower_term(const LowerState& s, const ir::Task&, const ast::Orient& orient,
                ir::Term& term) {
  term.name = "orient_" + orient.frame.text;
  term.statement = "orient";
  term.loc = loc(s, orient.range);
  term.map.kind = ir::MapKind::kOrientation;
  term.map.frame = orient.frame.text;
  term.map.frame_index = frame_index(s, orient.frame, orient.frame_index);
  term.potential.kind = ir::PotentialKind::kOrientation;
  term.potential.target_rotation = rpy_matrix(si_vector3(s, orient.rpy));
  term.potential.rotation_stiffness = si_gain(s, orient.stiffness, 3);
}

// The curve through the points, sampled (natmo::sample_curve); its end is
// the target, so that the goal monitor and `expect converged` see a point
// goal there.
void lower_term(const LowerState& s, const ir::Task&, const ast::Follow& follow,
                ir::Term& term) {
  term.name = "follow_" + follow.point.frame.text;
  term.statement = "follow";
  term.loc = loc(s, follow.range);
  lower_point_map(s, follow.point, term.map);
  ir::Potential& p = term.potential;
  p.kind = ir::PotentialKind::kCurve;
  const auto n = static_cast<Eigen::Index>(follow.curve.rows.size());
  p.curve_points.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    p.curve_points.row(i) = si_vector3(s, follow.curve.rows[i]).transpose();
  }
  p.curve = natmo::sample_curve(p.curve_points);
  p.curve_arc = natmo::curve_arc_lengths(p.curve);
  p.curve_radius = natmo::curve_min_radius(p.curve);
  p.target = p.curve_points.row(n - 1).transpose();
  p.tube_stiffness = follow.stiffness.si();
  p.pull = follow.pull.si();
}

void lower_term(const LowerState& s, const ir::Task& t, const ast::Avoid& avoid,
                ir::Term& term) {
  term.name =
      "avoid_" + (avoid.whole_scene ? std::string("scene") : avoid.target.text);
  term.statement = "avoid";
  term.loc = loc(s, avoid.range);
  term.map.kind = ir::MapKind::kDistance;
  term.map.collision = ir::kAll;
  term.map.object = ir::kAll;
  if (!avoid.whole_scene) {
    for (std::size_t i = 0; i < t.objects.size(); ++i) {
      if (t.objects[i].name == avoid.target.text) {
        term.map.object = static_cast<int>(i);
        term.map.object_name = t.objects[i].name;
      }
    }
    assert_checked(term.map.object != ir::kAll, s, avoid.target.range,
                   "an object of the task's scene");
  }
  term.potential.kind = ir::PotentialKind::kFiras;
  term.potential.eta = avoid.gain.si();
  term.potential.rho0 = avoid.influence.si();
}

void lower_term(const LowerState& s, const ir::Task&,
                const ast::LimitsBarrier& limits, ir::Term& term) {
  term.name = "limits";
  term.statement = "limits";
  term.loc = loc(s, limits.range);
  term.map.kind = ir::MapKind::kJoints;
  for (int j = 0; j < s.arm.dof(); ++j) term.map.joints.push_back(j);
  term.potential.kind = ir::PotentialKind::kBarrier;
  term.potential.margin = limits.margin.si();
  term.potential.gain = limits.gain.si();
}

void lower_term(const LowerState& s, const ir::Task&,
                const ast::Potential& potential, ir::Term& term) {
  term.name = potential.name.text;
  term.statement = "potential";
  term.loc = loc(s, potential.range);
  term.map.kind = ir::MapKind::kExpression;
  term.potential.kind = ir::PotentialKind::kExpression;
  ExprLowering lowering(s, term.map);
  const ir::NodeId root = lowering.lower(potential.body);
  term.map.expr.root = root;
}

void pass_terms(LowerState& s) {
  for (std::size_t ti = 0; ti < s.tasks.size(); ++ti) {
    const ast::TaskDecl& decl = *s.tasks[ti];
    ir::Task& t = s.program.tasks[ti];
    std::set<std::string> used;
    for (const ast::TaskStmt& stmt : decl.body) {
      std::visit(overloaded{
                     [&](const TermStmt auto& statement) {
                       ir::Term term;
                       lower_term(s, t, statement, term);
                       term.name = unique_name(used, term.name);
                       t.terms.push_back(std::move(term));
                     },
                     [](const SettingStmt auto&) {},  // pass `build`
                 },
                 stmt);
    }
  }
}

void resolve_point(const ArmModel& arm, ir::TaskMap& map) {
  if (map.kind != ir::MapKind::kPoint &&
      map.kind != ir::MapKind::kOrientation) {
    return;
  }
  const Frame& frame = arm.frames.at(map.frame_index);
  map.body = frame.body;
  map.point = frame.placement * map.offset;
}

void pass_resolve(LowerState& s) {
  const ArmModel& arm = s.arm;
  for (ir::Task& t : s.program.tasks) {
    t.effort_limits.resize(arm.dof());
    for (int j = 0; j < arm.dof(); ++j) {
      t.effort_limits[j] = arm.joints[j].effort_limit;
    }
    for (ir::Term& term : t.terms) {
      resolve_point(arm, term.map);
      for (ir::TaskMap& in : term.map.inputs) resolve_point(arm, in);
      if (term.potential.kind == ir::PotentialKind::kBarrier) {
        const int n = static_cast<int>(term.map.joints.size());
        term.potential.lower.resize(n);
        term.potential.upper.resize(n);
        for (int i = 0; i < n; ++i) {
          const Joint& joint = arm.joints[term.map.joints[i]];
          term.potential.lower[i] = joint.lower;
          term.potential.upper[i] = joint.upper;
        }
      }
    }
  }
}

// Each avoid term stays one term, a selection of (robot sphere, scene
// object) pairs that the runtime expands when it builds the law; here it
// learns how many pairs it stands for on this arm, for the IR text, the
// analysis and the runtime's check that it runs on the same geometry.
void pass_avoid_pairs(LowerState& s) {
  const ArmModel& arm = s.arm;
  // The size of each primitive's sphere cover, computed once for all tasks.
  std::vector<int> cover_size(arm.collisions.size(), -1);
  for (ir::Task& t : s.program.tasks) {
    const int objects = static_cast<int>(t.objects.size());
    for (ir::Term& term : t.terms) {
      ir::TaskMap& map = term.map;
      if (!map.is_selection()) continue;
      std::vector<int> collisions, chosen;
      try {
        collisions = natmo::selected_collisions(arm, map);
        chosen = natmo::selected_objects(map, objects);
      } catch (const std::invalid_argument& e) {
        throw InternalError(
            fmt::format("{}: internal error: {}", term.loc.str(), e.what()));
      }
      int spheres = 0;
      for (int c : collisions) {
        if (cover_size[c] < 0) {
          cover_size[c] =
              static_cast<int>(natmo::sphere_cover(arm.collisions[c]).size());
        }
        spheres += cover_size[c];
      }
      map.pair_count = spheres * static_cast<int>(chosen.size());
      if (map.pair_count == 0) {
        t.notes.push_back(fmt::format(
            "{}: `avoid` has no effect: {}", term.loc.str(),
            chosen.empty()
                ? "the scene has no objects"
                : "the robot has no collision primitives on its moving links"));
      }
    }
  }
}

// A joint goal with `speed` becomes a pull-limited quadratic and the task's
// speed profile (ir::Potential::pull_limit, ir::SpeedProfile), at
// kSpeedLimitFraction of the joints' limits (v_j, a_j; v_j at most the
// written speed). The joints cruise as a straight-line move from the start
// does: each joint's speed is its share d_j of the largest common rate that
// keeps every joint within v_j, at least kSpeedFloorFraction of v_j. With
// m_j = M_jj (the smaller of start and goal), the pull limit
// F_j = kPullFraction a_j m_j starts each joint at about kPullFraction a_j
// from rest; each brakes at kPullFraction a_j and closes the last stretch at
// its natural rate sqrt(K_jj / m_j); the brake takes excess speed down at
// kBrakeRate through M(q) (see ir::SpeedProfile), decelerating at most at
// a_j.
// A task without `damping` gets D_jj = min(2 sqrt(K_jj m_j), F_j / (2 v_j)):
// critical near the goal, and light enough that the pull can reach the
// cruise speed v_j (the brake then holds it there).
void lower_speed(const LowerState& s, const ast::JointGoal& goal, int term,
                 ir::Task& t) {
  const ArmModel& arm = s.arm;
  const int n = arm.dof();
  ir::Potential& potential = t.terms[term].potential;
  const Eigen::VectorXd& target = potential.target;
  Eigen::VectorXd v, a;
  motion_limits(arm, t.start, kSpeedLimitFraction, v, a);
  if (goal.speed->value) {
    const double written = goal.speed->value->si();
    for (int j = 0; j < n; ++j) v[j] = std::min(v[j], written);
  }
  const Eigen::VectorXd d = (target - t.start).cwiseAbs();
  double rate = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    if (d[j] >= 1e-9) rate = std::min(rate, v[j] / d[j]);
  }
  ArmData data(arm);
  const Eigen::MatrixXd mass_start = mass_matrix(arm, data, t.start);
  const Eigen::MatrixXd mass_goal = mass_matrix(arm, data, target);
  const Eigen::VectorXd inertia =
      mass_start.diagonal().cwiseMin(mass_goal.diagonal());
  ir::SpeedProfile& profile = t.speed_profile;
  profile.term = term;
  profile.speed.resize(n);
  profile.deceleration.resize(n);
  profile.approach.resize(n);
  profile.brake_limit.resize(n);
  profile.rate = kBrakeRate;
  potential.pull_limit.resize(n);
  const bool derive_damping = !t.damping_loc.valid();
  for (int j = 0; j < n; ++j) {
    const double share_v = std::isfinite(rate) ? d[j] * rate : v[j];
    const double vj = std::max(share_v, kSpeedFloorFraction * v[j]);
    const double m = inertia[j];
    const double k = potential.stiffness(j, j);
    profile.speed[j] = vj;
    profile.deceleration[j] = kPullFraction * a[j];
    profile.approach[j] = std::sqrt(k / m);
    profile.brake_limit[j] = a[j];
    potential.pull_limit[j] = kPullFraction * a[j] * m;
    if (derive_damping) {
      t.damping(j, j) = std::min(2.0 * std::sqrt(k * m),
                                 potential.pull_limit[j] / (2.0 * vj));
    }
  }
  // The joints pull at once, and through the inertial coupling the pulls of
  // the others add to a joint's acceleration: scale them together so that
  // M^-1 F, all of them pulling towards the goal at the start and at the
  // goal, stays within kPullFraction a_j on every joint.
  Eigen::VectorXd pull(n);
  for (int j = 0; j < n; ++j)
    pull[j] = target[j] >= t.start[j] ? potential.pull_limit[j]
                                      : -potential.pull_limit[j];
  double scale = 1.0;
  for (const Eigen::MatrixXd* mass : {&mass_start, &mass_goal}) {
    const Eigen::VectorXd qdd = mass->ldlt().solve(pull);
    for (int j = 0; j < n; ++j) {
      const double budget = kPullFraction * a[j];
      if (std::abs(qdd[j]) > budget)
        scale = std::min(scale, budget / std::abs(qdd[j]));
    }
  }
  potential.pull_limit *= scale;
}

void pass_speed(LowerState& s) {
  for (std::size_t ti = 0; ti < s.tasks.size(); ++ti) {
    ir::Task& t = s.program.tasks[ti];
    int term = 0;
    for (const ast::TaskStmt& stmt : s.tasks[ti]->body) {
      std::visit(overloaded{
                     [&](const ast::JointGoal& goal) {
                       if (goal.speed) lower_speed(s, goal, term, t);
                       ++term;
                     },
                     [&](const TermStmt auto&) { ++term; },
                     [](const SettingStmt auto&) {},
                 },
                 stmt);
    }
  }
}

void pass_differentiate(LowerState& s) {
  for (ir::Task& t : s.program.tasks) {
    for (ir::Term& term : t.terms) {
      if (term.map.kind != ir::MapKind::kExpression) continue;
      ir::ExprBuilder b(term.map.expr);
      b.differentiate();
      b.compact();
    }
  }
}

void pass_validate(LowerState& s) {
  const std::vector<std::string> problems = ir::validate(s.program);
  if (problems.empty()) return;
  std::string message = "internal error: the lowered IR is invalid:";
  for (const std::string& p : problems) message += "\n  " + p;
  throw InternalError(message);
}

struct NamedPass {
  const char* name;
  Pass run;
};

constexpr NamedPass kPasses[] = {
    {"build", pass_build},
    {"terms", pass_terms},
    {"resolve", pass_resolve},
    {"speed", pass_speed},
    {"avoid_pairs", pass_avoid_pairs},
    {"differentiate", pass_differentiate},
    {"validate", pass_validate},
};

}  // namespace

const std::vector<std::string>& lowering_passes() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const NamedPass& p : kPasses) out.emplace_back(p.name);
    return out;
  }();
  return names;
}

bool is_lowering_pass(std::string_view name) {
  const auto& names = lowering_passes();
  return std::find(names.begin(), names.end(), name) != names.end();
}

ir::Program lower(const Compilation& compilation, const LowerOptions& options) {
  if (!compilation.checked) {
    throw LowerError(
        "lowering needs a checked compilation (run the checks first)");
  }
  if (compilation.diags.has_errors()) {
    throw LowerError(fmt::format("cannot lower: the checks found {} error(s)",
                                 compilation.diags.error_count()));
  }
  if (!compilation.arm) {
    throw LowerError("cannot lower: no robot (add `use robot NAME`)");
  }
  if (!options.stop_after.empty() && !is_lowering_pass(options.stop_after)) {
    std::string names;
    for (const std::string& n : lowering_passes())
      names += (names.empty() ? "" : ", ") + n;
    throw LowerError(fmt::format("unknown pass '{}'; the passes are: {}",
                                 options.stop_after, names));
  }
  LowerState state{compilation, *compilation.arm, {}, {}, {}};
  // A sequence named: every task (its steps index them) and it alone.
  const auto sequence = std::find_if(
      compilation.sequences.begin(), compilation.sequences.end(),
      [&](const ast::SequenceDecl* d) { return d->name.text == options.task; });
  const bool whole =
      options.task.empty() || sequence != compilation.sequences.end();
  for (const ast::TaskDecl* task : compilation.tasks) {
    if (whole || task->name.text == options.task) {
      state.tasks.push_back(task);
    }
  }
  for (const ast::SequenceDecl* decl : compilation.sequences) {
    if (options.task.empty() || decl->name.text == options.task)
      state.sequences.push_back(decl);
  }
  if (!options.task.empty() && state.tasks.empty()) {
    std::string names;
    for (const std::string& n : compilation.task_names()) {
      names += (names.empty() ? "" : ", ") + n;
    }
    throw LowerError(fmt::format("no task named '{}'; the tasks are: {}",
                                 options.task,
                                 names.empty() ? "(none)" : names));
  }
  for (const NamedPass& pass : kPasses) {
    pass.run(state);
    if (options.after_pass) options.after_pass(pass.name, state.program);
    if (options.stop_after == pass.name) break;
  }
  return std::move(state.program);
}

std::string dump_after(const Compilation& compilation, const std::string& pass,
                       const std::string& task) {
  LowerOptions options;
  options.task = task;
  options.stop_after = pass;
  if (pass.empty()) throw LowerError("--dump-after needs a pass name");
  return ir::to_text(lower(compilation, options));
}

}  // namespace natmo::compiler
