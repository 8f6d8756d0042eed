/// \file goal_check.hpp
/// What the simulated Baxter accepts as one arm's FollowJointTrajectory goal,
/// and how it reads it. Where Baxter's own JTAS does something unsafe with a
/// goal, the simulated one follows the control_msgs convention instead
/// (README, "sim-robot's answers"):
///  - INVALID_JOINTS: no joint names, a name that is not a joint of this arm,
///    a name given twice;
///  - INVALID_GOAL: no points, more than max_points, a point whose positions
///    (or velocities, when given) do not match the names, a value or time that
///    is not finite, times that do not increase, a negative first time, a
///    position beyond its joint's limits (Baxter's clamps and succeeds);
///  - OLD_HEADER_TIMESTAMP: a trajectory that ended before it arrived (Baxter
///    reports SUCCEEDED at once and the arm jumps to the last point).
/// Accepted goals: the joints the goal leaves out hold their positions when
/// it arrived, as Baxter's server holds them; a first point later than 0 is
/// reached from where the arm is (prepended at time 0 with the measured
/// velocities), where Baxter's server jumps to it.
/// Includes ROS headers: for the sim_robot layer only.
#pragma once
#include <control_msgs/FollowJointTrajectoryAction.h>

#include <cstddef>
#include <string>
#include <vector>

#include "robodance/robot/command.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot::ros_bridge {

struct GoalVerdict {
  int error_code = 0;        ///< control_msgs/FollowJointTrajectoryResult code (0: accepted)
  std::string error_string;  ///< why, one line, when refused
  /// Accepted: the points in the arm's joint order (model.arm_dof(arm) each).
  std::vector<TrajectoryPoint> points;
  double start_s = 0.0;  ///< ROS time the goal starts (its stamp, or now for 0)
  bool ok() const { return error_code == 0; }
};

/// Checks `goal` for `arm`, arriving at ROS time now_s with the arm at
/// arm_q (measured, the arm's joints) moving at arm_qdot; goals of more than
/// max_points points are refused (RosSimRobotConfig::max_goal_points).
GoalVerdict check_goal(const Model& model, Arm arm, const control_msgs::FollowJointTrajectoryGoal& goal,
                       const JointVector& arm_q, const JointVector& arm_qdot, double now_s,
                       std::size_t max_points);

}  // namespace robodance::robot::ros_bridge
