// Tests for src/robot_ros/ros_backend.cpp against src/sim_robot/ over real
// TCP: the simulated Baxter runs in a child process, behind its own roscore.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "ros_test_env.hpp"
#include "support/test_support.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;

constexpr double kBeat_s = 60.0 / 160.0;  // 160 BPM
constexpr double kMove_s = 4 * kBeat_s;   // a move lasts 4 beats (paper, section 5)
constexpr double kFirstBeat_s = 0.5;

using RosDance = rt::WithBaxter;

// A dance of 8 moves on the beat: every goal succeeds, the joint states are
// at each pose when the move hands over, and the robot starts each move
// within 20 ms of its beat.
TEST_F(RosDance, EightMovesOnTheBeat) {
  rt::SimChild robot("/dance");
  ASSERT_TRUE(robot.running());
  RosBackend backend(model_, rt::backend_config("/dance"));
  backend.go_to(home_);
  EXPECT_LT(backend.clock_s(), 0.05);  // the clock starts at go_to's end

  const auto targets = rt::dance(model_, poses_, home_, 8, kMove_s - backend.settle_s());
  ASSERT_EQ(targets.size(), 8u);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const double start = kFirstBeat_s + double(k) * kMove_s;
    const MoveCommand cmd = make_move_command(model_, backend.observe(), targets[k], start, kMove_s);
    const MoveResult r = backend.execute(cmd);
    EXPECT_TRUE(r.reached[0] && r.reached[1]) << "move " << k;
    // Measured on /robot/joint_states: at the pose, well inside the reach tolerance.
    EXPECT_LT((r.q_end - targets[k]).cwiseAbs().maxCoeff(), 0.01) << "move " << k;
    // It returns ahead of the deadline by the lead and the hand-over, no more.
    const double early = start + kMove_s - backend.clock_s();
    EXPECT_GT(early, backend.config().lead_s) << "move " << k;
    EXPECT_LT(early, backend.config().lead_s + backend.config().handover_s + 0.01) << "move " << k;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // the last goal finishes

  const RosStats stats = backend.stats();
  EXPECT_EQ(stats.late_starts, 0);
  EXPECT_EQ(stats.goals_sent, 2 * (1 + 8));
  ASSERT_EQ(stats.moves.size(), 9u);  // go_to + 8 moves
  for (std::size_t k = 1; k < stats.moves.size(); ++k) {
    const RosMoveTiming& m = stats.moves[k];
    // Stamped exactly on the beat grid, sent lead_s ahead.
    EXPECT_NEAR(m.stamp_s - stats.moves[1].stamp_s, double(k - 1) * kMove_s, 1e-6);
    EXPECT_NEAR(m.stamp_s - m.sent_s, backend.config().lead_s, 0.01);
    for (int a = 0; a < kArms; ++a) {
      EXPECT_EQ(m.outcome[std::size_t(a)], "SUCCEEDED") << "move " << k << " arm " << a;
      ASSERT_FALSE(std::isnan(m.start_lag_s[std::size_t(a)])) << "no feedback for move " << k;
      EXPECT_GE(m.start_lag_s[std::size_t(a)], -0.001) << "move " << k;
      EXPECT_LE(m.start_lag_s[std::size_t(a)], 0.020) << "move " << k;
    }
  }
}

// `robodance dance --backend ros` without a table learns in the kinematic
// simulator (seconds; on the robot it would take most of an hour) and then
// dances on the robot (here the simulated one at the default names).
TEST_F(RosDance, TheCommandLearnsInTheSimulatorThenDancesOnTheRobot) {
  rt::SimChild robot("/robot");
  ASSERT_TRUE(robot.running());
  robodance::test::TempDir dir;
  const std::string wav = dir.file("track.wav"), out = dir.file("dance.json");
  const std::string cli = ROBODANCE_CLI;
  ASSERT_EQ(robodance::test::run_command(cli + " example -o '" + wav + "' --bpm 120 --duration 12").status, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = robodance::test::run_command(cli + " dance '" + wav +
                                              "' --backend ros --moves 300 -o '" + out + "'");
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("learning in the kinematic simulator"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("danced"), std::string::npos) << r.out;
  // 300 moves on the robot would take 12 minutes; the dance itself is the 12 s track.
  EXPECT_LT(took_s, 90.0);
}

// The robot process dies mid-dance: robodance stops within a second with a
// clear error and sends nothing more.
TEST_F(RosDance, RobotKilledMidDanceStopsTheDance) {
  auto robot = std::make_unique<rt::SimChild>("/killed");
  RosBackend backend(model_, rt::backend_config("/killed"));
  backend.go_to(home_);
  const auto targets = rt::dance(model_, poses_, home_, 4, kMove_s - backend.settle_s());
  ASSERT_EQ(targets.size(), 4u);

  std::chrono::steady_clock::time_point killed;
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(kFirstBeat_s + 1.5 * kMove_s));
    killed = std::chrono::steady_clock::now();
    robot->stop(SIGKILL);
  });
  std::string error;
  std::size_t k = 0;
  try {
    for (; k < targets.size(); ++k)
      backend.execute(
          make_move_command(model_, backend.observe(), targets[k], kFirstBeat_s + double(k) * kMove_s, kMove_s));
  } catch (const Error& e) {
    error = e.what();
  }
  const auto caught = std::chrono::steady_clock::now();
  killer.join();
  ASSERT_FALSE(error.empty()) << "the dance went on without the robot";
  EXPECT_EQ(k, 1u);  // the second move was running when the robot died
  EXPECT_LT(std::chrono::duration<double>(caught - killed).count(), 1.0);
  EXPECT_NE(error.find("ros backend: "), std::string::npos) << error;
  EXPECT_NE(error.find("silent"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << "one line: " << error;
  EXPECT_EQ(backend.fault(), error.substr(std::string("ros backend: ").size()));

  const long sent = backend.stats().goals_sent;
  const MoveCommand next = make_move_command(model_, targets[2], targets[3], 20.0, kMove_s);
  EXPECT_THROW(backend.execute(next), Error);
  EXPECT_THROW(backend.go_to(home_), Error);
  EXPECT_EQ(backend.stats().goals_sent, sent);
}

}  // namespace
