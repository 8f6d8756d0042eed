// Tests for learn/qlearning.cpp: the paper's update, action selection, rewards
// and a whole learning run on the small two-armed model.
#include "robodance/learn/qlearning.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"
#include "robot/small_model.hpp"

namespace robodance::learn {
namespace {

using test::small_model;
using test::small_poses;

constexpr double kBeat180 = 60.0 / 180.0;

TEST(QUpdate, MatchesEquation3ByHand) {
  QTable t = QTable::for_poses(small_poses());
  // From 10: 10 + 0.5 (2 + 0.5 * 10 - 10) = 8.5.
  q_update(t, 0, 2, 2.0, 2, 0.5, 0.5);
  EXPECT_DOUBLE_EQ(t.value(0, 2), 8.5);
  // s' = 0 now has max Q(0, .) = 10 (actions 1 and 3); r = -1, alpha 0.3, gamma 0.9:
  // 10 + 0.3 (-1 + 9 - 10) = 9.4.
  q_update(t, 1, 0, -1.0, 0, 0.3, 0.9);
  EXPECT_DOUBLE_EQ(t.value(1, 0), 9.4);
  // The max over s' excludes Q(s', s'): with Q(3, .) = {1, 2, 4} and Q(3, 3) = 100,
  // Q(2, 3) from 10: 10 + 0.5 (1 + 0.5 * 4 - 10) = 6.5.
  t.set(3, 0, 1.0), t.set(3, 1, 2.0), t.set(3, 2, 4.0), t.set(3, 3, 100.0);
  q_update(t, 2, 3, 1.0, 3, 0.5, 0.5);
  EXPECT_DOUBLE_EQ(t.value(2, 3), 6.5);
}

TEST(SelectAction, IsGreedyWithProbabilityPElseUniformOverTheOthers) {
  QTable t = QTable::for_poses(small_poses());
  t.set(1, 3, 12.0);  // greedy in state 1: pose 3
  for (double p : {0.1, 0.7}) {
    std::mt19937_64 rng(42);
    const int draws = 40000;
    std::array<int, 4> count{};
    for (int i = 0; i < draws; ++i) ++count[std::size_t(select_action(t, 1, p, rng))];
    EXPECT_EQ(count[1], 0);  // never the state itself
    // The greedy pose: p, plus its share of the random picks (1 in 3).
    const double p3 = p + (1 - p) / 3, p_other = (1 - p) / 3;
    auto tol = [&](double q) { return 5.0 * std::sqrt(q * (1 - q) / draws); };  // 5 sigma
    EXPECT_NEAR(count[3] / double(draws), p3, tol(p3)) << "p " << p;
    EXPECT_NEAR(count[0] / double(draws), p_other, tol(p_other)) << "p " << p;
    EXPECT_NEAR(count[2] / double(draws), p_other, tol(p_other)) << "p " << p;
  }
}

TEST(SelectAction, IsTheSameForTheSameSeed) {
  const QTable t = QTable::for_poses(small_poses());
  std::mt19937_64 a(7), b(7), c(8);
  std::vector<int> xa, xb, xc;
  for (int i = 0; i < 200; ++i) {
    xa.push_back(select_action(t, 2, 0.3, a));
    xb.push_back(select_action(t, 2, 0.3, b));
    xc.push_back(select_action(t, 2, 0.3, c));
  }
  EXPECT_EQ(xa, xb);
  EXPECT_NE(xa, xc);
}

TEST(Reward, FollowsTheArmsThatReachedAtTheTempo) {
  const robot::Model m = small_model();
  const robot::PoseSet poses = small_poses();
  const Seconds window = 4 * kBeat180;  // 1.33 s
  auto outcome = [&](int from, int to) {
    robot::KinematicBackend b(m);
    b.go_to(poses.poses[std::size_t(from)].q);
    return outcome_of(b.execute(robot::make_move_command(m, b.observe(), poses.poses[std::size_t(to)].q, 0, window)));
  };
  // home -> wave: 0.39 s, fits; home -> open: 1.84 s, does not (both arms move 1.4 rad).
  EXPECT_EQ(outcome(0, 1), Outcome::both);
  EXPECT_EQ(outcome(0, 2), Outcome::neither);
  EXPECT_EQ(reward_of(Outcome::both), 2.0);
  EXPECT_EQ(reward_of(Outcome::one), 1.0);
  EXPECT_EQ(reward_of(Outcome::neither), -1.0);
  EXPECT_EQ(reward_of(Outcome::contact), -1.0);
  EXPECT_EQ(reward_of(Outcome::refused), -1.0);
  robot::MoveResult r;
  r.reached = {true, false};
  EXPECT_EQ(outcome_of(r), Outcome::one);
  r.reached = {true, true};
  r.contact = true;
  EXPECT_EQ(outcome_of(r), Outcome::contact);
}

LearningResult learn_small(double beat_s, const QLearningConfig& cfg = {}) {
  robot::KinematicBackend b(small_model());
  return learn(b, small_poses(), beat_s, cfg);
}

TEST(Learn, TheSameSeedGivesTheSameTable) {
  QLearningConfig cfg;
  cfg.moves = 300;
  const LearningResult a = learn_small(kBeat180, cfg), b = learn_small(kBeat180, cfg);
  EXPECT_EQ(a.table.values(), b.table.values());
  EXPECT_EQ(a.actions, b.actions);
  cfg.seed = 2;
  EXPECT_NE(learn_small(kBeat180, cfg).actions, a.actions);
}

// The kinematic backend, until its `fail_at`-th move: that one fails the way
// the ROS backend fails a move on Ctrl-C (or on a fault, when not `stopped`).
class FailingBackend final : public robot::Backend {
 public:
  FailingBackend(int fail_at, bool stopped) : sim_(small_model()), fail_at_(fail_at), stopped_(stopped) {}
  std::string name() const override { return "failing"; }
  const robot::Model& model() const override { return sim_.model(); }
  robot::JointVector observe() override { return sim_.observe(); }
  void go_to(const robot::JointVector& q) override { sim_.go_to(q); }
  robot::MoveResult execute(const robot::MoveCommand& cmd) override {
    if (++moves_ >= fail_at_) {  // and every move after it: a fault stays
      failed_ = true;
      throw Error("failing backend", stopped_ ? "interrupted (SIGINT)" : "the robot stopped reporting");
    }
    return sim_.execute(cmd);
  }
  void stop() override {}
  void set_recording(double hz) override { sim_.set_recording(hz); }
  bool interrupted() const override { return failed_ && stopped_; }

