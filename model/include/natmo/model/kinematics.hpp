// Forward kinematics and Jacobians. Every function checks argument sizes on
// entry (throwing std::invalid_argument) and does not allocate.
#pragma once

#include "natmo/model/arm_data.hpp"

namespace natmo {

// Poses of every body frame in the base frame; fills data.body_pose.
void forward_kinematics(const ArmModel& model, ArmData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q);

// Pose of a named frame in the base frame (after forward_kinematics).
Eigen::Isometry3d frame_pose(const ArmModel& model, const ArmData& data,
                             int frame);

// Geometric Jacobian of a frame's origin in the base frame, 6 x dof, rows:
// linear velocity of the origin, then angular velocity (after
// forward_kinematics).
void frame_jacobian(const ArmModel& model, const ArmData& data, int frame,
                    Eigen::Ref<Eigen::MatrixXd> jacobian);

// Linear-velocity Jacobian (3 x dof, base frame) of a point fixed to `body`
// (-1: base), given in that body's frame.
void point_jacobian(const ArmModel& model, const ArmData& data, int body,
                    const Eigen::Vector3d& point_in_body,
                    Eigen::Ref<Eigen::MatrixXd> jacobian);

}  // namespace natmo
