// Q-learning over ROS (src/robot_ros/ against the simulated robot of
// src/sim_robot/, over real TCP) learns the same Q table as on the kinematic
// backend: same seed, same poses, same rewards, same values.
//
// Why this can hold: with settling (qlearning.hpp, "Settling") every learning
// move starts at rest on a pose, so its reward is a property of the pose pair,
// and the simulated robot runs the kinematic backend's servo model.
//
// Where the backends legitimately differ: not in the reach tolerance (both
// 0.05 rad) but in the timing. The ROS backend ends each goal settle_s()
// (0.2 s) before the deadline and judges the reach lead_s + handover_s
// (0.15 s) before it (ros_backend.hpp, steps 2-3); the kinematic backend runs
// the profile to the deadline and judges there. A move whose minimum-jerk
// profile needs between about W - 0.2 s and W (W = 4 beats) within the
// velocity rule is reached on the kinematic backend and missed over ROS
// (at 180 BPM with seed 1: 2 of the 50 moves, e.g. 11->5, right arm 0.005 rad
// off at the kinematic deadline, 0.066 rad when the ROS backend judges).
// That is the ROS backend being honest about its shorter window, not noise;
// so the test learns a dance whose moves all sit clear of it (of seeds 1-60
// at 180 BPM only 26 does), and checks that precondition itself, on the
// kinematic backend, so it fails naming the move if poses or gains change.
//
// Real time: about 113 s (109 s of learning), whatever the tempo: the moves
// the velocity rule slows (up to ~4 s each) dominate. It is a real-time test:
// a machine busy enough to delay the simulated robot's servo thread can cost
// a move its reward (seen once, with a build running beside it).
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "robodance/learn/qlearning.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "ros_test_env.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;

// 180 BPM: a 1.33 s move. Of this seed's 50 moves 20 earn +2, 18 +1 and 12 -1
// (kinematic backend), every arm's error at least 0.04 rad from the reach
// tolerance on both timings.
constexpr double kBeat_s = 60.0 / 180.0;
constexpr int kMoves = 50;
constexpr std::uint64_t kSeed = 26;
constexpr double kMargin_rad = 0.01;  // an error this close to the tolerance is a coin toss

learn::QLearningConfig learning_config() {
  learn::QLearningConfig q;
  q.moves = kMoves;
  q.seed = kSeed;
  // The ROS arms hold the pose from 0.15 s before the deadline; 0.2 s more
  // is rest enough for the next goal's start check, and keeps the run short.
  q.settle_s = 0.2;
  return q;
}

class RosLearn : public rt::WithBaxter {
 protected:
  // Each arm's worst joint error, on the kinematic backend, at the deadline
  // of the move s -> a from rest over `duration_s` (its profile as long).
  std::array<double, kArms> arm_errors(const KinematicConfig& kin_cfg, int s, int a, double duration_s) const {
    const JointVector& from = poses_.poses[std::size_t(s)].q;
    const JointVector& to = poses_.poses[std::size_t(a)].q;
    KinematicBackend k(model_, kin_cfg);
    k.go_to(from);
    const MoveResult r = k.execute(make_move_command(model_, from, to, 0.0, duration_s));
    std::array<double, kArms> err{0.0, 0.0};
    int j = 0;
    for (int arm = 0; arm < kArms; ++arm)
      for (int i = 0; i < model_.arm_dof(Arm(arm)); ++i, ++j)
        err[std::size_t(arm)] = std::max(err[std::size_t(arm)], std::abs(r.q_end[j] - to[j]));
    return err;
  }

  // The move s -> a judged as the kinematic backend judges it (at the
  // deadline `window_s`) and as the ROS backend does (judge_early_s before
  // it; modelled by a move whose deadline and profile end there, which the
  // ROS arm, its profile ending 0.05 s sooner, is at least as close as) gives
  // each arm the same verdict, every error at least kMargin_rad from the tolerance.
  void expect_clear_of_tolerance(const KinematicConfig& kin_cfg, int s, int a, double window_s,
                                 double judge_early_s) const {
    const std::array<double, kArms> at_deadline = arm_errors(kin_cfg, s, a, window_s);
    const std::array<double, kArms> ros_judged = arm_errors(kin_cfg, s, a, window_s - judge_early_s);
    const double tol = kin_cfg.follower.reach_tolerance_rad;
    for (int arm = 0; arm < kArms; ++arm) {
      const double k = at_deadline[std::size_t(arm)], r = ros_judged[std::size_t(arm)];
      EXPECT_EQ(k <= tol, r <= tol) << to_string(Arm(arm)) << " arm: " << k << " rad off at the deadline, " << r
                                    << " rad when the ROS backend judges: the backends disagree on this move";
      EXPECT_GT(std::min(std::abs(k - tol), std::abs(r - tol)), kMargin_rad)
          << to_string(Arm(arm)) << " arm: " << k << " / " << r << " rad off, a hair from the tolerance";
    }
  }
};

