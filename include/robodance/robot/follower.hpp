/// \file follower.hpp
/// Baxter's Joint Trajectory Action Server as every simulated plant runs it
/// (the kinematic and MuJoCo backends, `robodance sim-robot`), and the one
/// verdict on a move that every backend gives. One copy, so the three plants
/// cannot drift apart in what a goal does or how a move is judged.
///
/// The server's semantics (baxter_interface joint_trajectory_action.py), per
/// arm (Baxter has one server per arm):
///  - a goal waits for its stamp, holding what was commanded before;
///  - then its spline (trajectory.hpp) is commanded at 100 Hz ticks;
///  - a joint whose error |commanded - measured| reaches the path tolerance
///    aborts its arm's goal: the arm holds where it is;
///  - goal_time after the last point the goal is over and the arm holds the
///    last point; a new goal preempts the running one; stop holds in place.
/// The follower keeps only the server's state: the plant steps its joints
/// and asks for the command in force (r(), v_ff()) at its own times.
#pragma once
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/trajectory.hpp"

namespace robodance::robot {

/// What the server does with a move and how the move is judged: one set of
/// numbers for every simulated plant (the ROS backend, a client of the real
/// server, keeps its own reach tolerance in RosBackendConfig).
struct FollowerConfig {
  /// The server's tick rate, its hold after the last point (goal_time_s: how
  /// long the arm has to settle, still under the path tolerance) and the path
  /// tolerance.
  JtasConfig jtas;
  /// "Reached": every joint of the arm within this of the target at the
  /// deadline. 0.05 rad (2.9 deg), looser than Baxter's SDK "at pose"
  /// 0.0087 rad: that one is a settle tolerance for precise placement, an arm
  /// still settling its last half degree on the beat has danced the pose.
  Radians reach_tolerance_rad = 0.05;
  /// A command checked from a position farther than this from the measured
  /// one is refused: its collision check does not hold for this start.
  Radians from_tolerance_rad = 1e-6;
  int goal_points = kGoalPoints;  ///< points per arm goal (goal_points(), command.hpp)
  void validate(const char* what) const;  ///< throws Error(what, "<field> must be ...")
};

/// Per arm: every joint of the arm within `tolerance` of `target` at q.
std::array<bool, kArms> reached(const Model& model, const JointVector& q, const JointVector& target, Radians tolerance);

/// What every plant refuses before running a move: a target of the wrong
/// size or not finite, no duration, a start before the plant's clock (the
/// server would skip ahead), a start position (cmd.from) of the wrong size.
/// Throws Error(what, ...).
void check_move_command(const Model& model, const MoveCommand& cmd, Seconds clock_s, const char* what);

/// The refusal when a command was checked from another position than where
/// the arms are (`q` at `t_s`); empty when it was made from here.
std::string from_mismatch(const Model& model, const MoveCommand& cmd, const JointVector& q, Seconds t_s,
                          Radians tolerance);

/// The server state of both arms (mutable; one per plant). Allocates only
/// when a goal starts.
class TrajectoryFollower {
 public:
  /// Holding `q0` (model.nq()), no goal.
  TrajectoryFollower(const Model& model, const FollowerConfig& cfg, const JointVector& q0);

  /// No goal on either arm: every joint commanded to q, still (go_to, stop).
  void hold(const JointVector& q);
  /// Ends `arm`'s goal (preempted, cancelled): it holds at q (whole robot) now.
  void hold(Arm arm, const JointVector& q);
  /// Both arms' goals for a move: each arm's goal_points() of cmd (from
  /// cmd.from, or `current`), stamped `start_s`, from the joints at `current`.
  void start(const Model& model, const JointVector& current, const MoveCommand& cmd, Seconds start_s);
  /// One arm's goal (points of the arm's joints), stamped start_s, the arm's
  /// joints at `arm_current`; per-joint path tolerances (empty: the config's;
  /// +inf: unchecked). Preempts the arm's goal. Throws Error("trajectory: ...").
  void start(Arm arm, const JointVector& arm_current, std::vector<TrajectoryPoint> points, Seconds start_s,
             const JtasConfig& jtas, const std::vector<double>& path_tolerance = {});

