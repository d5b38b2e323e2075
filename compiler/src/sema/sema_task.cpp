// A task's statements, each against the robot and the task's scene.
#include <algorithm>
#include <cmath>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/broad_phase.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/scene_geometry.hpp"
#include "sema/checker.hpp"

namespace natmo::compiler::sema {

void Checker::check_task(ast::TaskDecl& task) {
  const std::string& name = task.name.text;
  TaskContext t(task, name);
  t.label = fmt::format("task '{}'", name);
  // The scene first: avoid statements before it still refer to it.
  for (const ast::TaskStmt& stmt : task.body) {
    if (const auto* ref = std::get_if<ast::SceneRef>(&stmt)) {
      if (!single(t, "scene", ref->range)) continue;
      t.scene = c_.find_scene(ref->scene.text);
      if (!t.scene) {
        d_.report(DK::kUnknownScene, ref->scene.range, ref->scene.text);
        std::vector<std::string> names;
        for (const ast::SceneDecl* s : c_.scenes) names.push_back(s->name.text);
        did_you_mean(ref->scene, names);
      }
    }
  }

  if (!c_.arm) {
    if (!c_.use_robot) {
      d_.report(DK::kNoRobot, task.name.range, name,
                join(builtin_robot_names()));
    }
    // Without a model nothing that depends on the robot can be checked.
    return;
  }
  for (ast::TaskStmt& stmt : task.body) {
    std::visit([&](auto& statement) { check_stmt(t, statement); }, stmt);
  }
  if (!task.find<ast::Start>()) {
    d_.report(DK::kMissingStart, task.name.range, name);
  }
  if (!t.has_terms) d_.report(DK::kNoTerms, task.name.range, name);
  if (!t.has_damping) d_.report(DK::kMissingDamping, task.name.range, name);
}

// Statements that a task has at most once: false (and an error) for a
// repeat.
bool Checker::single(TaskContext& t, const char* keyword,
                     const ast::SourceRange& range) {
  auto [it, inserted] = t.once.emplace(keyword, range);
  if (!inserted) {
    d_.report(DK::kDuplicateStatement, range, "task", t.name, keyword);
    d_.report(DK::kPreviousStatement, it->second, keyword);
  }
  return inserted;
}

// Checked before the other statements (check_task).
void Checker::check_stmt(TaskContext&, const ast::SceneRef&) {}

void Checker::check_stmt(TaskContext& t, const ast::Start& start) {
  if (!single(t, "start", start.range)) return;
  if (auto q = joint_vector(start.q, "start q")) {
    if (t.scene) check_start_collision(*q, *t.scene, start.q.range);
  }
}

void Checker::check_stmt(TaskContext& t, const ast::JointGoal& goal) {
  t.has_terms = true;
  joint_vector(goal.q, "goal q");
  const auto k = spd_gain(goal.stiffness, c_.arm->dof(),
                          "the stiffness of `goal q`", joints_reason());
  if (goal.speed) {
    check_speed(*goal.speed, k, goal.stiffness.range);
    t.has_damping = true;  // derived from the speed (pass `speed`)
  }
}

// speed = "speed" ( "limits" | quantity [ "/" UNIT ] ) ;
void Checker::check_speed(const ast::SpeedClause& speed,
                          const std::optional<Eigen::MatrixXd>& stiffness,
                          const ast::SourceRange& stiffness_range) {
  if (stiffness) {
    const Eigen::MatrixXd off =
        *stiffness - Eigen::MatrixXd(stiffness->diagonal().asDiagonal());
    if (off.cwiseAbs().maxCoeff() > 0.0)
      d_.report(DK::kSpeedNeedsDiagonalStiffness, stiffness_range);
  }
  if (!speed.value) return;
  const ast::Quantity& v = *speed.value;
  if (!quantity_ok(v, Dimension::kAngle, "the speed of `goal q`")) return;
  if (v.unit != ast::Unit::kNone && !speed.per_second) {
    d_.report(DK::kSpeedUnit, v.range, show(v));
    return;
  }
  positive(v, "the speed of `goal q`");
}

void Checker::check_stmt(TaskContext& t, ast::PointGoal& goal) {
  t.has_terms = true;
  const std::string label = fmt::format("`goal {}`", goal.point.frame.text);
  goal.point.frame_index = resolve_frame(goal.point.frame);
  if (goal.point.offset) {
    vector3(*goal.point.offset, Dimension::kLength, "the offset of " + label,
            "a position has 3");
  }
  vector3(goal.target, Dimension::kLength, "the target of " + label,
          "a position has 3");
  spd_gain(goal.stiffness, 3, "the stiffness of " + label,
           "a position goal has 3 coordinates (3x3)");
  if (goal.speed) {
    d_.report(DK::kSpeedNeedsJointGoal, goal.speed->range,
              fmt::format("a goal of {}", goal.point.frame.text));
  }
}

void Checker::check_stmt(TaskContext& t, ast::Orient& orient) {
  t.has_terms = true;
  const std::string label = fmt::format("`orient {}`", orient.frame.text);
  orient.frame_index = resolve_frame(orient.frame);
  vector3(orient.rpy, Dimension::kAngle, "the rpy of " + label,
          "roll, pitch, yaw are 3");
  spd_gain(orient.stiffness, 3, "the stiffness of " + label,
           "an orientation has 3 axes (3x3)");
}

// follow = "follow" point "along" matrix "stiffness" quantity
//          "pull" quantity ;
void Checker::check_stmt(TaskContext& t, ast::Follow& follow) {
  t.has_terms = true;
  const std::string& frame = follow.point.frame.text;
  const std::string label = fmt::format("`follow {}`", frame);
  follow.point.frame_index = resolve_frame(follow.point.frame);
  if (follow.point.offset) {
    vector3(*follow.point.offset, Dimension::kLength, "the offset of " + label,
            "a position has 3");
  }
  const std::vector<ast::Vector>& rows = follow.curve.rows;
  if (rows.size() < 2) {
    d_.report(DK::kCurveTooFewPoints, follow.curve.range, frame, rows.size());
  }
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  bool have_last = false;
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto p =
        vector3(rows[i], Dimension::kLength,
                fmt::format("point {} of the curve of {}", i + 1, label),
                "a point has 3 coordinates [x, y, z]");
    if (p && have_last && (*p - last).norm() == 0.0) {
      d_.report(DK::kCurveRepeatedPoint, rows[i].range, i + 1, frame, i);
    }
    have_last = p.has_value();
    if (p) last = *p;
  }
  const std::string stiffness = "the stiffness of " + label;
  if (quantity_ok(follow.stiffness, Dimension::kNone, stiffness)) {
    positive(follow.stiffness, stiffness);
  }
  const std::string pull = "the pull of " + label;
  if (quantity_ok(follow.pull, Dimension::kForce, pull)) {
    positive(follow.pull, pull);
  }
}

