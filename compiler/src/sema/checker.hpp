// The semantic checker: one class, its members defined by topic in the
// sema_*.cpp files beside this header. Order of a run: names and
// definitions, the robot (it decides sizes and units of joint vectors), the
// scenes, then each task. A failed check reports and the checking goes on
// with the next independent value, so that one run lists every mistake.
// The robot and scene files were loaded before, by the driver's resolve
// step (resolve_inputs); the checker turns what it found into diagnostics.
#pragma once

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "natmo/compiler/compilation.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/robots.hpp"

namespace natmo::compiler::sema {

using ast::Dimension;
using DK = DiagnosticKind;

inline std::string show(const ast::Quantity& q) {
  if (q.unit == ast::Unit::kNone) return q.text;
  return q.text + " " + ast::unit_name(q.unit);
}

inline std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& word : words) {
    if (!out.empty()) out += ", ";
    out += word;
  }
  return out;
}

inline std::string number(double value) { return fmt::format("{:.6g}", value); }

inline Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A checked scene object in SI units, for the start-in-collision test.
struct SceneObject {
  const ast::Shape* shape = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box edges
  double radius = 0.0, length = 0.0;
  Solid solid;  // the same object for the runtime's distance functions
};

class Checker {
 public:
  explicit Checker(Compilation& c) : c_(c), d_(c.diags) {}

  void run();

 private:
  // What one task's statements share while they are checked.
  struct TaskContext {
    TaskContext(ast::TaskDecl& task, const std::string& name)
        : task(task), name(name) {}
    ast::TaskDecl& task;
    const std::string& name;
    const ast::SceneDecl* scene = nullptr;
    std::string label;                             // "task 'NAME'"
    std::map<std::string, ast::SourceRange> once;  // statements given once
    std::map<std::string, ast::SourceRange> potentials;
    bool has_terms = false;
    bool has_damping = false;
  };

  // ---- Definitions (sema_definitions.cpp) ----
  void collect_definitions();
  bool define(std::map<std::string, ast::SourceRange>& table, const char* what,
              const ast::Name& name);
  void did_you_mean(const ast::Name& name,
                    const std::vector<std::string>& candidates);
  std::vector<std::string> frame_names() const;

  // ---- The robot (sema_robot.cpp) ----
  void resolve_robot();
  void use_loaded_robot(const ast::UseRobot& use);
  void set_acceleration_limits(const ast::UseRobot& use);
  void set_base_pose(const ast::UseRobot& use);
  // Warnings for moving links without collision geometry, when a scene is
  // there to meet them.
  void check_collision_geometry();
  void set_tip(const ast::Name& tip);
  void build_dh_robot(const ast::RobotDecl& decl);
  bool robot_setting(const ast::RobotSetting& setting, DhTable& table);
  bool dh_row(const ast::DhJoint& joint, DhRow& row);
  bool inertia(const ast::LinkProperty& p, Eigen::Matrix3d& out);

  // ---- Values and units (sema_values.cpp) ----
  bool quantity_ok(const ast::Quantity& q, Dimension expected,
                   const std::string& what);
  bool positive(const ast::Quantity& q, const std::string& what);
  // Positive and at most kMaxSimulatedTime.
  bool time_limit(const ast::Quantity& q, const std::string& what);
  bool whole(const ast::Quantity& q, const std::string& what);
  std::optional<Eigen::Vector3d> vector3(const ast::Vector& v, Dimension dim,
                                         const std::string& what,
                                         const std::string& reason);
  Dimension joint_dimension(int i) const;
  std::string joints_reason() const;
  std::optional<Eigen::VectorXd> joint_vector(const ast::Vector& v,
                                              const std::string& what);
  std::optional<Eigen::MatrixXd> matrix(const ast::Matrix& m, int n,
                                        const std::string& what,
                                        const std::string& reason);
  std::optional<Eigen::MatrixXd> gain(const ast::Gain& g, int n,
                                      const std::string& what,
                                      const std::string& reason);
  bool spd(const Eigen::MatrixXd& m, const std::string& what,
           const ast::SourceRange& range);
  std::optional<Eigen::MatrixXd> spd_gain(const ast::Gain& g, int n,
                                          const std::string& what,
                                          const std::string& reason);

