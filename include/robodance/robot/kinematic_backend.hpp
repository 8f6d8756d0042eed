/// \file kinematic_backend.hpp
/// The default backend ("kinematic"): Baxter's Joint Trajectory Action Server
/// (trajectory.hpp) driving ideal position servos that are limited in velocity
/// and acceleration. No dynamics, no contacts (the command gate keeps moves
/// collision-free); fast enough to learn 1000 moves in milliseconds.
///
/// Per move: each arm's goal_points() go to the simulated JTAS of that arm
/// (follower.hpp: the server every simulated plant shares); each joint's
/// servo (servo.hpp: the law sim-robot shares) follows the server's 100 Hz
/// commands, stepped at servo_hz with exact integration of a constant
/// acceleration per step. Stepping at 100 Hz, the rate of the JTAS's
/// commands, instead of a real servo's 1 kHz: every step is integrated
/// exactly (a constant acceleration), so the finer step would only resolve
/// the corners of the saturations, not change where the arm is on the beat;
/// it is what keeps 1000 learning moves within tens of milliseconds
/// (bench/dance_bench.cpp measures it, and the 1 kHz difference).
///
/// "Reached", the path tolerance that aborts an arm's goal (the arm then
/// holds where it is and MoveResult::fault says why): FollowerConfig.
///
/// Recording: MoveResult::trace holds the samples at multiples of 1 / hz on
/// the clock in [clock when execute() was called, deadline), so the traces of
/// consecutive moves join into one evenly spaced series from 0 s.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/follower.hpp"
#include "robodance/robot/servo.hpp"
#include "robodance/robot/trajectory.hpp"

namespace robodance::robot {

struct KinematicConfig {
  ServoConfig servo;          ///< the joints' servo law
  FollowerConfig follower;    ///< the trajectory server and the verdict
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
  void servo_step(double dt, std::string& fault);

  const Model model_;
  const KinematicConfig cfg_;
  const ServoLaw law_;

  // State.
  JointVector q_, qdot_;
  Seconds clock_s_ = 0.0;
  double record_hz_ = 0.0;
  TrajectoryFollower follower_;
  JointVector q_next_, qdot_next_;  ///< the servo's output, swapped in
  // What execute() puts back when a command is refused at its stamp.
  JointVector q_saved_, qdot_saved_;
  TrajectoryFollower::Snapshot saved_;
};

}  // namespace robodance::robot