void Checker::check_stmt(TaskContext& t, const ast::Avoid& avoid) {
  check_avoid(avoid, t.scene, t.name);
}

void Checker::check_stmt(TaskContext& t, const ast::LimitsBarrier& limits) {
  if (!single(t, "limits", limits.range)) return;
  bool all_prismatic = true;
  for (const Joint& joint : c_.arm->joints) {
    all_prismatic = all_prismatic && joint.type == JointType::kPrismatic;
  }
  const char* what = "the limits margin";
  if (quantity_ok(limits.margin,
                  all_prismatic ? Dimension::kLength : Dimension::kAngle,
                  what)) {
    positive(limits.margin, what);
  }
  if (quantity_ok(limits.gain, Dimension::kNone, "the limits gain")) {
    positive(limits.gain, "the limits gain");
  }
}

void Checker::check_stmt(TaskContext& t, const ast::Potential& potential) {
  t.has_terms = true;
  define(t.potentials, "potential", potential.name);
  check_expr(potential.body, potential.name.text);
}

void Checker::check_stmt(TaskContext& t, const ast::Damping& damping) {
  if (!single(t, "damping", damping.range)) return;
  t.has_damping = true;
  const std::string what = "the damping of " + t.label;
  auto m = gain(damping.gain, c_.arm->dof(), what, joints_reason());
  if (!m) return;
  if (m->isZero(0.0)) {
    d_.report(DK::kZeroDamping, damping.gain.range, t.name);
  } else {
    spd(*m, what, damping.gain.range);
  }
}

