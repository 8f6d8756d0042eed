// The simulated JTAS's reading of a goal (goal_check.hpp).
#include "robodance/sim_robot/goal_check.hpp"

#include <cmath>

#include "robodance/robot_ros/ros_convert.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::robot::ros_bridge {
namespace {

using Result = control_msgs::FollowJointTrajectoryResult;

std::string value_name(double x) { return std::isnan(x) ? "NaN" : x > 0 ? "+inf" : "-inf"; }

GoalVerdict refuse(int code, std::string why) {
  GoalVerdict v;
  v.error_code = code;
  v.error_string = std::move(why);
  return v;
}

}  // namespace

GoalVerdict check_goal(const Model& model, Arm arm, const control_msgs::FollowJointTrajectoryGoal& goal,
                       const JointVector& arm_q, const JointVector& arm_qdot, double now_s,
                       std::size_t max_points) {
  const trajectory_msgs::JointTrajectory& traj = goal.trajectory;
  const std::vector<std::string> arm_names = arm_joint_names(model, arm);
  const std::size_t n = arm_names.size();
  const std::string arm_s = to_string(arm);

  // Joint names: each one of this arm's, once.
  const std::size_t m = traj.joint_names.size();
  if (m == 0) return refuse(Result::INVALID_JOINTS, "trajectory: no joint names");
  std::vector<int> joint_of(m, -1);  // message column -> arm joint
  std::vector<int> column(n, -1);    // arm joint -> message column
  for (std::size_t c = 0; c < m; ++c) {
    for (std::size_t i = 0; i < n; ++i)
      if (traj.joint_names[c] == arm_names[i]) joint_of[c] = int(i);
    if (joint_of[c] < 0)
      return refuse(Result::INVALID_JOINTS,
                    "trajectory: '" + traj.joint_names[c] + "' is not a joint of the " + arm_s + " arm");
    if (column[std::size_t(joint_of[c])] >= 0)
      return refuse(Result::INVALID_JOINTS, "trajectory: " + traj.joint_names[c] + " is named twice");
    column[std::size_t(joint_of[c])] = int(c);
  }

  const std::size_t np = traj.points.size();
  if (np == 0) return refuse(Result::INVALID_GOAL, "trajectory: no points");
  if (np > max_points)
    return refuse(Result::INVALID_GOAL, "trajectory: " + std::to_string(np) + " points, at most " +
                                            std::to_string(max_points) + " are accepted");

  const int off = model.arm_offset(arm);
  const bool has_v = !traj.points.front().velocities.empty() && !traj.points.back().velocities.empty();
  for (std::size_t k = 0; k < np; ++k) {
    const trajectory_msgs::JointTrajectoryPoint& p = traj.points[k];
    const std::string pk = "trajectory: point " + std::to_string(k);
    if (p.positions.size() != m)
      return refuse(Result::INVALID_GOAL, pk + " has " + std::to_string(p.positions.size()) + " positions for " +
                                              std::to_string(m) + " joint names");
    if (!p.velocities.empty() && p.velocities.size() != m)
      return refuse(Result::INVALID_GOAL, pk + " has " + std::to_string(p.velocities.size()) + " velocities for " +
                                              std::to_string(m) + " joint names");
    for (std::size_t c = 0; c < m; ++c) {
      if (!std::isfinite(p.positions[c]))
        return refuse(Result::INVALID_GOAL, pk + ": " + traj.joint_names[c] + " is " + value_name(p.positions[c]));
      if (!p.velocities.empty() && !std::isfinite(p.velocities[c]))
        return refuse(Result::INVALID_GOAL,
                      pk + ": " + traj.joint_names[c] + "'s velocity is " + value_name(p.velocities[c]));
      const JointLimits& l = model.limits(off + joint_of[c]);
      if (p.positions[c] < l.lower || p.positions[c] > l.upper)
        return refuse(Result::INVALID_GOAL, pk + ": " + traj.joint_names[c] + " at " + util::fixed(p.positions[c]) +
                                                " rad is beyond its limits " + util::fixed(l.lower) + " .. " +
                                                util::fixed(l.upper));
    }
    const double t = p.time_from_start.toSec();
    if (k == 0 && t < 0.0) return refuse(Result::INVALID_GOAL, pk + " has a negative time_from_start");
    if (k > 0 && !(t > traj.points[k - 1].time_from_start.toSec()))
      return refuse(Result::INVALID_GOAL, pk + "'s time_from_start (" + util::fixed(t) + " s) is not after point " +
                                              std::to_string(k - 1) + "'s");
  }

  // A stamp of 0 means now (actionlib's convention); a trajectory over
  // before it arrived has nothing left to do but jump to its end.
  const double stamp = traj.header.stamp.toSec();
  const double start = stamp > 0.0 ? stamp : now_s;
  const double end = start + traj.points.back().time_from_start.toSec();
  if (end < now_s)
    return refuse(Result::OLD_HEADER_TIMESTAMP, "trajectory: ended " + util::fixed(now_s - end) +
                                                    " s before it arrived (header.stamp in the past)");

  GoalVerdict v;
  v.start_s = start;
  // The points in arm order; joints the goal leaves out hold where they are.
  const bool prepend = traj.points.front().time_from_start.toSec() > 0.0;
  v.points.resize(np + (prepend ? 1 : 0));
  std::size_t out = 0;
  if (prepend) {
    TrajectoryPoint& first = v.points[out++];
    first.positions = arm_q;
    if (has_v) first.velocities = arm_qdot;
    first.time_from_start_s = 0.0;
  }
  for (std::size_t k = 0; k < np; ++k, ++out) {
    const trajectory_msgs::JointTrajectoryPoint& p = traj.points[k];
    TrajectoryPoint& q = v.points[out];
    q.positions = arm_q;
    const bool pv = !p.velocities.empty();
    if (pv) q.velocities = JointVector::Zero(Eigen::Index(n));
    for (std::size_t i = 0; i < n; ++i) {
      const int c = column[i];
      if (c < 0) continue;
      q.positions[Eigen::Index(i)] = p.positions[std::size_t(c)];
      if (pv) q.velocities[Eigen::Index(i)] = p.velocities[std::size_t(c)];
    }
    q.time_from_start_s = p.time_from_start.toSec();
  }
  return v;
}

}  // namespace robodance::robot::ros_bridge
