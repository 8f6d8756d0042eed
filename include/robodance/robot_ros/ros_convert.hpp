/// \file ros_convert.hpp
/// Between the project's types and ROS messages: goals per arm, joint states
/// in model order. Includes ROS headers: for the ROS layers only (robot_ros,
/// sim_robot), which compile as C++17 (see cmake/RosMessages.cmake).
#pragma once
#include <control_msgs/FollowJointTrajectoryAction.h>
#include <sensor_msgs/JointState.h>

#include <string>
#include <vector>

#include "robodance/robot/command.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot::ros_bridge {

/// "<ns>/<left|right>/follow_joint_trajectory".
std::string action_name(const std::string& ns, Arm arm);

/// The wire names of the joints of `arm`, in model order ("left_s0", ...).
std::vector<std::string> arm_joint_names(const Model& model, Arm arm);

/// The goal for one arm from its points (model.arm_dof(arm) values each, as
/// goal_points() gives them), stamped `stamp_s` (ROS time [s]), with
/// goal_time_tolerance `goal_time_s` (0: the server's default).
control_msgs::FollowJointTrajectoryGoal make_goal(const Model& model, Arm arm,
                                                  const std::vector<TrajectoryPoint>& points, double stamp_s,
                                                  Seconds goal_time_s);

/// The points of `traj` for `arm` in the arm's joint order (arm_dof entries
/// each). Throws Error("trajectory: ...") when the names are not exactly the
/// arm's joints, or a point has the wrong number of values.
std::vector<TrajectoryPoint> arm_points(const Model& model, Arm arm, const trajectory_msgs::JointTrajectory& traj);

/// Fills q (model order) from a joint state: maps names through `index`
/// (rebuilt when the message's names change; -1 for joints of no interest).
/// Returns false unless every model joint was present.
bool joint_state_to_q(const Model& model, const sensor_msgs::JointState& msg, std::vector<std::string>& names_cache,
                      std::vector<int>& index, JointVector& q);

}  // namespace robodance::robot::ros_bridge
