/// \file backend.hpp
/// The robot interface every backend implements -- the kinematic simulator,
/// MuJoCo, and the real Baxter over ROS -- in the manner of ros_control's
/// read/write contract: observe the measured joints, execute one timed move,
/// report what the joints did. Safety is checked where the command is made
/// (robot/command.hpp), before any backend sees it.
#pragma once
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "robodance/error.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot {

/// One move of the dance: from wherever the arms are to `target`, starting at
/// `start_s` (a beat, on the backend's clock) and due at start_s + duration_s
/// (4 beats). Made only by make_move_command() (command.hpp), which checks
/// it, and immutable after: a backend never sees a command the gate did not pass.
struct MoveCommand {
  const JointVector target;       ///< [rad] (model.nq())
  const Seconds start_s = 0.0;
  const Seconds duration_s = 0.0;
  /// The measured position the command was checked from [rad] (model.nq()):
  /// its collision check holds for this start only, so a backend refuses the
  /// command when the arms are elsewhere.
  const JointVector from;
  /// Length of each arm's commanded motion [s] (one JTAS goal per arm):
  /// duration_s, or longer when the velocity rule slowed that arm's goal (the
  /// arm then arrives after the deadline; command.hpp).
  const std::array<Seconds, kArms> profile_s{0.0, 0.0};

  MoveCommand(const MoveCommand&) = default;
  MoveCommand& operator=(const MoveCommand&) = delete;

 private:
  friend struct MoveCommandFactory;  // command.cpp, behind make_move_command()
  MoveCommand(JointVector target_, Seconds start, Seconds duration, JointVector from_,
              std::array<Seconds, kArms> profile)
      : target(std::move(target_)), start_s(start), duration_s(duration), from(std::move(from_)), profile_s(profile) {}
};

struct JointSample {
  Seconds t_s = 0.0;
  JointVector q;            ///< measured [rad]
};

/// What the joints did during one move.
struct MoveResult {
  std::array<bool, kArms> reached{false, false};  ///< every joint of the arm within tolerance at the deadline
  bool contact = false;     ///< the arms touched each other or the body (physics and real robot)
  JointVector q_end;        ///< measured at the deadline
  std::vector<JointSample> trace;  ///< measured motion, when recording was asked for
  std::string fault;        ///< non-empty when the move was stopped (abort, lost state): why
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  virtual const Model& model() const = 0;
  /// The measured joint angles now [rad] (model.nq()).
  virtual JointVector observe() = 0;
  /// Brings the arms to q before a dance: a simulator places them, a real
  /// robot moves there slowly. The backend's clock (MoveCommand::start_s)
  /// reads 0 s when go_to returns: a dance or a learning run counts its time
  /// from there (a dance: from the start of the track).
  virtual void go_to(const JointVector& q) = 0;
  /// Runs one move to its deadline and reports. Simulators compute it as fast
  /// as they can; a real robot takes real time.
  virtual MoveResult execute(const MoveCommand& cmd) = 0;
  /// Stops: no further motion, the arms hold where they are.
  virtual void stop() = 0;
  /// Record the measured motion at `hz` into MoveResult::trace (0: off).
  virtual void set_recording(double hz) = 0;

  /// Whether moves take real time (the real robot): a simulator computes
  /// them as fast as it can, on its commands' own clock.
  virtual bool real_time() const { return false; }
  /// The part of each move's duration the backend cannot give the arms (a
  /// real robot's latency and settling, RosBackend); 0 for a simulator.
  virtual Seconds settle_s() const { return 0.0; }
  /// Whether the user asked the backend to stop (Ctrl-C on the real robot,
  /// which then stops the arms and fails the move under way): a long run
  /// on it ends there and keeps what it has, rather than losing it.
  virtual bool interrupted() const { return false; }
  /// Ties the clock of a real-time backend to `clock_s` (the music's, so a
  /// move stamped at a track time starts when that time is heard). A
  /// simulator has no clock to tie: Error.
  virtual void set_clock(std::function<Seconds()> clock_s) {
    (void)clock_s;
    throw Error(name() + " backend", "runs on its commands' own clock; only a real-time backend follows another");
  }
};

}  // namespace robodance::robot
