/// \file kinematics.hpp
/// Forward kinematics as free functions of (model, q), Pinocchio style.
#pragma once
#include <vector>

#include "robodance/robot/model.hpp"

namespace robodance::robot {

/// The frame of joint j rotated by q, given its parent link's frame: parent *
/// origin * rotation(axis, q). A joint about its own z axis (every Baxter
/// joint) rotates two columns instead of multiplying a rotation matrix: path
/// checks compute this for every sample. Every forward kinematics in the
/// project goes through it, so that two of them agree to the bit.
Eigen::Isometry3d joint_frame(const Eigen::Isometry3d& parent, const Joint& j, double q);

/// Placement in the base frame of every link of `arm` (index i: the frame of
/// joint i rotated by q_i), followed by the tool frame. q is the whole JointVector.
std::vector<Eigen::Isometry3d> arm_link_placements(const Model& model, const JointVector& q, Arm arm);
/// The same into `out` (resized to arm_dof + 1), for loops that must not allocate.
void arm_link_placements(const Model& model, const JointVector& q, Arm arm, std::vector<Eigen::Isometry3d>& out);

/// The gripper point of `arm` in the base frame [m].
Eigen::Vector3d gripper_position(const Model& model, const JointVector& q, Arm arm);

/// A URDF <origin xyz rpy>: translation, then the fixed-axis roll-pitch-yaw
/// rotation R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

}  // namespace robodance::robot
