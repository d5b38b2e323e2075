// Hand-built IR tasks, terms and scene objects for the runtime and planning
// tests.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/runtime/potentials.hpp"

namespace sim_test {

inline natmo::ir::Task make_task(const natmo::ArmModel& model,
                                 const Eigen::VectorXd& start, double damping) {
  natmo::ir::Task task;
  task.name = "test";
  task.start = start;
  task.damping = Eigen::MatrixXd::Identity(model.dof(), model.dof()) * damping;
  // These tasks test other properties (convergence, stalls, energy, ...) on
  // arms whose velocity limits they were not written for: a speed beyond a
  // limit is reported (RunResult::limits), not a reason to end the run.
  // The limit tests (test_limit_watch.cpp) set kStop themselves.
  task.on_limit = natmo::ir::LimitAction::kReport;
  return task;
}

// A term on every joint, or on the tip frame, of `model`.
inline natmo::ir::Term joints_term(const natmo::ArmModel& model,
                                   const std::string& name,
                                   const std::string& statement) {
  natmo::ir::Term term;
  term.name = name;
  term.statement = statement;
  term.map.kind = natmo::ir::MapKind::kJoints;
  for (int i = 0; i < model.dof(); ++i) term.map.joints.push_back(i);
  return term;
}
inline natmo::ir::Term tip_term(const natmo::ArmModel& model,
                                natmo::ir::MapKind kind,
                                const std::string& name,
                                const std::string& statement) {
  natmo::ir::Term term;
  term.name = name;
  term.statement = statement;
  term.map.kind = kind;
  term.map.frame = model.tip_link;
  term.map.frame_index = model.tip_frame;
  term.map.body = model.frames[model.tip_frame].body;
  return term;
}

inline natmo::ir::Term joint_goal(const natmo::ArmModel& model,
                                  const Eigen::VectorXd& target,
                                  double stiffness) {
  natmo::ir::Term term = joints_term(model, "joint_goal", "goal");
  term.potential.kind = natmo::ir::PotentialKind::kQuadratic;
  term.potential.target = target;
  term.potential.stiffness =
      Eigen::MatrixXd::Identity(model.dof(), model.dof()) * stiffness;
  return term;
}

inline natmo::ir::Term point_goal(const natmo::ArmModel& model,
                                  const Eigen::Vector3d& target,
                                  double stiffness) {
  natmo::ir::Term term =
      tip_term(model, natmo::ir::MapKind::kPoint, "tip_goal", "goal");
  term.map.point =
      model.frames[model.tip_frame].placement * Eigen::Vector3d::Zero();
  term.potential.kind = natmo::ir::PotentialKind::kQuadratic;
  term.potential.target = target;
  term.potential.stiffness = Eigen::Matrix3d::Identity() * stiffness;
  return term;
}

inline natmo::ir::Term orientation_goal(const natmo::ArmModel& model,
                                        const Eigen::Matrix3d& target,
                                        double stiffness) {
  natmo::ir::Term term = tip_term(model, natmo::ir::MapKind::kOrientation,
                                  "tip_orientation", "orient");
  term.potential.kind = natmo::ir::PotentialKind::kOrientation;
  term.potential.target_rotation = target;
  term.potential.rotation_stiffness = Eigen::Matrix3d::Identity() * stiffness;
  return term;
}

inline natmo::ir::Term barrier(const natmo::ArmModel& model, double margin,
                               double gain) {
  natmo::ir::Term term = joints_term(model, "limits", "limits");
  term.potential.kind = natmo::ir::PotentialKind::kBarrier;
  term.potential.margin = margin;
  term.potential.gain = gain;
  term.potential.lower = model.lower_limits();
  term.potential.upper = model.upper_limits();
  return term;
}

inline natmo::ir::SceneObject scene_object(const std::string& name,
                                           natmo::ir::ObjectShape shape,
                                           const Eigen::Isometry3d& pose) {
  natmo::ir::SceneObject object;
  object.name = name;
  object.shape = shape;
  object.pose = pose;
  return object;
}

inline Eigen::Isometry3d at(
    const Eigen::Vector3d& center,
    const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = center;
  pose.linear() = rotation;
  return pose;
}

// An object of each shape, named by it, with every size of every shape set
// (the law and the reference evaluator read only the shape's own).
inline natmo::ir::SceneObject solid(natmo::ir::ObjectShape shape,
                                    const Eigen::Isometry3d& pose,
                                    double radius, double length,
                                    const Eigen::Vector3d& size) {
  natmo::ir::SceneObject object =
      scene_object(std::string(natmo::ir::to_string(shape)), shape, pose);
  object.radius = radius;
  object.length = length;
  object.size = size;
  return object;
}

inline natmo::ir::SceneObject sphere(const std::string& name,
                                     const Eigen::Vector3d& center,
                                     double radius) {
  natmo::ir::SceneObject object =
      scene_object(name, natmo::ir::ObjectShape::kSphere, at(center));
  object.radius = radius;
  return object;
}

inline natmo::ir::SceneObject box(const std::string& name,
                                  const Eigen::Vector3d& center,
                                  const Eigen::Vector3d& size) {
  natmo::ir::SceneObject object =
      scene_object(name, natmo::ir::ObjectShape::kBox, at(center));
  object.size = size;
  return object;
}

// Its axis is the pose's z.
inline natmo::ir::SceneObject cylinder(const std::string& name,
                                       const Eigen::Isometry3d& pose,
                                       double radius, double length) {
  natmo::ir::SceneObject object =
      scene_object(name, natmo::ir::ObjectShape::kCylinder, pose);
  object.radius = radius;
  object.length = length;
  return object;
}

// One FIRAS term, as `avoid scene` lowers: the sphere cover of every moving
// collision primitive against every scene object of the task.
inline void add_avoid(natmo::ir::Task& task, const natmo::ArmModel& model,
                      double eta, double rho0) {
  natmo::ir::Term avoid;
  avoid.name = "avoid_scene";
  avoid.statement = "avoid";
  avoid.map.kind = natmo::ir::MapKind::kDistance;
  avoid.map.collision = natmo::ir::kAll;
  avoid.map.object = natmo::ir::kAll;
  avoid.map.pair_count = natmo::distance_pair_count(
      model, avoid.map, static_cast<int>(task.objects.size()));
  avoid.potential.kind = natmo::ir::PotentialKind::kFiras;
  avoid.potential.eta = eta;
  avoid.potential.rho0 = rho0;
  task.terms.push_back(avoid);
}

// planar2r from (0, 0) to the joint goal (1.5, 0) with a ball in the sweep of
// link 1 (0.5 m from the base, at 0.75 rad) and no obstacle term: the ball
// is on the way.
inline natmo::ir::Task swing_through_ball(const natmo::ArmModel& planar2r) {
  natmo::ir::Task task = make_task(planar2r, Eigen::Vector2d(0, 0), 10.0);
  task.terms.push_back(joint_goal(planar2r, Eigen::Vector2d(1.5, 0.0), 10));
  task.objects.push_back(
      sphere("ball", {0.5 * std::cos(0.75), 0.5 * std::sin(0.75), 0}, 0.1));
  return task;
}

// The Panda's start of the runtime tests (its ready pose), and the pose of
// a model's tip at q.
inline Eigen::VectorXd panda_start() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}
inline Eigen::Isometry3d tip_pose(const natmo::ArmModel& model,
                                  const Eigen::VectorXd& q) {
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, q);
  return natmo::frame_pose(model, data, model.tip_frame);
}

}  // namespace sim_test
