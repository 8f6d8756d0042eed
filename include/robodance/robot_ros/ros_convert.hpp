/// \file ros_convert.hpp
/// Between the project's types and ROS messages: goals per arm, joint states
/// in model order. Includes ROS headers: for the ROS layers only (robot_ros,
/// sim_robot), which compile as C++17 (see cmake/RosMessages.cmake).
#pragma once
#include <control_msgs/FollowJointTrajectoryAction.h>
#include <sensor_msgs/JointState.h>

#include <string>
#include <utility>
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

/// Reads /robot/joint_states into model order, saying what is wrong with a
/// message instead of dropping it. A message that names none of the model's
/// joints is another source's (a gripper's, the head's: a joint_states topic
/// may carry several) and is skipped; one that names some must name all,
/// once each, with as many positions as names (velocity and effort: as many,
/// or none), every position finite and within the joint's limits give or
/// take limit_margin_rad. Names of other joints (Baxter's head_pan,
/// torso_t0) are ignored. The name lookup is rebuilt only when the names change.
class JointStateReader {
 public:
  enum class Outcome { ok, skipped, bad };
  explicit JointStateReader(Radians limit_margin_rad = 0.1) : margin_(limit_margin_rad) {}
  /// ok: q (resized to model.nq()) holds the message's positions. bad:
  /// problem() says why in a few words ("left_s0 is NaN"), q is unchanged.
  Outcome read(const Model& model, const sensor_msgs::JointState& msg, JointVector& q);
  const std::string& problem() const { return problem_; }

 private:
  Radians margin_;
  std::vector<std::string> names_;  // the names the lookup was built for
  std::vector<int> index_;          // message column -> model joint, or -1
  std::string names_problem_;       // what is wrong with names_ ("" or why)
  int named_ = 0;                   // model joints named in names_
  std::string problem_;
};

}  // namespace robodance::robot::ros_bridge