  // ---- Shapes and scenes (sema_scene.cpp) ----
  bool shape_ok(const ast::Shape& shape, SceneObject& object);
  void check_scene(ast::SceneDecl& scene);

  // ---- Sequences (sema_sequence.cpp) ----
  void check_sequence(const ast::SequenceDecl& sequence);
  void check_step_target(const ast::SequenceDecl& sequence,
                         const ast::Step& step, const ast::Name& target,
                         const char* end_word);
  bool task_adapts(const std::string& task) const;

  // ---- Tasks (sema_task.cpp) ----
  void check_task(ast::TaskDecl& task);
  bool single(TaskContext& t, const char* keyword,
              const ast::SourceRange& range);
  void check_stmt(TaskContext& t, const ast::SceneRef& ref);
  void check_stmt(TaskContext& t, const ast::Start& start);
  void check_stmt(TaskContext& t, const ast::JointGoal& goal);
  void check_speed(const ast::SpeedClause& speed,
                   const std::optional<Eigen::MatrixXd>& stiffness,
                   const ast::SourceRange& stiffness_range);
  void check_stmt(TaskContext& t, ast::PointGoal& goal);
  void check_stmt(TaskContext& t, ast::Orient& orient);
  void check_stmt(TaskContext& t, ast::Follow& follow);
  void check_stmt(TaskContext& t, const ast::Avoid& avoid);
  void check_stmt(TaskContext& t, const ast::LimitsBarrier& limits);
  void check_stmt(TaskContext& t, const ast::Potential& potential);
  void check_stmt(TaskContext& t, const ast::Damping& damping);
  void check_stmt(TaskContext& t, const ast::GravityMode& gravity);
  void check_stmt(TaskContext& t, const ast::PlantPayload& payload);
  void check_stmt(TaskContext& t, const ast::PlantFeature& feature);
  void check_stmt(TaskContext& t, const ast::OnStall& stall);
  void check_stmt(TaskContext& t, const ast::OnLimit& on_limit);
  void check_stmt(TaskContext& t, const ast::Expect& expect);
  void check_plant_payload(const ast::PlantPayload& payload);
  void check_on_stall(const ast::OnStall& stall);
  void check_ahead(const TaskContext& t, const ast::OnStall& stall);
  int resolve_frame(const ast::Name& frame);
  void check_avoid(const ast::Avoid& avoid, const ast::SceneDecl* scene,
                   const std::string& task);
  void check_start_collision(const Eigen::VectorXd& q,
                             const ast::SceneDecl& scene,
                             const ast::SourceRange& range);

  // ---- Expectations (sema_expectations.cpp) ----
  void known_word(const ast::Name& word, const std::vector<std::string>& words,
                  DK unknown);
  void check_expect(const ast::Expect& e, const std::string& task,
                    bool has_replan, bool has_adaptive);
  void check_sampling(const ast::Sampling& sampling);
  // The units of `expect converged`'s tolerances against the task's goals.
  void check_goal_tolerances(const TaskContext& t, const ast::Expect& e);

  // ---- Expressions (sema_expressions.cpp) ----
  // Checks names, calls, indices and units; returns the dimension of the
  // value (kNone when plain or mixed).
  Dimension check_expr(const ast::Expr& e, const std::string& potential);
  Dimension check_leaf(const ast::Expr& e, const std::string& potential);
  Dimension check_call(const ast::Expr& e, const std::string& potential);
  Dimension binary_dimension(const ast::Expr& e, Dimension a, Dimension b);

  Compilation& c_;
  DiagnosticEngine& d_;
  std::vector<ast::RobotDecl*> robot_decls_;
  std::vector<ast::SceneDecl*> scenes_;
  std::vector<ast::TaskDecl*> tasks_;
  std::vector<const ast::SequenceDecl*> sequences_;
  std::map<std::string, std::vector<SceneObject>> scene_objects_;
};

}  // namespace natmo::compiler::sema