void Checker::check_stmt(TaskContext& t, const ast::GravityMode& gravity) {
  if (!single(t, "gravity", gravity.range)) return;
  if (gravity.rate &&
      quantity_ok(*gravity.rate, Dimension::kNone, "the adaptation rate")) {
    positive(*gravity.rate, "the adaptation rate");
  }
  if (gravity.identify &&
      quantity_ok(*gravity.identify, Dimension::kNone,
                  "the identification rate") &&
      gravity.identify->si() < 0.0) {
    d_.report(DK::kNegative, gravity.identify->range, "the identification rate",
              show(*gravity.identify));
  }
  if (gravity.bound &&
      quantity_ok(*gravity.bound, Dimension::kMass, "the payload mass bound")) {
    positive(*gravity.bound, "the payload mass bound");
  }
}

void Checker::check_stmt(TaskContext& t, const ast::PlantPayload& payload) {
  if (!single(t, "plant payload", payload.range)) return;
  check_plant_payload(payload);
}

void Checker::check_stmt(TaskContext& t, const ast::PlantFeature& feature) {
  single(t,
         feature.kind == ast::PlantFeature::Kind::kStops ? "plant stops"
                                                         : "plant friction",
         feature.range);
}

void Checker::check_stmt(TaskContext& t, const ast::OnStall& stall) {
  if (!single(t, "on stall", stall.range)) return;
  check_on_stall(stall);
  if (stall.ahead) check_ahead(t, stall);
}

// `on stall replan ahead` checks the straight joint-space segment from the
// start to a full joint goal (natmo::full_joint_goal_term: one `goal q`, the
// task's only goal); any other goal has no such segment, and the runtime
// skips the check.
void Checker::check_ahead(const TaskContext& t, const ast::OnStall& stall) {
  const size_t joint_goals = t.task.find_all<ast::JointGoal>().size();
  const size_t other_goals = t.task.find_all<ast::PointGoal>().size() +
                             t.task.find_all<ast::Orient>().size() +
                             t.task.find_all<ast::Follow>().size();
  std::string why;
  if (joint_goals == 0 && other_goals == 0) {
    why = "it has no goal";
  } else if (other_goals > 0) {
    why = joint_goals == 0 ? "its goal is in task space"
                           : "it has task-space goals besides its joint goal";
  } else if (joint_goals > 1) {
    why = "it has more than one joint goal";
  }
  if (!why.empty()) {
    d_.report(DK::kAheadWithoutJointGoal, stall.range, t.name, why);
  }
}

void Checker::check_stmt(TaskContext& t, const ast::OnLimit& on_limit) {
  single(t, "on limit", on_limit.range);
}

void Checker::check_stmt(TaskContext& t, const ast::Expect& expect) {
  if (expect.kind == ast::Expect::Kind::kOutcome) {
    d_.report(DK::kOutcomeOutsideSequence, expect.range,
              c_.sources.statement_text(expect.range));
    return;
  }
  const ast::GravityMode* gravity = t.task.find<ast::GravityMode>();
  check_expect(expect, t.name, t.task.find<ast::OnStall>() != nullptr,
               gravity && gravity->adaptive);
  if (expect.kind == ast::Expect::Kind::kConverged) {
    check_goal_tolerances(t, expect);
  }
  if (expect.kind == ast::Expect::Kind::kTube &&
      t.task.find<ast::Follow>() == nullptr) {
    d_.report(DK::kTubeWithoutFollow, expect.range,
              c_.sources.statement_text(expect.range), t.name);
  }
}

// The plant's payload is rigidly attached to the tip body (the simulator's
// with_payload), so the tip must move; its inertia, when given, is a
// physical one: symmetric positive definite.
void Checker::check_plant_payload(const ast::PlantPayload& payload) {
  const std::string what = "the payload mass";
  if (quantity_ok(payload.mass, Dimension::kMass, what)) {
    positive(payload.mass, what);
  }
  if (payload.com) {
    vector3(*payload.com, Dimension::kLength, "the payload's centre of mass",
            "a position has 3");
  }
  if (payload.inertia) {
    const std::string inertia_what = "the payload inertia";
    if (auto m = gain(*payload.inertia, 3, inertia_what, "an inertia is 3x3")) {
      spd(*m, inertia_what, payload.inertia->range);
    }
  }
  const ArmModel& arm = *c_.arm;
  const bool tip_moves = arm.tip_frame >= 0 &&
                         arm.tip_frame < static_cast<int>(arm.frames.size()) &&
                         arm.frames[arm.tip_frame].body >= 0;
  if (!tip_moves) {
    const std::string tip =
        arm.tip_frame >= 0 &&
                arm.tip_frame < static_cast<int>(arm.frames.size())
            ? arm.frames[arm.tip_frame].name
            : arm.tip_link;
    d_.report(DK::kPayloadOnFixedBase, payload.range, tip, c_.robot_name,
              c_.robot_name);
  }
}