TEST_F(RosLearn, SameTableAsTheKinematicBackend) {
  const learn::QLearningConfig q = learning_config();
  RosBackendConfig ros_cfg = rt::backend_config("/learn");
  // This test is about the table, not fault detection (faults_test and
  // no_master_test keep the 0.6 s default): two minutes of polling the
  // single-threaded Python master must not fail on one slow answer when the
  // machine is busy.
  ros_cfg.master_timeout_s = 2.0;
  KinematicConfig kin_cfg;
  // The ROS backend accepts a start this close to the command's; with a short
  // settle the kinematic servos may still be converging their last microradians.
  kin_cfg.follower.from_tolerance_rad = ros_cfg.from_tolerance_rad;
  KinematicBackend kinematic(model_, kin_cfg);
  const learn::LearningResult want = learn::learn(kinematic, poses_, kBeat_s, q);
  ASSERT_EQ(want.rewards.size(), std::size_t(kMoves));

  // The precondition (see the top): every move of the dance clear of the
  // reach tolerance on both timings, and both kinds of move present.
  const double window = q.beats_per_move * kBeat_s;
  const double judge_early = ros_cfg.lead_s + ros_cfg.handover_s;
  std::set<std::pair<int, int>> checked;
  int reached = 0, missed = 0;
  for (int m = 0; m < kMoves; ++m) {
    const int s = want.states[std::size_t(m)], a = want.actions[std::size_t(m)];
    reached += want.rewards[std::size_t(m)] >= 2.0;
    missed += want.rewards[std::size_t(m)] < 0.0;
    if (m == 0 || checked.insert({s, a}).second) {
      SCOPED_TRACE("move " + std::to_string(m) + ": " + poses_.poses[std::size_t(s)].name + " -> " +
                   poses_.poses[std::size_t(a)].name);
      // learn() stamps its first move at 0, the instant go_to() returns: the
      // ROS backend starts it lead_s late (a late start), the deadline kept;
      // checked as judged lead_s earlier still (stricter than that).
      expect_clear_of_tolerance(kin_cfg, s, a, window, judge_early + (m == 0 ? ros_cfg.lead_s : 0.0));
    }
  }
  EXPECT_GT(reached, 5);  // 20 with this seed
  EXPECT_GT(missed, 5);  // 12
  EXPECT_EQ(want.unsettled_moves, 0);

  rt::SimChild robot("/learn");
  ASSERT_TRUE(robot.running());
  RosBackend ros(model_, ros_cfg);
  const auto t0 = std::chrono::steady_clock::now();
  const learn::LearningResult got = learn::learn(ros, poses_, kBeat_s, q);
  std::cerr << "learning " << kMoves << " moves over ROS took "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";

  EXPECT_EQ(got.unsettled_moves, 0);
  EXPECT_EQ(got.refused_moves, want.refused_moves);
  EXPECT_EQ(ros.stats().late_starts, 1);  // the first move only (see above)
  ASSERT_EQ(got.rewards.size(), want.rewards.size());
  for (int m = 0; m < kMoves; ++m) {
    EXPECT_EQ(got.states[std::size_t(m)], want.states[std::size_t(m)]) << "move " << m;
    EXPECT_EQ(got.actions[std::size_t(m)], want.actions[std::size_t(m)]) << "move " << m;
    EXPECT_EQ(got.rewards[std::size_t(m)], want.rewards[std::size_t(m)]) << "move " << m;
  }
  const int n = want.table.size();
  ASSERT_EQ(got.table.size(), n);
  for (int s = 0; s < n; ++s) {
    for (int a = 0; a < n; ++a) {
      if (a == s) continue;
      EXPECT_NEAR(got.table.value(s, a), want.table.value(s, a), 1e-12) << s << " -> " << a;
    }
    EXPECT_EQ(got.table.best_action(s), want.table.best_action(s)) << "state " << s;
  }
}

}  // namespace
