/// \file kinematic_backend.hpp
/// The default backend ("kinematic"): Baxter's Joint Trajectory Action Server
/// (trajectory.hpp) driving ideal position servos that are limited in velocity
/// and acceleration. No dynamics, no contacts (the command gate keeps moves
/// collision-free); fast enough to learn 1000 moves in milliseconds.
///
/// Per move: each arm's goal_points() go to a simulated JTAS of that arm
/// (commanded_trajectory());
/// each joint's servo follows the server's 100 Hz commands with a saturated
/// tracker, stepped at servo_hz with exact integration of a constant
/// acceleration per step:
///     e      = commanded - q
///     v_fb   = sign(e) min(k_p |e|, sqrt(2 a |e|))    (can always brake in time)
///     v_des  = clamp(v_ff + v_fb, +-v_max), also braking before the joint limits
///     a_step = clamp((v_des - qdot) / dt, +-a_max)
/// so the simulated joints never exceed their velocity, acceleration or
/// position limits. Stepping at 100 Hz, the rate of the JTAS's commands,
/// instead of a real servo's 1 kHz: every step is integrated exactly (a
/// constant acceleration), so the finer step would only resolve the corners
/// of the saturations, not change where the arm is on the beat; it is what
/// keeps 1000 learning moves within tens of milliseconds
/// (bench/dance_bench.cpp measures it, and the 1 kHz difference).
///
/// "Reached" (MoveResult::reached): every joint of the arm within
/// reach_tolerance_rad of the target at the deadline. 0.05 rad (2.9 deg), looser
/// than Baxter's SDK "at pose" 0.0087 rad: that one is a settle tolerance for
/// precise placement, an arm still settling its last half degree on the beat
/// has danced the pose.
///
/// Like the JTAS, a joint whose tracking error reaches the path tolerance
/// (0.35 rad) aborts its arm's goal: that arm holds where it is and
/// MoveResult::fault says why.
///
/// Recording: MoveResult::trace holds the samples at multiples of 1 / hz on
/// the clock in [clock when execute() was called, deadline), so the traces of
/// consecutive moves join into one evenly spaced series from 0 s.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/trajectory.hpp"

namespace robodance::robot {

struct KinematicConfig {
  double servo_hz = 100.0;                 ///< servo steps per second (see the file comment)
  double position_gain_per_s = 20.0;       ///< k_p of the tracker [1/s]
  /// [rad/s^2] for joints whose Model::limits().acceleration is 0: what Baxter's
  /// shoulder can give with an outstretched arm (see robot::baxter()).
  double default_acceleration = 5.0;
  Radians reach_tolerance_rad = 0.05;      ///< see the file comment
  /// A command checked from a position farther than this from the measured
  /// one is refused: its collision check does not hold for this start.
  Radians from_tolerance_rad = 1e-6;
  int goal_points = 11;                    ///< points per JTAS goal (goal_points())
  JtasConfig jtas;
};

class KinematicBackend final : public Backend {
 public:
  /// Starts at rest at the middle of every joint's range, clock 0.
  explicit KinematicBackend(Model model, const KinematicConfig& cfg = {});

  std::string name() const override { return "kinematic"; }
  const Model& model() const override { return model_; }
  JointVector observe() override { return q_; }
  /// Places the arms at q (within the limits, else Error), at rest; clock 0.
  void go_to(const JointVector& q) override;
  /// Throws Error("kinematic backend: ...") for a command of the wrong size,
  /// one starting before the clock (the JTAS would jump), or one checked from
  /// another position than where the arms are at its stamp (an arm still
  /// moving when a later-stamped command was made); a refused command leaves
  /// the backend as it was.
  MoveResult execute(const MoveCommand& cmd) override;
  /// An ideal stop: velocities to zero, the arms hold where they are.
  void stop() override;
  void set_recording(double hz) override;

  Seconds now() const { return clock_s_; }
  const JointVector& velocity() const { return qdot_; }
  const KinematicConfig& config() const { return cfg_; }

 private:
  void advance_to(Seconds t_end, std::vector<JointSample>* trace, std::string& fault);
  void update_command();
  void check_path_tolerance(std::string& fault);
  void update_tolerances();
  void servo_step(double dt, std::string& fault);

  const Model model_;
  const KinematicConfig cfg_;
  std::vector<double> v_max_, a_max_, lower_, upper_;  ///< per joint
  std::array<int, kArms> arm_begin_{}, arm_end_{};

  // State.
  JointVector q_, qdot_;
  Seconds clock_s_ = 0.0;
  double record_hz_ = 0.0;
  CommandedTrajectory active_;   ///< the goal in force (empty: holding hold_)
  bool has_active_ = false;
  Seconds tolerance_end_all_s_ = 0.0;               ///< active_.tolerance_end_s()
  std::array<Seconds, kArms> tolerance_end_s_{};    ///< ... of each arm's goal
  std::array<bool, kArms> aborted_{false, false};
  JointVector hold_;             ///< commanded position when no goal (or an aborted arm's) is in force
  // The command in force (scratch, no allocation per step).
  std::vector<double> r_, v_ff_;
  long tick_ = -2;
  // The path tolerance each joint's error is held to this step (+inf: not
  // checked), asked inside the servo loop; per arm, whether it is filled in.
  std::vector<double> tolerance_;
  std::array<bool, kArms> tolerance_on_{false, false};
  JointVector q_next_, qdot_next_;  ///< the servo's output, swapped in
};

}  // namespace robodance::robot