void Checker::check_on_stall(const ast::OnStall& stall) {
  if (!stall.planner.text.empty() &&
      !parse_enum<ir::Planner>(stall.planner.text)) {
    const std::vector<std::string> planners = enum_names<ir::Planner>();
    d_.report(DK::kUnknownPlanner, stall.planner.range, stall.planner.text,
              join(planners));
    did_you_mean(stall.planner, planners);
  }
  if (stall.within && quantity_ok(*stall.within, Dimension::kTime,
                                  "the planning time of `on stall`")) {
    time_limit(*stall.within, "the planning time of `on stall`");
  }
  if (stall.attempts && quantity_ok(*stall.attempts, Dimension::kNone,
                                    "the number of attempts")) {
    if (positive(*stall.attempts, "the number of attempts")) {
      whole(*stall.attempts, "the number of attempts");
    }
  }
}

int Checker::resolve_frame(const ast::Name& frame) {
  if (auto index = c_.arm->find_frame(frame.text)) return *index;
  if (frame.text == "tip") return c_.arm->tip_frame;
  d_.report(DK::kUnknownFrame, frame.range, c_.robot_name, frame.text);
  did_you_mean(frame, frame_names());
  return -1;
}

void Checker::check_avoid(const ast::Avoid& avoid, const ast::SceneDecl* scene,
                          const std::string& task) {
  if (scene && c_.arm) {
    const auto moving = std::count_if(
        c_.arm->collisions.begin(), c_.arm->collisions.end(),
        [](const CollisionShape& shape) { return shape.body >= 0; });
    auto objects = scene_objects_.find(scene->name.text);
    const bool no_objects =
        avoid.whole_scene &&
        (objects == scene_objects_.end() || objects->second.empty());
    if (moving == 0) {
      d_.report(DK::kAvoidSelectsNoPair, avoid.range, avoid.target.text,
                fmt::format(
                    "robot '{}' has no collision geometry on its moving links",
                    c_.robot_name));
    } else if (no_objects) {
      d_.report(DK::kAvoidSelectsNoPair, avoid.range, avoid.target.text,
                fmt::format("scene '{}' has no objects", scene->name.text));
    }
  }
  if (!scene) {
    d_.report(DK::kNoSceneToAvoid, avoid.target.range, avoid.target.text, task);
  } else if (!avoid.whole_scene) {
    bool found = false;
    std::vector<std::string> names;
    for (const ast::Shape& shape : scene->objects) {
      found = found || shape.name.text == avoid.target.text;
      names.push_back(shape.name.text);
    }
    if (!found) {
      d_.report(DK::kUnknownSceneObject, avoid.target.range, scene->name.text,
                avoid.target.text);
      did_you_mean(avoid.target, names);
    }
  }
  if (quantity_ok(avoid.influence, Dimension::kLength,
                  "the influence distance")) {
    positive(avoid.influence, "the influence distance");
  }
  if (quantity_ok(avoid.gain, Dimension::kNone, "the avoidance gain")) {
    positive(avoid.gain, "the avoidance gain");
  }
}

// Exact tests of each collision primitive of a moving body at the start
// (spheres, boxes, cylinders, capsules) against each checked object of the
// scene, with the runtime's signed distances (natmo::distance: closed forms
// for spheres, FCL otherwise); reports the deepest overlap. The fixed base
// is skipped: it stands on the scene (a table, a floor) and no motion can
// change that.
void Checker::check_start_collision(const Eigen::VectorXd& q,
                                    const ast::SceneDecl& scene,
                                    const ast::SourceRange& range) {
  const ArmModel& arm = *c_.arm;
  auto it = scene_objects_.find(scene.name.text);
  if (it == scene_objects_.end() || it->second.empty()) return;
  std::vector<Solid> solids;
  for (const SceneObject& object : it->second) solids.push_back(object.solid);
  const Penetration worst = deepest_penetration(arm, solids, q);
  if (worst.collision >= 0) {
    d_.report(DK::kStartInCollision, range,
              arm.collisions[worst.collision].link,
              it->second[worst.object].shape->name.text,
              fmt::format("{:.3g}", worst.depth));
  }
}

}  // namespace natmo::compiler::sema
