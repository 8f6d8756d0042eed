#include "robodance/learn/qlearning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <stop_token>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::learn {
namespace {

const char* const kWhat = "q-learning";

void check_config(const QLearningConfig& cfg, const robot::PoseSet& poses, const robot::Model& model,
                  Seconds beat_period_s) {
  const util::Checks require{kWhat};
  require(cfg.alpha > 0.0 && cfg.alpha <= 1.0, "alpha", "in (0, 1]", cfg.alpha);
  require(cfg.gamma >= 0.0 && cfg.gamma < 1.0, "gamma", "in [0, 1)", cfg.gamma);
  require(cfg.p_greedy_explore >= 0.0 && cfg.p_greedy_explore <= 1.0, "p_greedy_explore", "in [0, 1]",
          cfg.p_greedy_explore);
  require(cfg.p_greedy_advanced >= 0.0 && cfg.p_greedy_advanced <= 1.0, "p_greedy_advanced", "in [0, 1]",
          cfg.p_greedy_advanced);
  require(cfg.moves >= 0, "moves", ">= 0", cfg.moves);
  require(cfg.advanced_after >= 0, "advanced_after", ">= 0", cfg.advanced_after);
  require(cfg.beats_per_move >= 1, "beats_per_move", ">= 1", cfg.beats_per_move);
  require(std::isfinite(cfg.initial_q), "initial_q", "finite", cfg.initial_q);
  require(cfg.settle_s >= 0.0 && std::isfinite(cfg.settle_s), "settle_s", "finite and >= 0", cfg.settle_s);
  require(cfg.curve_window >= 1, "curve_window", ">= 1", cfg.curve_window);
  require(std::isfinite(beat_period_s) && beat_period_s > 0.0, "the beat period",
          "finite and > 0 s (is the track silent?)", beat_period_s);
  util::check_min_size(kWhat, "learning needs at least", 2, std::size_t(poses.size()), "poses");
  if (cfg.start_pose < 0 || cfg.start_pose >= poses.size())
    require.fail("start_pose", "a pose index in 0.." + util::check_value(poses.size() - 1), cfg.start_pose);
  for (const robot::Pose& p : poses.poses)
    if (p.q.size() != model.nq())
      util::size_error(kWhat, "pose '" + p.name + "': the " + model.name + " model needs", std::size_t(model.nq()),
                       std::size_t(p.q.size()), "joint angles");
}

}  // namespace

double LearningResult::mean_reward() const {
  return rewards.empty() ? 0.0 : std::accumulate(rewards.begin(), rewards.end(), 0.0) / double(rewards.size());
}

double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

int uniform_index(std::mt19937_64& rng, int n) {
  util::require(n >= 1, "uniform_index", "n", ">= 1", n);
  // Rejection keeps every index equally likely (no modulo bias).
  const std::uint64_t un = std::uint64_t(n);
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % un;
  std::uint64_t x = rng();
  while (x >= limit) x = rng();
  return int(x % un);
}

int select_action(const QTable& table, int s, double p_greedy, std::mt19937_64& rng) {
  const int n = table.size();
  if (n < 2) throw Error(kWhat, "no action: the table has fewer than 2 poses");
  if (s < 0 || s >= n) throw Error(kWhat, "state " + std::to_string(s) + " is not in the table");
  if (uniform01(rng) < p_greedy) return table.best_action(s);
  const int k = uniform_index(rng, n - 1);
  return k < s ? k : k + 1;  // any pose but s
}

void q_update(QTable& table, int s, int a, double r, int s_next, double alpha, double gamma) {
  const double q = table.value(s, a);
  table.set(s, a, q + alpha * (r + gamma * table.max_value(s_next) - q));
}

