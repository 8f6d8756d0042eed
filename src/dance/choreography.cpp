#include "robodance/dance/choreography.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance {
namespace {

const char* const kWhat = "dance";

/// Every other pose of state s in the order the policy wants them.
std::vector<int> preference(Policy policy, const learn::QTable& table, int s, const std::vector<long>& last_used,
                            double tolerance, std::mt19937_64& rng) {
  const int n = table.size();
  std::vector<int> order;
  for (int a = 0; a < n; ++a)
    if (a != s) order.push_back(a);
  // Greedy: highest Q first, ties to the lowest index (as best_action).
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return table.value(s, x) > table.value(s, y); });
  if (policy == Policy::greedy || order.empty()) return order;
  // Candidates first (kept in greedy order among the rest).
  const double best = table.value(s, order.front());
  const bool observed = table.has_observations();
  const auto cut = std::stable_partition(order.begin(), order.end(), [&](int a) {
    return observed ? table.visits(s, a) > 0 && table.mean_reward(s, a) == 2.0
                    : table.value(s, a) >= best - tolerance;
  });
  if (cut == order.begin()) return order;  // no candidate: greedy
  // Among the candidates: the pose used longest ago first, then a seeded draw.
  std::vector<std::pair<std::uint64_t, int>> keyed;
  for (auto it = order.begin(); it != cut; ++it) keyed.emplace_back(rng(), *it);
  std::sort(keyed.begin(), keyed.end(), [&](const auto& x, const auto& y) {
    const long ux = last_used[std::size_t(x.second)], uy = last_used[std::size_t(y.second)];
    return ux != uy ? ux < uy : x.first < y.first;
  });
  std::vector<int> out;
  for (const auto& k : keyed) out.push_back(k.second);
  out.insert(out.end(), cut, order.end());
  return out;
}

void check_beats(const beat::Beats& beats) {
  if (beats.silent || beats.times_s.empty()) throw Error(kWhat, "the track has no beats to dance to");
  for (std::size_t i = 0; i < beats.times_s.size(); ++i) {
    const double t = beats.times_s[i];
    if (!std::isfinite(t) || t < 0.0) throw Error(kWhat, "beat " + std::to_string(i) + " is not a time >= 0");
    if (i > 0 && !(t > beats.times_s[i - 1])) throw Error(kWhat, "beat times must increase (beat " + std::to_string(i) + ")");
  }
}

}  // namespace

Policy parse_policy(const std::string& name) {
  if (name == "greedy") return Policy::greedy;
  if (name == "varied") return Policy::varied;
  throw Error("policy '" + name + "'", "unknown (expected greedy or varied)");
}

const char* to_string(Policy p) { return p == Policy::greedy ? "greedy" : "varied"; }

double Choreography::fraction_with_reward(double reward) const {
  if (moves.empty()) return 0.0;
  const auto n = std::count_if(moves.begin(), moves.end(), [&](const DanceMove& m) { return m.reward == reward; });
  return double(n) / double(moves.size());
}

int Choreography::distinct_poses() const {
  std::set<int> seen;
  for (const DanceMove& m : moves)
    if (!m.held) seen.insert(m.to);
  return int(seen.size());
}

double Choreography::distinct_poses_per_minute() const {
  if (moves.empty()) return 0.0;
  const Seconds first = moves.front().start_s, last_end = moves.back().end_s;
  constexpr Seconds kMinute = 60.0;
  if (last_end - first < kMinute) return distinct_poses() * kMinute / (last_end - first);
  int worst = std::numeric_limits<int>::max();
  for (std::size_t i = 0; i < moves.size() && moves[i].start_s + kMinute <= last_end; ++i) {
    std::set<int> seen;
    for (std::size_t j = i; j < moves.size() && moves[j].start_s < moves[i].start_s + kMinute; ++j)
      if (!moves[j].held) seen.insert(moves[j].to);
    worst = std::min(worst, int(seen.size()));
  }
  return double(worst);
}

int first_move_beat(const beat::Beats& beats) {
  if (beats.downbeats_s.empty() || beats.times_s.size() < 2) return 0;
  const double d = beats.downbeats_s.front();
  int best = 0;
  for (int i = 1; i < int(beats.times_s.size()); ++i)
    if (std::abs(beats.times_s[std::size_t(i)] - d) < std::abs(beats.times_s[std::size_t(best)] - d)) best = i;
  // Half of the local beat period: a downbeat that falls on no beat is ignored.
  const std::size_t j = std::size_t(std::min(best, int(beats.times_s.size()) - 2));
  const double half = 0.5 * (beats.times_s[j + 1] - beats.times_s[j]);
  return std::abs(beats.times_s[std::size_t(best)] - d) <= half ? best : 0;
}