 private:
  robot::KinematicBackend sim_;
  int fail_at_, moves_ = 0;
  bool stopped_, failed_ = false;
};

TEST(Learn, AnInterruptedRunKeepsTheMovesBeforeIt) {
  // Interrupted during its 41st executed move, the run is the moves before
  // it of the same run (same seed): 40, and any refused (never executed).
  QLearningConfig cfg;
  cfg.moves = 300;
  FailingBackend b(41, true);
  const LearningResult r = learn(b, small_poses(), kBeat180, cfg);
  ASSERT_GE(r.rewards.size(), 40u);
  ASSERT_LT(r.rewards.size(), 300u);
  cfg.moves = int(r.rewards.size());
  const LearningResult first40 = learn_small(kBeat180, cfg);
  EXPECT_TRUE(r.interrupted);
  EXPECT_FALSE(first40.interrupted);
  EXPECT_EQ(r.actions, first40.actions);
  EXPECT_EQ(r.rewards, first40.rewards);
  EXPECT_EQ(r.table.values(), first40.table.values());
  EXPECT_EQ(r.table.params().at("moves"), double(r.rewards.size()));
}

TEST(Learn, AFaultThatIsNotAnInterruptionStillEndsTheRunWithItsError) {
  QLearningConfig cfg;
  cfg.moves = 300;
  FailingBackend b(41, false);
  EXPECT_THROW(learn(b, small_poses(), kBeat180, cfg), Error);
}

TEST(Learn, PrefetchedPathChecksGiveTheSameLearning) {
  // The prefetch thread fills the memo with the same answers the learner
  // would compute itself: the same table, move for move, on Baxter's 21 poses.
  const robot::Model m = robot::baxter();
  const robot::PoseSet poses = robot::baxter_poses();
  QLearningConfig with, without;
  with.moves = without.moves = 300;
  without.prefetch_paths = false;
  robot::PathMemo memo_with(m), memo_without(m);
  robot::KinematicBackend a(m), b(m);
  const LearningResult x = learn(a, poses, 60.0 / 113.0, with, {}, &memo_with);
  const LearningResult y = learn(b, poses, 60.0 / 113.0, without, {}, &memo_without);
  EXPECT_EQ(x.table.values(), y.table.values());
  EXPECT_EQ(x.actions, y.actions);
  EXPECT_EQ(x.rewards, y.rewards);
}

/// Whether pose `to` is reached from rest at pose `from` in `window`, by one move on its own.
bool reached_alone(int from, int to, Seconds window) {
  const robot::Model m = small_model();
  const robot::PoseSet poses = small_poses();
  robot::KinematicBackend b(m);
  b.go_to(poses.poses[std::size_t(from)].q);
  return outcome_of(b.execute(robot::make_move_command(m, b.observe(), poses.poses[std::size_t(to)].q, 0, window))) ==
         Outcome::both;
}

TEST(Learn, ConvergesToPreferTheMovesReachableInFourBeats) {
  const robot::PoseSet poses = small_poses();
  const LearningResult r = learn_small(kBeat180);
  ASSERT_EQ(r.rewards.size(), 1000u);
  ASSERT_EQ(r.moving_average.size(), 1000u);
  EXPECT_DOUBLE_EQ(r.move_duration_s, 4 * kBeat180);
  EXPECT_EQ(r.unsettled_moves, 0);
  const int n = poses.size();
  std::vector<char> reach(std::size_t(n * n));
  int reachable_pairs = 0;
  for (int s = 0; s < n; ++s)
    for (int a = 0; a < n; ++a)
      if (a != s) reachable_pairs += reach[std::size_t(s * n + a)] = reached_alone(s, a, r.move_duration_s);
  EXPECT_EQ(reachable_pairs, 8);  // of 12: home<->open and open<->reach are too far at 180 BPM
  for (int s = 0; s < n; ++s) {
    // Every state here has a reachable move, and the greedy one is reachable...
    EXPECT_TRUE(reach[std::size_t(s * n + r.table.best_action(s))]) << poses.poses[std::size_t(s)].name;
    for (int a = 0; a < n; ++a) {
      if (a == s) continue;
      const TransitionStats& st = r.stats(s, a);
      ASSERT_GT(st.tries, 0) << s << " -> " << a;
      // ... the rewards of learning are those of the move on its own (every move starts at rest) ...
      EXPECT_EQ(st.both, reach[std::size_t(s * n + a)] ? st.tries : 0) << s << " -> " << a;
      // ... and every reachable move is valued above every unreachable one of its state.
      for (int b = 0; b < n; ++b) {
        if (b == s || b == a || !reach[std::size_t(s * n + a)] || reach[std::size_t(s * n + b)]) continue;
        EXPECT_GT(r.table.value(s, a), r.table.value(s, b)) << s << ": " << a << " vs " << b;
      }
    }
  }
  // The advanced phase earns more than the exploring one.
  double early = 0, late = 0;
  for (int i = 0; i < 500; ++i) early += r.rewards[std::size_t(i)], late += r.rewards[std::size_t(500 + i)];
  EXPECT_GT(late, early);
  double tail = 0;
  for (int i = 950; i < 1000; ++i) tail += r.rewards[std::size_t(i)];
  EXPECT_NEAR(r.moving_average.back(), tail / 50, 1e-12);
}

TEST(Learn, AtASlowTempoEveryMoveIsReachable) {
  const LearningResult r = learn_small(60.0 / 80.0);  // 3 s: every pair fits
  for (std::size_t i = 0; i < r.rewards.size(); ++i) ASSERT_EQ(r.rewards[i], 2.0) << "move " << i;
}

TEST(Learn, ACollidingMoveIsRefusedScoredMinusOneAndNotExecuted) {
  // Two poses whose straight path passes through the other arm.
  const robot::Model m = small_model();
  robot::PoseSet poses;
  poses.poses.push_back({"up", test::small_q(-1.5707963, 1.5707963, 0, 0)});
  poses.poses.push_back({"down", test::small_q(-1.5707963, -1.5707963, 0, 0)});
  robot::KinematicBackend b(m);
  QLearningConfig cfg;
  cfg.moves = 10;
  int calls = 0;
  const LearningResult r = learn(b, poses, 0.75, cfg, [&](int done, int total) {
    ++calls;
    EXPECT_EQ(total, 10);
    EXPECT_EQ(done, calls);
  });
  EXPECT_EQ(calls, 10);
  EXPECT_EQ(r.refused_moves, 10);
  for (double x : r.rewards) EXPECT_EQ(x, -1.0);
  EXPECT_EQ(b.observe(), poses.poses[0].q);  // never moved
  EXPECT_EQ(r.stats(0, 1).refused, 10);
}

TEST(Learn, BackToBackMovesStartWhereTheArmsAre) {
  QLearningConfig cfg;
  cfg.settle = false;
  cfg.moves = 400;
  const LearningResult r = learn_small(kBeat180, cfg);
  EXPECT_EQ(r.rewards.size(), 400u);
  // Still learns that home -> open (too far) is worse than home -> wave.
  EXPECT_GT(r.table.value(0, 1), r.table.value(0, 2));
}

TEST(Learn, RejectsABadConfig) {
  robot::KinematicBackend b(small_model());
  QLearningConfig cfg;
  cfg.gamma = 1.0;
  EXPECT_THROW(learn(b, small_poses(), 0.5, cfg), Error);
  EXPECT_THROW(learn(b, small_poses(), 0.0), Error);
  robot::PoseSet one;
  one.poses.push_back(small_poses().poses[0]);
  EXPECT_THROW(learn(b, one, 0.5), Error);
}

// One wording for every check (util/check.hpp): "<field> must be <rule>, got
// <value>" and "<needs> N <unit>, got M".
TEST(Learn, ABadConfigIsNamedWithItsValue) {
  robot::KinematicBackend b(small_model());
  auto message = [&](const QLearningConfig& cfg, const robot::PoseSet& poses) {
    try {
      learn(b, poses, 0.5, cfg);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  QLearningConfig cfg;
  cfg.alpha = 0.0;
  EXPECT_EQ(message(cfg, small_poses()), "q-learning: alpha must be in (0, 1], got 0");
  cfg = {};
  cfg.advanced_after = -3;  // once named together with moves; now on its own
  EXPECT_EQ(message(cfg, small_poses()), "q-learning: advanced_after must be >= 0, got -3");
  robot::PoseSet one;
  one.poses.push_back(small_poses().poses[0]);
  EXPECT_EQ(message({}, one), "q-learning: learning needs at least 2 poses, got 1");
}

}  // namespace
}  // namespace robodance::learn
