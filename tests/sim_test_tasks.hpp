// Hand-built IR tasks for the simulation and stall tests.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "natmo/ir/ir.hpp"
#include "natmo/runtime/potentials.hpp"
#include "natmo/model/arm_model.hpp"

namespace sim_test {

inline natmo::ir::Task make_task(const natmo::ArmModel& model,
                                 const Eigen::VectorXd& start, double damping) {
  natmo::ir::Task task;
  task.name = "test";
  task.start = start;
  task.damping = Eigen::MatrixXd::Identity(model.dof(), model.dof()) * damping;
  return task;
}

inline natmo::ir::Term joint_goal(const natmo::ArmModel& model,
                                  const Eigen::VectorXd& target,
                                  double stiffness) {
  natmo::ir::Term term;
  term.name = "joint_goal";
  term.statement = "goal";
  term.map.kind = natmo::ir::MapKind::kJoints;
  for (int i = 0; i < model.dof(); ++i) term.map.joints.push_back(i);
  term.potential.kind = natmo::ir::PotentialKind::kQuadratic;
  term.potential.target = target;
  term.potential.stiffness =
      Eigen::MatrixXd::Identity(model.dof(), model.dof()) * stiffness;
  return term;
}

inline natmo::ir::Term point_goal(const natmo::ArmModel& model,
                                  const Eigen::Vector3d& target,
                                  double stiffness) {
  natmo::ir::Term term;
  term.name = "tip_goal";
  term.statement = "goal";
  term.map.kind = natmo::ir::MapKind::kPoint;
  term.map.frame = model.tip_link;
  term.map.frame_index = model.tip_frame;
  term.map.body = model.frames[model.tip_frame].body;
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
  natmo::ir::Term term;
  term.name = "tip_orientation";
  term.statement = "orient";
  term.map.kind = natmo::ir::MapKind::kOrientation;
  term.map.frame = model.tip_link;
  term.map.frame_index = model.tip_frame;
  term.map.body = model.frames[model.tip_frame].body;
  term.potential.kind = natmo::ir::PotentialKind::kOrientation;
  term.potential.target_rotation = target;
  term.potential.rotation_stiffness = Eigen::Matrix3d::Identity() * stiffness;
  return term;
}

inline natmo::ir::Term barrier(const natmo::ArmModel& model, double margin,
                               double gain) {
  natmo::ir::Term term;
  term.name = "limits";
  term.statement = "limits";
  term.map.kind = natmo::ir::MapKind::kJoints;
  for (int i = 0; i < model.dof(); ++i) term.map.joints.push_back(i);
  term.potential.kind = natmo::ir::PotentialKind::kBarrier;
  term.potential.margin = margin;
  term.potential.gain = gain;
  term.potential.lower = model.lower_limits();
  term.potential.upper = model.upper_limits();
  return term;
}

inline natmo::ir::SceneObject sphere(const std::string& name,
                                     const Eigen::Vector3d& center,
                                     double radius) {
  natmo::ir::SceneObject object;
  object.name = name;
  object.shape = natmo::ir::ObjectShape::kSphere;
  object.pose.translation() = center;
  object.radius = radius;
  return object;
}

inline natmo::ir::SceneObject box(const std::string& name,
                                  const Eigen::Vector3d& center,
                                  const Eigen::Vector3d& size) {
  natmo::ir::SceneObject object;
  object.name = name;
  object.shape = natmo::ir::ObjectShape::kBox;
  object.pose.translation() = center;
  object.size = size;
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

}  // namespace sim_test
