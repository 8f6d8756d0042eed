/// \file move.hpp
/// One move of the dance as every caller plays it -- learning, the offline
/// choreography, the live dancer, the re-simulation of a saved dance: through
/// the safety gate (robot/command.hpp) to the backend, scored with the
/// paper's reward. One function, so the four cannot drift apart in what the
/// gate refuses or what a move earns.
#pragma once
#include <optional>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/command.hpp"

namespace robodance::learn {

/// What happened in one move, and its reward.
enum class Outcome { both, one, neither, contact, refused };
const char* to_string(Outcome o);
Outcome outcome_of(const robot::MoveResult& r);
/// The paper's reward (section 5.4): +2 both arms reached the pose within the
/// window, +1 one arm, -1 neither; -1 for a contact and a refused move.
double reward_of(Outcome o);
/// True when r is a reward reward_of() gives (what a dance file may hold).
bool is_reward(double r);

/// One played (or refused) move.
struct MoveRecord {
  /// The gate found the swept path touching the other arm or the body:
  /// nothing was sent, the arms did not move (outcome refused, reward -1).
  std::optional<robot::Contact> refused_by;
  std::optional<robot::MoveCommand> command;  ///< what the backend ran (absent when refused)
  robot::MoveResult result;                   ///< what the joints did (empty when refused)
  Outcome outcome = Outcome::refused;
  double reward = -1.0;
  bool refused() const { return refused_by.has_value(); }
};

/// Plays the move from `from` (where the arms are at start_s) to `target`,
/// stamped start_s, due duration_s later, behind the gate `gate` (its path
/// checks answered through `paths`, made for the same model and collision
/// config). A colliding path is a refusal (returned, not thrown); anything
/// else the gate rejects, and every backend error, throws Error.
MoveRecord play_move(robot::Backend& backend, const robot::JointVector& from, const robot::JointVector& target,
                     Seconds start_s, Seconds duration_s, const robot::CommandConfig& gate, robot::PathMemo& paths);

}  // namespace robodance::learn
