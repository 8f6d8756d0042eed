// RosBackend::set_clock(): the dance on another clock (the music's playback
// position with `robodance dance --play`), against the simulated robot.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "ros_test_env.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;

constexpr double kMove_s = 4 * 60.0 / 160.0;  // 4 beats at 160 BPM

using RosClock = rt::WithBaxter;

// A "track" clock 3 s ahead of go_to()'s end: the moves run on it, stamped
// on its grid; when it falls 0.4 s behind (a sound card drifting, much
// exaggerated) the next goals follow it, not the old anchor.
TEST_F(RosClock, MovesRunOnTheClockGivenAndFollowItsJumps) {
  rt::SimChild robot("/clock");
  ASSERT_TRUE(robot.running());
  RosBackend backend(model_, rt::backend_config("/clock"));
  backend.go_to(home_);
  const auto t0 = std::chrono::steady_clock::now();
  double offset_s = 3.0;
  backend.set_clock([&] { return offset_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); });
  EXPECT_NEAR(backend.clock_s(), 3.0, 0.05);

  const auto targets = rt::dance(model_, poses_, home_, 4, kMove_s - backend.settle_s());
  ASSERT_EQ(targets.size(), 4u);
  const double first = 3.5;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    if (k == 3) offset_s -= 0.4;  // the clock falls behind
    const double start = first + double(k) * kMove_s;
    const MoveResult r = backend.execute(make_move_command(model_, backend.observe(), targets[k], start, kMove_s));
    EXPECT_TRUE(r.reached[0] && r.reached[1]) << "move " << k;
    const double early = start + kMove_s - backend.clock_s();  // on the clock given
    EXPECT_GT(early, backend.config().lead_s) << "move " << k;
    EXPECT_LT(early, backend.config().lead_s + backend.config().handover_s + 0.01) << "move " << k;
  }
  const RosStats st = backend.stats();
  EXPECT_EQ(st.late_starts, 0);
  ASSERT_EQ(st.moves.size(), 5u);  // go_to + 4
  for (std::size_t k = 1; k < 4; ++k)
    EXPECT_NEAR(st.moves[k].stamp_s - st.moves[1].stamp_s, double(k - 1) * kMove_s, 0.005) << "move " << k;
  // The fourth move's beat came 0.4 s later in ROS time.
  EXPECT_NEAR(st.moves[4].stamp_s - st.moves[1].stamp_s, 3 * kMove_s + 0.4, 0.005);
  for (std::size_t k = 1; k < st.moves.size(); ++k)
    for (int a = 0; a < kArms; ++a) {
      ASSERT_FALSE(std::isnan(st.moves[k].start_lag_s[std::size_t(a)])) << "no feedback for move " << k;
      EXPECT_LE(std::abs(st.moves[k].start_lag_s[std::size_t(a)]), 0.020) << "move " << k;
    }

  // go_to() restarts the backend's own clock (where the arms are: a short homing).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  backend.go_to(targets.back());
  EXPECT_LT(backend.clock_s(), 0.05);
}

// A clock that stops (the music stopped) while a move waits on it stops the
// dance with a one-line reason, within clock_timeout_s.
TEST_F(RosClock, AClockThatStandsStillIsAFault) {
  rt::SimChild robot("/stall");
  ASSERT_TRUE(robot.running());
  RosBackend backend(model_, rt::backend_config("/stall"));
  backend.go_to(home_);
  backend.set_clock([] { return 10.0; });
  const auto targets = rt::dance(model_, poses_, home_, 1, kMove_s - backend.settle_s());
  ASSERT_EQ(targets.size(), 1u);
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  try {
    backend.execute(make_move_command(model_, home_, targets[0], 10.5, kMove_s));
  } catch (const Error& e) {
    error = e.what();
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(error.empty()) << "waited for a clock that never moves";
  EXPECT_NE(error.find("ros backend: the dance clock stopped at 10.000 s"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_GT(waited, backend.config().clock_timeout_s - 0.01);
  EXPECT_LT(waited, backend.config().clock_timeout_s + 0.2);
  EXPECT_EQ(backend.stats().goals_sent, 2);  // the go_to only
}

}  // namespace
