// Project types <-> ROS messages for the JTAS bridge.
#include "robodance/robot_ros/ros_convert.hpp"

#include <cmath>

#include "robodance/error.hpp"
#include "robodance/util/fixed.hpp"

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

namespace {

std::string value_name(double x) { return std::isnan(x) ? "NaN" : x > 0 ? "+inf" : "-inf"; }

}  // namespace

JointStateReader::Outcome JointStateReader::read(const Model& model, const sensor_msgs::JointState& msg,
                                                 JointVector& q) {
  if (names_ != msg.name) {
    names_ = msg.name;
    index_.assign(msg.name.size(), -1);
    names_problem_.clear();
    named_ = 0;
    std::vector<int> seen(std::size_t(model.nq()), 0);
    for (std::size_t m = 0; m < msg.name.size(); ++m)
      for (int i = 0; i < model.nq(); ++i)
        if (model.joint(i).name == msg.name[m]) {
          index_[m] = i;
          if (seen[std::size_t(i)]++ == 1 && names_problem_.empty()) names_problem_ = msg.name[m] + " is named twice";
        }
    for (int i = 0; i < model.nq(); ++i) named_ += seen[std::size_t(i)] > 0;
    if (names_problem_.empty() && named_ > 0 && named_ < model.nq())
      for (int i = 0; i < model.nq(); ++i)
        if (!seen[std::size_t(i)]) {
          names_problem_ = model.joint(i).name + " is missing (" + std::to_string(named_) + " of the " +
                           std::to_string(model.nq()) + " arm joints named)";
          break;
        }
  }
  if (named_ == 0) return Outcome::skipped;
  auto bad = [this](std::string why) {
    problem_ = std::move(why);
    return Outcome::bad;
  };
  if (!names_problem_.empty()) return bad(names_problem_);
  const std::size_t n = msg.name.size();
  if (msg.position.size() != n)
    return bad(std::to_string(n) + " names but " + std::to_string(msg.position.size()) + " positions");
  if (!msg.velocity.empty() && msg.velocity.size() != n)
    return bad(std::to_string(n) + " names but " + std::to_string(msg.velocity.size()) + " velocities");
  if (!msg.effort.empty() && msg.effort.size() != n)
    return bad(std::to_string(n) + " names but " + std::to_string(msg.effort.size()) + " efforts");
  for (std::size_t m = 0; m < n; ++m) {
    if (index_[m] < 0) continue;
    const double x = msg.position[m];
    if (!std::isfinite(x)) return bad(msg.name[m] + " is " + value_name(x));
    const JointLimits& l = model.limits(index_[m]);
    if (x < l.lower - margin_ || x > l.upper + margin_)
      return bad(msg.name[m] + " at " + util::fixed(x) + " rad, beyond its limits " + util::fixed(l.lower) + " .. " +
                 util::fixed(l.upper));
  }
  if (q.size() != model.nq()) q.resize(model.nq());
  for (std::size_t m = 0; m < n; ++m)
    if (index_[m] >= 0) q[index_[m]] = msg.position[m];
  return Outcome::ok;
}

}  // namespace robodance::robot::ros_bridge
