// The one move step (move.hpp).
#include "robodance/learn/move.hpp"

namespace robodance::learn {

const char* to_string(Outcome o) {
  switch (o) {
    case Outcome::both: return "both";
    case Outcome::one: return "one";
    case Outcome::neither: return "neither";
    case Outcome::contact: return "contact";
    case Outcome::refused: return "refused";
  }
  return "?";
}

Outcome outcome_of(const robot::MoveResult& r) {
  if (r.contact) return Outcome::contact;
  const int n = int(r.reached[0]) + int(r.reached[1]);
  return n == 2 ? Outcome::both : n == 1 ? Outcome::one : Outcome::neither;
}

double reward_of(Outcome o) {
  switch (o) {
    case Outcome::both: return 2.0;
    case Outcome::one: return 1.0;
    default: return -1.0;
  }
}

bool is_reward(double r) {
  for (Outcome o : {Outcome::both, Outcome::one, Outcome::neither, Outcome::contact, Outcome::refused})
    if (r == reward_of(o)) return true;
  return false;
}

MoveRecord play_move(robot::Backend& backend, const robot::JointVector& from, const robot::JointVector& target,
                     Seconds start_s, Seconds duration_s, const robot::CommandConfig& gate, robot::PathMemo& paths) {
  const robot::Model& model = backend.model();
  MoveRecord rec;
  // The swept path first: a contact is the gate's refusal, the one answer
  // that is a move's outcome rather than an error.
  if (const std::optional<robot::Contact>& c =
          paths.check(from, target, robot::move_profiles(model, from, target, duration_s, gate))) {
    rec.refused_by = *c;
    return rec;
  }
  rec.command.emplace(robot::make_move_command(model, from, target, start_s, duration_s, gate, paths));
  rec.result = backend.execute(*rec.command);
  rec.outcome = outcome_of(rec.result);
  rec.reward = reward_of(rec.outcome);
  return rec;
}

}  // namespace robodance::learn