LearningResult learn(robot::Backend& backend, const robot::PoseSet& poses, Seconds beat_period_s,
                     const QLearningConfig& cfg, const Progress& progress, robot::PathMemo* memo) {
  const robot::Model& model = backend.model();
  check_config(cfg, poses, model, beat_period_s);
  if (memo && (!robot::same_geometry(memo->model(), model) ||
               memo->config().margin_m != cfg.command.collision.margin_m ||
               memo->config().path_step_rad != cfg.command.collision.path_step_rad))
    throw Error(kWhat, "the path memo was made for another model or collision config");
  std::optional<robot::PathMemo> own_memo;
  if (!memo) own_memo.emplace(model, cfg.command.collision);
  robot::PathMemo& paths = memo ? *memo : *own_memo;
  const int n = poses.size();
  const Seconds window = cfg.beats_per_move * beat_period_s;
  // The moves from rest at a pose, the common case, checked on another core
  // ahead of the learner (which checks itself whatever is not there yet).
  // Declared after what it uses: stopped and joined before they go.
  std::jthread prefetch;
  if (cfg.prefetch_paths)
    prefetch = std::jthread([&, window](std::stop_token stop) {
      try {
        for (int k = 0; k < n; ++k) {
          const int i = (cfg.start_pose + k) % n;
          for (int j = 0; j < n && !stop.stop_requested(); ++j) {
            if (j == i) continue;
            const robot::JointVector& from = poses.poses[std::size_t(i)].q;
            const robot::JointVector& target = poses.poses[std::size_t(j)].q;
            paths.check(from, target, robot::move_profiles(model, from, target, window, cfg.command));
          }
        }
      } catch (...) {
        // The learner meets the same error in its own check, and reports it.
      }
    });

  LearningResult out;
  out.table = QTable::for_poses(poses, cfg.initial_q);
  auto& params = out.table.params();
  params["alpha"] = cfg.alpha;
  params["gamma"] = cfg.gamma;
  params["p_greedy_explore"] = cfg.p_greedy_explore;
  params["p_greedy_advanced"] = cfg.p_greedy_advanced;
  params["advanced_after"] = cfg.advanced_after;
  params["moves"] = cfg.moves;
  params["seed"] = double(cfg.seed);
  params["beats_per_move"] = cfg.beats_per_move;
  params["beat_period_s"] = beat_period_s;
  params["bpm"] = 60.0 / beat_period_s;
  params["move_duration_s"] = window;
  out.move_duration_s = window;
  out.transitions.assign(std::size_t(n) * std::size_t(n), TransitionStats{});
  out.rewards.reserve(std::size_t(cfg.moves));

  backend.go_to(poses.poses[std::size_t(cfg.start_pose)].q);
  std::mt19937_64 rng(cfg.seed);
  int s = cfg.start_pose;
  bool at_pose = true;        // the arms rest exactly on pose s at t_stamp
  Seconds t_stamp = 0.0;      // when the next move may start with the arms at rest
  Seconds t_deadline = 0.0;   // the backend's clock after the last executed move
  double window_sum = 0.0;

  for (int m = 0; m < cfg.moves && !out.interrupted; ++m) {
    if (backend.interrupted()) {
      out.interrupted = true;
      break;
    }
    const double p = m < cfg.advanced_after ? cfg.p_greedy_explore : cfg.p_greedy_advanced;
    const int a = select_action(out.table, s, p, rng);
    Outcome outcome = Outcome::refused;
    int s_next = s;
    for (bool retried = false;;) {
      const robot::JointVector from = at_pose ? poses.poses[std::size_t(s)].q : backend.observe();
      const Seconds stamp = at_pose ? t_stamp : t_deadline;
      const robot::JointVector& target = poses.poses[std::size_t(a)].q;
      std::optional<MoveRecord> played;
      try {
        played.emplace(play_move(backend, from, target, stamp, window, cfg.command, paths));
      } catch (const Error&) {
        // The user's stop fails the move under way: it is not learned from,
        // the moves before it are kept.
        if (backend.interrupted()) {
          out.interrupted = true;
          break;
        }
        if (!at_pose || retried) throw;
        // The arms were not at rest on the pose when the move was due: take it
        // from where they are at the deadline instead (same action).
        retried = true;
        at_pose = false;
        ++out.unsettled_moves;
        continue;
      }
      const MoveRecord& rec = *played;
      if (rec.refused()) {
        // A colliding path: never executed, -1, the arms stay.
        ++out.refused_moves;
        break;
      }
      const robot::MoveCommand& cmd = *rec.command;
      const robot::MoveResult& res = rec.result;
      outcome = rec.outcome;
      t_deadline = cmd.start_s + window;
      if (cfg.settle && res.fault.empty() && !res.contact) {
        at_pose = true;
        s_next = a;
        t_stamp = cmd.start_s + std::max({window, cmd.profile_s[0], cmd.profile_s[1]}) + cfg.settle_s;
      } else {
        at_pose = false;
        s_next = poses.nearest(backend.observe());
      }
      break;
    }
    if (out.interrupted) break;
    const double r = reward_of(outcome);
    q_update(out.table, s, a, r, s_next, cfg.alpha, cfg.gamma);
    out.table.record(s, a, r);

    TransitionStats& st = out.transitions[std::size_t(s * n + a)];
    ++st.tries;
    st.reward_sum += r;
    switch (outcome) {
      case Outcome::both: ++st.both; break;
      case Outcome::one: ++st.one; break;
      case Outcome::neither: ++st.neither; break;
      case Outcome::contact: ++st.contact; break;
      case Outcome::refused: ++st.refused; break;
    }
    out.states.push_back(s);
    out.actions.push_back(a);
    out.rewards.push_back(r);
    window_sum += r;
    if (m >= cfg.curve_window) window_sum -= out.rewards[std::size_t(m - cfg.curve_window)];
    out.moving_average.push_back(window_sum / double(std::min(m + 1, cfg.curve_window)));
    s = s_next;
    if (progress) progress(m + 1, cfg.moves);
  }
  if (out.interrupted) params["moves"] = double(out.rewards.size());
  return out;
}

}  // namespace robodance::learn
