/// \file trajectory.hpp
/// What Baxter's Joint Trajectory Action Server commands for a goal
/// (baxter_interface 1.2 joint_trajectory_action.py + bezier.py, "bezier"
/// interpolation), as a trajectory that can be sampled at any time:
///  - a one-point goal gets the current position prepended at time 0;
///  - per joint, a cubic Bezier spline through the points: de Boor control
///    points of a natural spline in the point index (each segment is
///    parameterised 0..1 over its own time span), then the four Bezier
///    coefficients of each segment, computed as bezier.py does -- including
///    its quirk for goals of one or two segments, whose single de Boor point
///    is (6 x1 - x0) / 4: not translation invariant (a one-point goal to where
///    a joint already stands at 1 rad bulges by 0.05 rad) and, for two
///    segments, blind to the last point. goal_points() sends 11 points, where
///    the spline is the plain natural spline;
///  - velocities, when the goal has them, are a second spline dimension of
///    their own (the server's feed-forward), the last point's forced to 0;
///  - the server waits for the goal's start time, then commands the spline
///    at 100 Hz ticks (zero-order hold in between), then holds the last point:
///    for goal_time (0.1 s) while still checking the path tolerance, then
///    indefinitely until the next goal.
#pragma once
#include <array>
#include <vector>

#include "robodance/robot/command.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot {

struct JtasConfig {
  double rate_hz = 100.0;            ///< control loop rate of the server
  Seconds goal_time_s = 0.1;         ///< hold after the last point, still under the path tolerance
  Radians path_tolerance_rad = 0.35; ///< |commanded - measured| that aborts the goal (PATH_TOLERANCE_VIOLATED)
};

/// A commanded point: positions and velocity feed-forward.
struct CommandedPoint {
  JointVector q;      ///< [rad]
  JointVector qdot;   ///< [rad/s]
};

/// What the server(s) command: one goal for all joints, or one goal per arm
/// (Baxter has one action server per arm, so each arm's goal has its own
/// times), sampled over the whole robot.
class CommandedTrajectory {
 public:
  CommandedTrajectory() = default;
  /// One goal for all the joints of `current`, started at `start_s` [s] with
  /// the joints at `current`. Throws Error("trajectory: ...") for an empty
  /// goal, points of the wrong size, or times that do not increase.
  CommandedTrajectory(const JointVector& current, std::vector<TrajectoryPoint> goal, Seconds start_s,
                      const JtasConfig& cfg = {});
  /// One goal per arm (points of model.arm_dof(arm) joints), both with the stamp start_s.
  CommandedTrajectory(const Model& model, const JointVector& current,
                      std::array<std::vector<TrajectoryPoint>, kArms> arm_goals, Seconds start_s,
                      const JtasConfig& cfg = {});

  int nq() const { return nq_; }
  bool empty() const { return nq_ == 0; }
  Seconds start_s() const { return start_s_; }
  /// The last point's time of the longest goal, and plus goal_time: the path
  /// tolerance is checked until then.
  Seconds end_s() const;
  Seconds tolerance_end_s() const { return end_s() + cfg_.goal_time_s; }
  /// The same for the goal that commands joint i.
  Seconds end_s(int joint) const;
  Seconds tolerance_end_s(int joint) const { return end_s(joint) + cfg_.goal_time_s; }
  /// Where the goals end (the last points), for all joints.
  const JointVector& final_positions() const { return final_; }
  /// The goals' points (after prepending): goal(0) is the only one of a single
  /// goal, goal(0) and goal(1) are the left and right arm's.
  int goals() const { return int(groups_.size()); }
  const std::vector<TrajectoryPoint>& goal(int g = 0) const { return groups_.at(std::size_t(g)).points; }
  const JtasConfig& config() const { return cfg_; }

  /// The spline itself at absolute time t [s] (clamped to the first and last point).
  /// qdot: the velocity dimension when the goal has velocities, else the time
  /// derivative of the position spline.
  void spline(Seconds t, double* q, double* qdot) const;
  CommandedPoint spline(Seconds t) const;
  /// What the server commands at t: the spline at the latest tick <= t
  /// (ticks at start + k / rate_hz); before the start, the first point; once
  /// the ticks pass the last point's time, the last point.
  void command(Seconds t, double* q, double* qdot) const;
  CommandedPoint command(Seconds t) const;
  /// Index of the tick in force at t (-1 before the start).
  long tick_at(Seconds t) const;
  /// The command of tick k (k >= 0), written to q and qdot (nq() each). No allocation.
  void command_at_tick(long k, double* q, double* qdot) const;
  /// The same for goal g's joints only (written at their places in q, qdot).
  void command_at_tick(long k, int g, double* q, double* qdot) const;

 private:
  struct Group {
    int begin = 0, count = 0;      ///< the joints it commands
    bool has_velocities = false;
    std::vector<TrajectoryPoint> points;
    std::vector<double> times;     ///< time_from_start of each point
    std::vector<double> coeffs;    ///< each segment's cubic in the power basis [dim][segment][4][joint], dim 0 positions, 1 velocities
    /// The segment the last evaluation found: ticks come in order, so the
    /// next one is almost always in it or the one after (checked, so any
    /// order still gives the bisection's answer). A cache: not for two threads.
    mutable int hint = 0;
  };
  void add_group(int begin, const JointVector& current, std::vector<TrajectoryPoint> goal);
  void eval(double tau, double* q, double* qdot) const;
  void eval_group(const Group& g, double tau, double* q, double* qdot) const;

  int nq_ = 0;
  Seconds start_s_ = 0.0;
  JtasConfig cfg_;
  std::vector<Group> groups_;
  JointVector final_;
};

/// What Baxter's servers command for `cmd`: each arm's goal_points() (from
/// cmd.from, or `current` when the command has none), with the stamp
/// cmd.start_s, the arm at `current`.
CommandedTrajectory commanded_trajectory(const Model& model, const JointVector& current, const MoveCommand& cmd,
                                         int n_points = kGoalPoints, const JtasConfig& cfg = {});
/// The same stamped start_s instead (a command started late: only its stamp moves).
CommandedTrajectory commanded_trajectory(const Model& model, const JointVector& current, const MoveCommand& cmd,
                                         Seconds start_s, int n_points, const JtasConfig& cfg);

/// The de Boor control points of bezier.py's natural cubic spline through
/// x[0..N] (N >= 1 segments): N + 3 values. Exposed for tests.
std::vector<double> de_boor_control_points(const std::vector<double>& x);
/// The four Bezier coefficients of each of the N segments (4 N values), from x and
/// its de Boor points, as bezier.py's bezier_coefficients.
std::vector<double> bezier_coefficients(const std::vector<double>& x, const std::vector<double>& d);

}  // namespace robodance::robot
