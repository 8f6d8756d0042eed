/// \file ros_backend.hpp
/// The backend that dances a real Baxter (`--backend ros`), or the simulated
/// one of ros_sim_robot.hpp, over ROS 1: Baxter's Joint Trajectory Action
/// Server (JTAS), one control_msgs/FollowJointTrajectory action per arm, and
/// the measured joints on /robot/joint_states.
///
/// The master is found from ROS_MASTER_URI (and ROS_IP / ROS_HOSTNAME for the
/// address this node gives out), as every ROS program does.
///
/// One move, on the backend's clock (seconds since go_to() returned, as the
/// kinematic backend counts them):
///  1. at start_s - lead_s, after checking that the arms are where the
///     command was checked from, both arms' goals are sent with the same
///     trajectory.header.stamp = start_s, so both start together on the beat;
///     the JTAS waits for the stamp, the lead only has to cover the network.
///     A call that comes later than start_s - min_lead_s keeps its deadline
///     but starts lead_s from now (never a stamp in the past: the JTAS would
///     jump); RosStats::late_starts counts these.
///  2. The goal is the command's minimum-jerk profile sampled at goal_points
///     points (goal_points(): smooth start and stop), timed to end
///     settle_s() = lead_s + handover_s + goal_time_s before the deadline.
///     The next move's goals go out lead_s before this deadline, and a goal
///     still running then would be preempted; ending early lets every goal
///     finish (SUCCEEDED, after the JTAS's goal_time hold) and the arm settle.
///     The shorter profile goes through make_move_command() again, so the
///     velocity rule still holds; when it slows the profile past the window,
///     the next move's goal takes over from wherever the arm is.
///  3. execute() returns lead_s + handover_s before the deadline, with
///     MoveResult::reached and q_end judged from the latest
///     /robot/joint_states (the arm has held the pose for goal_time_s), so
///     the caller has handover_s to make the next command. The arms hold the
///     pose until the next goal starts on the beat.
///
/// Safety. The first move needs go_to() first: it brings the arms to the
/// dance's start pose slowly (home_velocity_rad_s, 0.3 rad/s by default) on a
/// collision-checked path. Then any of
///  - a goal aborted or rejected by the robot (e.g. PATH_TOLERANCE_VIOLATED),
///    or lost (its server went away);
///  - /robot/joint_states silent for state_timeout_s (0.5 s);
///  - a bad joint state, on arrival (ros_convert.hpp, JointStateReader): a
///    value not finite or far beyond its limits, arrays of the wrong length,
///    arm joints missing or named twice; or a stamp of 0, older or newer than
///    now by state_timeout_s, or earlier than the last one; or arm joints from
///    a second publisher (two robots on one topic). Messages naming no arm
///    joint (another source's) are skipped;
///  - the node shut down by ROS (another node took its name);
///  - the master not answering for master_timeout_s;
///  - SIGINT (Ctrl-C; a second Ctrl-C kills the process the default way)
/// stops the dance at once: every goal on both arms' servers is cancelled, and
/// the JTAS, like any preempted goal, holds the arm where it is (no new hold
/// goal is sent: a robot that misbehaves gets no further commands). No goal is
/// sent after a fault: every later call throws. The call in progress throws
/// robodance::Error("ros backend: <one-line reason>"), and fault() keeps the
/// reason. The background monitor cancels the goals within about 20 ms of
/// noticing, even while the caller is busy elsewhere.
///
/// MoveResult::contact is always false: the JTAS reports no contacts.
/// Only commands made by make_move_command() (command.hpp) are sent; the
/// backend re-checks each with its own timing.
#pragma once
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/command.hpp"