Seconds learning_beat_period(const beat::Beats& beats, int beats_per_move) {
  util::require(beats_per_move >= 1, kWhat, "beats_per_move", ">= 1", beats_per_move);
  const std::vector<Seconds>& t = beats.times_s;
  const std::size_t k = std::size_t(beats_per_move);
  std::vector<Seconds> windows;
  for (std::size_t i = std::size_t(first_move_beat(beats)); i + k < t.size(); i += k) windows.push_back(t[i + k] - t[i]);
  if (windows.empty()) {
    if (!(beats.bpm > 0.0)) throw Error(kWhat, "the track has neither beats nor a tempo");
    return 60.0 / beats.bpm;
  }
  const std::size_t p5 = windows.size() / 20;  // the 5th percentile, rounded down
  std::nth_element(windows.begin(), windows.begin() + std::ptrdiff_t(p5), windows.end());
  return windows[p5] / double(beats_per_move);
}

Choreography choreograph(robot::Backend& backend, const robot::PoseSet& poses, const learn::QTable& table,
                         const beat::Beats& beats, const ChoreographyConfig& cfg) {
  table.check_matches(poses, "Q table");
  check_beats(beats);
  util::require(cfg.beats_per_move >= 1, kWhat, "beats_per_move", ">= 1", cfg.beats_per_move);
  if (cfg.start_pose < 0 || cfg.start_pose >= poses.size())
    util::field_error(kWhat, "start_pose", "a pose index in 0.." + util::check_value(poses.size() - 1), cfg.start_pose);
  util::require(cfg.varied_tolerance >= 0.0, kWhat, "varied_tolerance", ">= 0", cfg.varied_tolerance);
  const robot::Model& model = backend.model();
  for (const robot::Pose& p : poses.poses)
    if (p.q.size() != model.nq())
      util::size_error(kWhat, "pose '" + p.name + "': the " + model.name + " model needs", std::size_t(model.nq()),
                       std::size_t(p.q.size()), "joint angles");

  Choreography out;
  out.bpm = beats.bpm;
  out.beats_per_move = cfg.beats_per_move;
  out.policy = cfg.policy;
  for (const robot::Pose& p : poses.poses) out.pose_names.push_back(p.name);
  out.duration_s = beats.duration_s;
  out.backend = backend.name();
  out.joint_names = model.joint_names();

  backend.set_recording(cfg.record_hz);
  backend.go_to(poses.poses[std::size_t(cfg.start_pose)].q);
  robot::PathMemo paths(model, cfg.command.collision);
  std::mt19937_64 rng(cfg.seed);
  std::vector<long> last_used(std::size_t(poses.size()), -1);
  last_used[std::size_t(cfg.start_pose)] = 0;

  const std::vector<Seconds>& t = beats.times_s;
  const std::size_t k = std::size_t(cfg.beats_per_move);
  long index = 1;
  for (std::size_t i = std::size_t(first_move_beat(beats)); i + k < t.size(); i += k, ++index) {
    DanceMove move;
    move.start_s = t[i];
    move.end_s = t[i + k];
    const robot::JointVector q = backend.observe();
    move.from = poses.nearest(q);
    move.from_name = poses.poses[std::size_t(move.from)].name;
    const Seconds duration = move.end_s - move.start_s;
    move.held = true;
    std::vector<int> candidates = preference(cfg.policy, table, move.from, last_used, cfg.varied_tolerance, rng);
    if (cfg.move_margin_s > 0.0)
      std::stable_partition(candidates.begin(), candidates.end(), [&](int a) {
        return robot::fits_in(model, q, poses.poses[std::size_t(a)].q, duration - cfg.move_margin_s, cfg.command);
      });
    for (int a : candidates) {
      learn::MoveRecord rec =
          learn::play_move(backend, q, poses.poses[std::size_t(a)].q, move.start_s, duration, cfg.command, paths);
      if (rec.refused()) continue;  // the gate refuses this path from here: the next best pose
      move.held = false;
      move.to = a;
      move.outcome = rec.outcome;
      move.fault = rec.result.fault;
      out.trace.insert(out.trace.end(), std::make_move_iterator(rec.result.trace.begin()),
                       std::make_move_iterator(rec.result.trace.end()));
      break;
    }
    if (move.held) {
      move.to = move.from;
      move.outcome = learn::Outcome::refused;
    }
    move.to_name = poses.poses[std::size_t(move.to)].name;
    move.reward = learn::reward_of(move.outcome);
    last_used[std::size_t(move.to)] = index;
    out.moves.push_back(std::move(move));
  }
  return out;
}

bool leaves_arms_on_its_pose(double reward, bool held, bool faulted) {
  return held || (reward == learn::reward_of(learn::Outcome::both) && !faulted);
}

}  // namespace robodance::dance
