/// \file ros_sim_robot.hpp
/// A simulated Baxter on ROS 1, for dancing without the robot
/// (`robodance sim-robot`), for the tests of the ROS backend and for its
/// latency benchmark. It serves what Baxter's SDK serves:
///  - one control_msgs/FollowJointTrajectory action per arm
///    (<action_namespace>/<left|right>/follow_joint_trajectory) with the
///    semantics of Baxter's Joint Trajectory Action Server, except where
///    those are unsafe (goal_check.hpp: the control_msgs convention then):
///    goals are checked as goal_check.hpp says; a new goal
///    preempts the running one; the goal waits for trajectory.header.stamp
///    (0: now; a stamp in the past makes it skip ahead, as the JTAS does,
///    but a trajectory wholly in the past is refused); a goal whose first
///    point is later than 0 gets the current position prepended; the cubic Bezier
///    spline of trajectory.hpp is commanded at 100 Hz; a joint whose
///    tracking error reaches the path tolerance (0.35 rad, or the goal's
///    path_tolerance) aborts the goal with PATH_TOLERANCE_VIOLATED; after
///    the last point the server holds it for goal_time (0.1 s, or the goal's
///    goal_time_tolerance), then checks the goal tolerance (off unless the
///    goal sets one) and reports SUCCEEDED. Preempted, cancelled and aborted
///    arms hold where they are. Feedback goes out every tick, stamped with
///    the tick's time (the first one tells a client when the move began).
///  - /robot/joint_states (sensor_msgs/JointState, 100 Hz): both arms'
///    joints, measured from the kinematic backend's servo law (servo.hpp:
///    velocity- and acceleration-limited position servos) following the one
///    trajectory server of the simulated plants (follower.hpp), stepped in
///    real time.
/// Everything runs on its own threads; the constructor returns once serving.
#pragma once
#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "robodance/robot/follower.hpp"
#include "robodance/robot/servo.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot {

struct RosSimRobotConfig {
  /// The node, when this process has none yet: a fixed name (one robot per
  /// namespace: a second one with the same name replaces the first, the ROS
  /// way), renamed or put in a namespace by ros_args ("__name:=baxter2",
  /// "__ns:=/robot2", remappings; ros_node.hpp).
  std::string node_name = "robodance_sim_robot";
  std::vector<std::string> ros_args;
  /// Relative names resolve in the node's namespace: "/robot/..." by default.
  std::string joint_states_topic = "robot/joint_states";
  std::string action_namespace = "robot/limb";
  /// The servo model behind the joint states; "kinematic" is the one there is.
  std::string backend = "kinematic";
  double publish_hz = 100.0;  ///< /robot/joint_states rate
  /// The servo law and the trajectory server of the kinematic backend
  /// (servo.hpp, follower.hpp): the robot on ROS moves as it predicts.
  ServoConfig servo;
  FollowerConfig follower;
  Seconds connect_timeout_s = 5.0;  ///< for the master
  /// Goals of more points are refused (INVALID_GOAL): a running goal is held
  /// in memory (about 1 kB a point), and a dance's goals have tens.
  std::size_t max_goal_points = 10000;
};

/// What became of one goal, for tests and benchmarks. Times are ROS time [s].
struct SimGoalRecord {
  Arm arm = Arm::left;
  double received_s = 0.0;
  double stamp_s = 0.0;    ///< trajectory.header.stamp (the requested start)
  double started_s = 0.0;  ///< when the first tick was commanded (NaN: never)
  double ended_s = 0.0;    ///< when the result was set (NaN: still running)
  std::string outcome;     ///< "ACTIVE", "SUCCEEDED", "ABORTED", "PREEMPTED"
  int error_code = 0;      ///< control_msgs/FollowJointTrajectoryResult code
  std::string error_string;
};

class RosSimRobot {
 public:
  /// Starts serving at rest at q0 (empty: the middle of every joint's range,
  /// as the kinematic backend starts). Throws Error when no master answers or
  /// the configuration is unusable.
  explicit RosSimRobot(Model model, const RosSimRobotConfig& cfg = {}, JointVector q0 = {});
  ~RosSimRobot();
  RosSimRobot(const RosSimRobot&) = delete;
  RosSimRobot& operator=(const RosSimRobot&) = delete;

  /// Stops serving and publishing, as a robot that is switched off (no
  /// results are sent for running goals). Idempotent.
  void shutdown();

  /// Fault injection. Stop (or resume) publishing the joint states, the
  /// servos still running.
  void set_publishing(bool on);
  /// A joint that no longer follows its command (blocked, or a dead servo):
  /// its tracking error grows until the path tolerance aborts the goal.
  void jam_joint(int joint, bool jammed = true);

  JointVector q() const;                     ///< measured now [rad]
  std::vector<SimGoalRecord> goals() const;  ///< every goal received, in order
  const Model& model() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// `robodance sim-robot`: a RosSimRobot of Baxter that serves until SIGINT or
/// SIGTERM. Says where it serves on `log` once ready. `q0` as above. Throws
/// Error when ROS shuts the node down (another node took its name).
void run_sim_robot(const RosSimRobotConfig& cfg, std::ostream& log, JointVector q0 = {});

}  // namespace robodance::robot