namespace robodance::robot {

struct RosBackendConfig {
  /// This process's ROS node: `node_name` with a unique suffix when
  /// anonymous_name (several clients may share a master), as ros_args
  /// (the command line's name:=value arguments, ros_node.hpp) leave it.
  std::string node_name = "robodance";
  bool anonymous_name = true;
  std::vector<std::string> ros_args;
  /// Relative names resolve in the node's namespace (__ns:=): "/robot/..." by default.
  std::string joint_states_topic = "robot/joint_states";
  /// The actions are <action_namespace>/<left|right>/follow_joint_trajectory.
  std::string action_namespace = "robot/limb";
  /// Master, joint states and both action servers must answer within this.
  Seconds connect_timeout_s = 5.0;
  Seconds lead_s = 0.1;  ///< goals are sent this long before their stamp
  /// A call that leaves less than this before its start is late (step 1):
  /// the rest of the lead absorbs a late wake-up without leaving the beat.
  Seconds min_lead_s = 0.03;
  Seconds handover_s = 0.05;  ///< execute() leaves the caller this long to make the next command
  /// goal_time_tolerance sent with each goal: how long the JTAS holds the last
  /// point before SUCCEEDED (Baxter's default, used when 0 is sent, is 0.1 s).
  Seconds goal_time_s = 0.05;
  /// joint_states silent this long is a fault, and so is a state stamped
  /// this far from now (stale, or the robot's clock is off).
  Seconds state_timeout_s = 0.5;
  /// Goals go out only on a state younger than this (the from-check).
  Seconds state_max_age_s = 0.2;
  /// A joint state this far beyond a joint's limits is a fault (the real arm
  /// reads a little past them; garbage reads far past).
  Radians state_limit_margin_rad = 0.1;
  Seconds master_timeout_s = 0.6;  ///< the master unanswered this long is a fault
  Seconds master_check_period_s = 0.2;
  /// A clock of set_clock() standing still this long while a move waits on it is a fault.
  Seconds clock_timeout_s = 0.5;
  double home_velocity_rad_s = 0.3;  ///< go_to()'s speed limit on every joint
  Seconds home_min_duration_s = 1.0;
  /// Every joint of an arm within this of the target at the judging time
  /// counts as reached: the kinematic backend's 0.05 rad, so the learner's
  /// reward means the same on every backend.
  Radians reach_tolerance_rad = 0.05;
  /// The arms farther than this from MoveCommand::from when the goals go out
  /// are refused (the collision check was made for that start).
  Radians from_tolerance_rad = 0.05;
  int goal_points = kGoalPoints;       ///< points per goal (goal_points())
  CommandConfig command;      ///< the gate re-run on the timing actually sent
  bool handle_sigint = true;  ///< turn Ctrl-C into a safe stop
};

/// Timing figures of the last goals, for benchmarks and tests.
struct RosMoveTiming {
  double stamp_s = 0.0;  ///< planned start, ROS time [s]
  double sent_s = 0.0;   ///< when the goals went out, ROS time [s]
  /// The JTAS's first feedback of each arm: its header.stamp minus the goal
  /// stamp, i.e. how late the robot started the move (NaN until it arrives).
  std::array<double, kArms> start_lag_s{};
  /// sendGoal() to the goal becoming ACTIVE on the client (NaN until then).
  std::array<double, kArms> accept_latency_s{};
  /// Each arm's goal state when the next goals went out (or now, for the
  /// latest): "SUCCEEDED" for a goal that finished; "ACTIVE" for one the next
  /// move took over (a slowed profile); "PREEMPTED" after a stop.
  std::array<std::string, kArms> outcome{};
};

struct RosStats {
  long goals_sent = 0;               ///< per arm: one move sends two
  long late_starts = 0;              ///< moves whose call left less than lead_s before the start
  std::vector<RosMoveTiming> moves;  ///< one per go_to()/execute(), in order
};

class RosBackend final : public Backend {
 public:
  /// Connects to the master, subscribes to the joint states and waits (up to
  /// connect_timeout_s) for the first one and for both action servers.
  /// Throws Error("ros backend: ...") naming what did not answer.
  explicit RosBackend(Model model, const RosBackendConfig& cfg = {});
  ~RosBackend() override;
  RosBackend(const RosBackend&) = delete;
  RosBackend& operator=(const RosBackend&) = delete;

  std::string name() const override { return "ros"; }
  const Model& model() const override;
  /// The latest /robot/joint_states in model order. Throws when stale.
  JointVector observe() override;
  /// Moves slowly to q (see the file comment) and resets the clock to 0.
  void go_to(const JointVector& q) override;
  MoveResult execute(const MoveCommand& cmd) override;
  /// Cancels every goal (the arms hold); the next move needs go_to() again.
  void stop() override;
  void set_recording(double hz) override;

  /// The backend's clock [s]: 0 when go_to() returned (or at connection),
  /// or the clock given to set_clock().
  Seconds clock_s() const;
  /// Ties the dance to another clock, e.g. the music's playback position
  /// (audio::Player::position_s(), `robodance dance --play`): clock_s() reads
  /// track_time_s() (the track time heard now) instead of the seconds since
  /// go_to(), and each move's goals are stamped at the ROS time when that
  /// clock will read the move's start_s, re-anchored on every move, so a
  /// sound card drifting from the ROS clock never builds up. Call it after
  /// go_to(), which clears it; it is called on the thread calling execute().
  /// The clock standing still for clock_timeout_s while a move waits on it
  /// (the music stopped) is a fault, like any other.
  void set_clock(std::function<Seconds()> track_time_s) override;
  /// Time from a goal's stamp to the end of its profile at the longest,
  /// the part of each move's duration the goal may not use (see step 2).
  Seconds settle_s() const override;
  bool real_time() const override { return true; }
  bool interrupted() const override;
  /// Non-empty once the backend has stopped for a fault: why.
  std::string fault() const;
  RosStats stats() const;
  const RosBackendConfig& config() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace robodance::robot
