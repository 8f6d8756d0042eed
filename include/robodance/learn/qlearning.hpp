/// \file qlearning.hpp
/// The paper's learning (section 5): Q-learning over the dance poses, with
/// rewards for reaching the next pose within 4 beats of the track.
///
///   state s   the pose nearest to the measured joints (PoseSet::nearest)
///   action a  one of the other poses: "move there in beats_per_move beats"
///   select    the greedy action (highest Q, best_action) with probability p
///             -- the paper's "gamma" of section 5.3 -- else a random other
///             pose; p = p_greedy_explore (0.1) for the first advanced_after
///             moves, then p_greedy_advanced (0.7), "the advanced robot learning"
///   reward    +2 both arms reached the pose within the 4 beats, +1 one arm,
///             -1 neither; -1 as well for a contact (physics backends) and for
///             a move the safety gate refuses (a colliding path: never
///             executed, the arms do not move, no time passes)
///   update    Q(s,a) += alpha (r + gamma max_a' Q(s',a') - Q(s,a))   (eq. 3)
///
/// The parameters. The paper gives none but the +10 start and the greedy
/// probabilities. Rewards are in [-1, 2], 1000 moves give Baxter's 420 pairs
/// about 2.4 visits each, and a move from rest at a pose either reaches its
/// pose in time or not: the reward of a pair is deterministic (see Settling).
/// So alpha = 1: one visit replaces the optimistic 10 by r + gamma max Q(s',.)
/// -- with alpha = 0.5 a +1 pair tried once (Q 8.0) would still outrank a +2
/// pair tried twice (7.75), and the greedy dance would play it (measured on
/// the corpus: as few as 30 % of +2 moves). And gamma = 0.1: the max term
/// then spreads the values of one reward by at most 0.1 (10 - 2.2) = 0.78 < 1,
/// the gap between rewards, so after one visit of each pair every state ranks
/// its moves by reward first and by where they lead second (the paper's
/// "maximum reward for current and future moves"); the table converges
/// within a few visits (contraction 0.1 per sweep), to values in [-1.1, 2.2].
/// Unvisited pairs keep their 10, so the greedy moves of the advanced phase
/// try every move of a state once before they exploit.
///
/// Settling. By default every learning move starts with the arms at rest on
/// a pose: after a move the robot lets it finish (the JTAS holds the target,
/// the arm gets there), settle_s after its last goal ends, before the next
/// one. The reward is then a property of the pair (s, a) -- the pair the
/// dance will play back to back, at rest on the beat when the move was +2 --
/// and s' = a. It also lets the path check of each pose pair be remembered
/// (robot::PathMemo). When a backend's arms are not at the pose when the next
/// move is due (a fault, a contact, a robot that does not settle exactly),
/// that move starts from the measured joints instead, state nearest(observe()).
/// settle = false plays the moves back to back, as the dance does.
#pragma once
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "robodance/learn/move.hpp"
#include "robodance/learn/qtable.hpp"
#include "robodance/robot/backend.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::learn {

struct QLearningConfig {
  double alpha = 1.0;               ///< learning rate (eq. 3's alpha); see "The parameters"
  double gamma = 0.1;               ///< discount (eq. 3's beta, the listing's gamma); see "The parameters"
  double p_greedy_explore = 0.1;    ///< probability of the greedy action while exploring (section 5.3)
  double p_greedy_advanced = 0.7;   ///< ... in the advanced learning
  int advanced_after = 500;         ///< moves of exploration before the advanced learning
  int moves = 1000;                 ///< "after more than 1000 moves, we decided to stop"
  std::uint64_t seed = 1;           ///< of the action selection: the same seed gives the same table
  int beats_per_move = 4;           ///< the move's window (section 5.4: "in 4 beats")
  double initial_q = kInitialQ;     ///< optimistic start (section 5.4)
  int start_pose = 0;               ///< learning starts at this pose (0: "home")
  bool settle = true;               ///< see the file comment
  Seconds settle_s = 1.0;           ///< rest after a move's last goal ends before the next move
  int curve_window = 50;            ///< moves in the learning curve's moving average
  robot::CommandConfig command;     ///< the safety gate's settings
  /// Check the swept paths of every pose pair from rest on a second thread,
  /// ahead of the moves that need them (a third of a cold learning's work on
  /// Baxter): the same answers in the memo, so the same table, sooner.
  bool prefetch_paths = true;
};


/// Per (state, action) pair: how its moves went.
struct TransitionStats {
  int tries = 0;
  int both = 0, one = 0, neither = 0, contact = 0, refused = 0;
  double reward_sum = 0.0;
  double mean_reward() const { return tries ? reward_sum / tries : 0.0; }
};

struct LearningResult {
  QTable table;
  Seconds move_duration_s = 0.0;              ///< beats_per_move beat periods
  std::vector<int> states, actions;           ///< per move
  std::vector<double> rewards;                ///< per move: the learning curve
  std::vector<double> moving_average;         ///< of rewards over curve_window moves (fewer at the start)
  std::vector<TransitionStats> transitions;   ///< n x n, [s * n + a]
  int refused_moves = 0;                      ///< refused by the safety gate
  int unsettled_moves = 0;                    ///< started from the measured joints (see "Settling")
  bool interrupted = false;                   ///< the backend was interrupted: rewards.size() moves were learned
  double mean_reward() const;
  const TransitionStats& stats(int s, int a) const { return transitions[std::size_t(s * table.size() + a)]; }
};

using Progress = std::function<void(int done, int total)>;

/// Learns the poses on `backend` for a track whose beat period is
/// beat_period_s [s]. Places the arms at cfg.start_pose first (go_to).
/// Throws Error for a bad config, fewer than 2 poses or poses that do not fit
/// the backend's model; a backend error (e.g. a robot fault) propagates,
/// except when the backend was interrupted (Backend::interrupted): then the
/// result holds the moves completed before it, `interrupted` set.
/// `memo` (nullable) remembers path checks across calls for the same model.
LearningResult learn(robot::Backend& backend, const robot::PoseSet& poses, Seconds beat_period_s,
                     const QLearningConfig& cfg = {}, const Progress& progress = {}, robot::PathMemo* memo = nullptr);

/// The action selection of section 5.3: greedy with probability p_greedy, else
/// uniform over the other poses. Deterministic for a given rng state on every
/// platform (no std distribution).
int select_action(const QTable& table, int s, double p_greedy, std::mt19937_64& rng);

/// Eq. (3): Q(s,a) += alpha (r + gamma max_a' Q(s',a') - Q(s,a)).
void q_update(QTable& table, int s, int a, double r, int s_next, double alpha, double gamma);

/// Uniform in [0, 1) and in [0, n) from the raw generator, portably.
double uniform01(std::mt19937_64& rng);
int uniform_index(std::mt19937_64& rng, int n);

}  // namespace robodance::learn