  /// Brings the server to time t: goals whose hold is over end (their arms
  /// hold the last point), and r(), v_ff() and tolerance() become what is in
  /// force at t. Times must not go backwards between starts.
  void update(Seconds t);
  /// The path check at t of the measured joints q (model.nq()) against the
  /// command in force (update(t) first): an arm with a joint at or beyond its
  /// tolerance aborts and holds at q; why is appended to `fault` ("; " between
  /// two). Returns whether an arm aborted.
  bool check_path(Seconds t, const double* q, std::string& fault);

  const std::vector<double>& r() const { return r_; }         ///< commanded positions [rad]
  const std::vector<double>& v_ff() const { return v_ff_; }   ///< velocity feed-forward [rad/s]
  /// Per joint, the path tolerance it is held to at the last update (+inf:
  /// not checked: no goal, not started, aborted, or past its hold).
  const std::vector<double>& tolerance() const { return tolerance_; }

  bool active() const { return active_[0] || active_[1]; }  ///< a goal (started or waiting) on either arm
  bool active(Arm a) const { return active_[std::size_t(a)]; }
  bool aborted(Arm a) const { return aborted_[std::size_t(a)]; }
  /// The earliest stamp after t of a goal still waiting for it, as of the
  /// last update(t); +inf when none.
  Seconds next_start_s() const { return pending_start_s_; }
  /// The next time after t at which the command may change (a goal's stamp
  /// or its next tick); +inf when no goal is active.
  Seconds next_change_s(Seconds t) const;
  const JointVector& held() const { return hold_; }  ///< commanded where no goal is in force

  /// What update() and check_path() change (not the goals: start() does),
  /// to put the server back after a wait whose command is then refused.
  /// Reusing one Snapshot allocates nothing once it has been filled.
  struct Snapshot {
    std::array<bool, kArms> active{}, aborted{}, tol_on{};
    std::array<long, kArms> tick{};
    bool move = false;
    long move_tick = -2;
    Seconds pending_start_s = 0.0;
    JointVector hold;
    std::vector<double> r, v_ff, tolerance;
  };
  void save(Snapshot& s) const;
  /// Back to `s`, taken since the last start().
  void restore(const Snapshot& s);
  const FollowerConfig& config() const { return cfg_; }

 private:
  struct ArmGoal {
    /// A move's goals (start() of a MoveCommand) are one trajectory of both
    /// arms, both_, evaluated in one go while the two arms tick together;
    /// an arm's own goal (sim-robot's servers) is `own`.
    bool shared = false;
    int group = 0;                  ///< the arm's goal in both_
    CommandedTrajectory own;
    Seconds start_s = 0.0, tolerance_end_s = 0.0;
    std::vector<double> tolerance;  ///< per joint of the arm
    long tick = -2;                 ///< the tick whose command is in r_ (-2: none)
  };
  void refresh_tolerance(int a, bool on);
  void command_hold(int a);              ///< arm a commanded to hold_, still
  void hold_at(int a, const double* q);  ///< arm a holds q (the whole robot's joints) from now
  void update_move(Seconds t);
  void end_move();
  const CommandedTrajectory& traj(const ArmGoal& g) const { return g.shared ? both_ : g.own; }
  void command_arm(int a, long k);

  FollowerConfig cfg_;
  std::vector<std::string> names_;  ///< of the joints, for the fault text
  std::array<int, kArms> begin_{}, end_{};
  std::array<ArmGoal, kArms> goal_;
  CommandedTrajectory both_;
  /// Both arms follow both_ as one move (start() of a MoveCommand, neither
  /// arm stopped or given its own goal since): updated as one, as Baxter's two
  /// servers tick together on one stamp, the goal over for both at its end.
  bool move_ = false;
  long move_tick_ = -2;
  Seconds move_start_s_ = 0.0, move_end_s_ = 0.0;
  Seconds pending_start_s_ = std::numeric_limits<double>::infinity();
  std::array<bool, kArms> active_{false, false}, aborted_{false, false}, tol_on_{false, false};
  JointVector hold_;  ///< commanded where no goal is in force (or an aborted arm's)
  std::vector<double> r_, v_ff_, tolerance_;
};

}  // namespace robodance::robot
