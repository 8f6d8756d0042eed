// Project types <-> ROS messages for the JTAS bridge.
#include "robodance/robot_ros/ros_convert.hpp"

#include <cmath>

#include "robodance/error.hpp"

namespace robodance::robot::ros_bridge {

std::string action_name(const std::string& ns, Arm arm) {
  return ns + "/" + to_string(arm) + "/follow_joint_trajectory";
}

std::vector<std::string> arm_joint_names(const Model& model, Arm arm) {
  std::vector<std::string> names;
  for (const Joint& j : model.arms[std::size_t(arm)].joints) names.push_back(j.name);
  return names;
}

control_msgs::FollowJointTrajectoryGoal make_goal(const Model& model, Arm arm,
                                                  const std::vector<TrajectoryPoint>& points, double stamp_s,
                                                  Seconds goal_time_s) {
  const std::size_t n = std::size_t(model.arm_dof(arm));
  control_msgs::FollowJointTrajectoryGoal goal;
  goal.trajectory.header.stamp = ros::Time(stamp_s);
  goal.trajectory.joint_names = arm_joint_names(model, arm);
  goal.trajectory.points.resize(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const TrajectoryPoint& p = points[k];
    if (std::size_t(p.positions.size()) != n)
      throw Error("goal", "point " + std::to_string(k) + " has " + std::to_string(p.positions.size()) +
                              " positions for the " + std::to_string(n) + " joints of the " + to_string(arm) + " arm");
    trajectory_msgs::JointTrajectoryPoint& out = goal.trajectory.points[k];
    out.positions.assign(p.positions.data(), p.positions.data() + n);
    if (std::size_t(p.velocities.size()) == n) out.velocities.assign(p.velocities.data(), p.velocities.data() + n);
    out.time_from_start = ros::Duration(p.time_from_start_s);
  }
  goal.goal_time_tolerance = ros::Duration(goal_time_s);
  return goal;
}

std::vector<TrajectoryPoint> arm_points(const Model& model, Arm arm, const trajectory_msgs::JointTrajectory& traj) {
  const std::vector<std::string> names = arm_joint_names(model, arm);
  const std::size_t n = names.size();
  if (traj.joint_names.size() != n)
    throw Error("trajectory", "has " + std::to_string(traj.joint_names.size()) + " joints, the " + to_string(arm) +
                                  " arm has " + std::to_string(n));
  // Position in the message of each of the arm's joints.
  std::vector<std::size_t> from(n, n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t m = 0; m < n; ++m)
      if (traj.joint_names[m] == names[i]) from[i] = m;
  for (std::size_t i = 0; i < n; ++i)
    if (from[i] == n) throw Error("trajectory", "joint " + names[i] + " is missing");

  std::vector<TrajectoryPoint> points(traj.points.size());
  for (std::size_t k = 0; k < traj.points.size(); ++k) {
    const trajectory_msgs::JointTrajectoryPoint& p = traj.points[k];
    if (p.positions.size() != n)
      throw Error("trajectory", "point " + std::to_string(k) + " has " + std::to_string(p.positions.size()) +
                                    " positions for " + std::to_string(n) + " joints");
    const bool has_v = !p.velocities.empty();
    if (has_v && p.velocities.size() != n)
      throw Error("trajectory", "point " + std::to_string(k) + " has " + std::to_string(p.velocities.size()) +
                                    " velocities for " + std::to_string(n) + " joints");
    points[k].positions.resize(Eigen::Index(n));
    if (has_v) points[k].velocities.resize(Eigen::Index(n));
    for (std::size_t i = 0; i < n; ++i) {
      points[k].positions[Eigen::Index(i)] = p.positions[from[i]];
      if (has_v) points[k].velocities[Eigen::Index(i)] = p.velocities[from[i]];
    }
    points[k].time_from_start_s = p.time_from_start.toSec();
  }
  return points;
}

bool joint_state_to_q(const Model& model, const sensor_msgs::JointState& msg, std::vector<std::string>& names_cache,
                      std::vector<int>& index, JointVector& q) {
  if (names_cache != msg.name) {
    names_cache = msg.name;
    index.assign(msg.name.size(), -1);
    for (std::size_t m = 0; m < msg.name.size(); ++m)
      for (int i = 0; i < model.nq(); ++i)
        if (model.joint(i).name == msg.name[m]) index[m] = i;
  }
  if (q.size() != model.nq()) q.resize(model.nq());
  int found = 0;
  for (std::size_t m = 0; m < index.size() && m < msg.position.size(); ++m)
    if (index[m] >= 0 && std::isfinite(msg.position[m])) {
      q[index[m]] = msg.position[m];
      ++found;
    }
  return found == model.nq();
}

}  // namespace robodance::robot::ros_bridge
