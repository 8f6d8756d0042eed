/// \file choreography.hpp
/// The dance (the paper, section 6): from the learned Q table, along the
/// beats of the track. The arms start at "home" (pose 0) at the start of the
/// track (the backend's clock 0); the first move starts on the first beat --
/// on the first downbeat when the tracker found the bars -- and every move
/// spans the next beats_per_move (4) beats of the tracked beat times:
/// start = beat[i], deadline = beat[i + 4], so a tempo that drifts or changes
/// is followed move by move. Moves go on while the track has 4 more beats.
///
/// Each move goes to the backend (its safety gate first), and its reward is
/// scored as in learning: +2 both arms on the pose at the deadline, +1 one,
/// -1 neither (or a contact).
///
/// Policies:
///  - greedy: the paper's -- the action of highest Q (QTable::best_action).
///    It soon settles into a cycle of 2 to 4 poses.
///  - varied: beyond the paper. Among the moves the table expects a +2 from
///    -- those that earned +2 every time learning tried them
///    (QTable::mean_reward); for a table without observations (a CSV), those
///    whose Q is within varied_tolerance of the state's best -- take the pose
///    used longest ago (never used first), ties broken by a seeded generator;
///    with no such move, the greedy one. This keeps the dance moving through
///    the poses while still playing moves the robot can make.
/// When the gate refuses the chosen move (a colliding path from where the
/// arms are), the next one in the policy's order is taken; when it refuses
/// all, the arms hold for that move (reward -1, DanceMove::held).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "robodance/beat/beats.hpp"
#include "robodance/learn/qlearning.hpp"
#include "robodance/learn/qtable.hpp"
#include "robodance/robot/backend.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::dance {

enum class Policy { greedy, varied };
Policy parse_policy(const std::string& name);  ///< "greedy" | "varied"; throws Error
const char* to_string(Policy p);

struct ChoreographyConfig {
  Policy policy = Policy::greedy;
  int beats_per_move = 4;          ///< the paper's "in 4 beats"
  int start_pose = 0;              ///< "home"
  std::uint64_t seed = 1;          ///< of the varied policy's tie breaks
  double varied_tolerance = 0.5;   ///< without observations: Q below the state's best by at most this is a candidate
  double record_hz = 100.0;        ///< trace rate asked of the backend (0: no trace)
  robot::CommandConfig command;    ///< the safety gate's settings
  /// > 0 on a real robot: the part of each move's beats its backend cannot
  /// give the arms (RosBackend::settle_s()). The moves that fit in what is
  /// left are then preferred: a move that cannot arrive leaves the arms
  /// moving when the next is sent, which the robot refuses.
  Seconds move_margin_s = 0.0;
};

// What a dance file (a choreography, a session log) may hold. Beyond these a
// file is broken, not a dance: `render` would draw a 1e9 s dance frame by
// frame for ever, or a robot posed from angles no arm can take.

/// The longest dance a file may describe: a day, far beyond any track or
/// session, yet finite, so the video's frames and the re-simulated motion
/// (100 Hz) stay bounded.
inline constexpr Seconds kMaxDanceLength_s = 24.0 * 3600.0;
/// The fastest tempo a file may give: well above the trackers' ranges (at
/// most 240 BPM), below which a move still lasts a few video frames.
inline constexpr Bpm kMaxTempo_bpm = 1000.0;
/// No arm joint turns further than a full turn either way: the bound a file's
/// angles are held to where the robot's model (and its tighter limits) is
/// not known yet; render checks them against the model's own limits.
inline constexpr Radians kMaxJointAngle_rad = 2.0 * 3.14159265358979323846;
/// The largest dance file read: a day of live session at 240 BPM (a beat
/// line each beat, a move line each four) takes about 60 MB.
inline constexpr std::size_t kMaxDanceFileBytes = std::size_t(256) << 20;

/// Whether a move of a dance file left the arms on its "to" pose, so that
/// the next move, which starts from the pose nearest the arms (choreograph(),
/// LiveDancer), must start there. A hold leaves them where they were; a +2
/// without a fault leaves both arms within the reach tolerance (0.05 rad) of
/// its pose, nearer to it than to any other of a set whose poses are over
/// twice that apart (the shipped ones: 0.5 rad at least). After a +1, a -1
/// or a fault the arms fell short and may be nearest any pose.
bool leaves_arms_on_its_pose(double reward, bool held, bool faulted);

struct DanceMove {
  Seconds start_s = 0.0;      ///< a beat
  Seconds end_s = 0.0;        ///< the deadline, beats_per_move beats later
  int from = 0, to = 0;       ///< pose indices (from: nearest to the arms at the start)
  std::string from_name, to_name;
  double reward = 0.0;
  learn::Outcome outcome = learn::Outcome::neither;
  bool held = false;          ///< every candidate refused by the gate: the arms held
  std::string fault;          ///< the backend's, if the move was stopped
};

struct Choreography {
  Bpm bpm = 0.0;                          ///< the track's tempo (Beats::bpm)
  int beats_per_move = 4;
  Policy policy = Policy::greedy;
  std::vector<std::string> pose_names;    ///< of the pose set danced
  std::vector<DanceMove> moves;
  Seconds duration_s = 0.0;               ///< of the track
  std::string backend;                    ///< name of the backend that danced it
  std::vector<std::string> joint_names;   ///< of the trace
  std::vector<robot::JointSample> trace;  ///< measured motion at record_hz, from 0 s to the last deadline
  /// The file it was read from (read_choreography); "" when danced here.
  /// Errors found later, when its pose names meet a pose set, name it.
  std::string source;

  /// Fraction of the moves with this reward (0 when there are none).
  double fraction_with_reward(double reward) const;
  /// Distinct target poses of the moves.
  int distinct_poses() const;
  /// The smallest number of distinct target poses over every full minute of
  /// moves (a sliding window of 60 s of move starts); over the whole dance
  /// scaled to a minute when it is shorter than one.
  double distinct_poses_per_minute() const;
};

/// Dances `table` on `backend` along `beats`. Throws Error when the table was
/// not made for `poses`, when the track has no beats (silent), or for a
/// backend error; a track with fewer than beats_per_move + 1 beats gives no moves.
Choreography choreograph(robot::Backend& backend, const robot::PoseSet& poses, const learn::QTable& table,
                         const beat::Beats& beats, const ChoreographyConfig& cfg = {});

/// The beat period [s] to learn a track with: a quarter of its tight 4-beat
/// windows (the 5th percentile of beat[i + 4] - beat[i] over the windows the
/// dance will use), so a move learned +2 still fits where the tempo runs a
/// little fast; 60 / bpm when the track has too few beats. On a steady track
/// this is its beat period; on one that drifts, the period of its fast part.
Seconds learning_beat_period(const beat::Beats& beats, int beats_per_move = 4);

/// The index of the first beat a dance starts on: the beat nearest the first
/// downbeat when there is one (within half a beat), else 0.
int first_move_beat(const beat::Beats& beats);

}  // namespace robodance::dance
