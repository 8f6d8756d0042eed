// robodance live on the real robot's path: the live dancer drives the ROS
// backend against the simulated Baxter (src/sim_robot/, over real TCP) while
// a synthesised track is pushed at real speed. Each move takes 4 beats of
// real time; they run on the dancer's own thread, on the stream's clock.
#include "robodance/dance/live.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "robodance/audio/synth.hpp"
#include "ros_test_env.hpp"

namespace {

using namespace robodance;
namespace rt = robodance::test::ros;

struct Events : dance::LiveListener {
  std::vector<dance::LiveBeat> beats;
  std::vector<dance::LiveMove> moves;
  std::vector<std::string> warnings;
  bool ended = false;
  void on_beat(const dance::LiveBeat &b) override { beats.push_back(b); }
  void on_move(const dance::LiveMove &m) override { moves.push_back(m); }
  void on_warning(Seconds, const std::string &w) override { warnings.push_back(w); }
  void on_end(Seconds) override { ended = true; }
};

TEST(RosLive, MovesRunOnTheStreamClockWhileTheAudioGoesOn) {
  ROBODANCE_REQUIRE_ROSCORE();
  ASSERT_TRUE(rt::master().start()) << "roscore did not come up at " << rt::master().uri();
  rt::SimChild sim("/live");
  ASSERT_TRUE(sim.running());
  robot::RosBackend backend(robot::baxter(), rt::backend_config("/live"));

  dance::LiveDanceConfig cfg;
  cfg.move_margin_s = backend.settle_s();                         // as robodance live does on ROS
  dance::LiveDancer dancer(backend, robot::baxter_poses(), cfg);  // go_to(home)
  dance::StreamClock clock;
  backend.set_clock([&clock] { return clock.now_s(); });
  dance::LiveSession session;
  Events ev;
  session.add_listener(&ev);
  session.set_dancer(&dancer, /*own_thread=*/true);

  // 15 s at 120 BPM, pushed at real speed in 512-sample blocks, as a capture
  // device delivers it. How far the pushing ever falls behind real time is
  // what a move on the session's own thread would ruin (4 beats: 2 s).
  const audio::SynthTrack track = audio::synth_track({.bpm = 120, .duration_s = 15, .seed = 5});
  const auto t0 = std::chrono::steady_clock::now();
  double worst_lag_s = 0.0;
  try {
    for (std::size_t at = 0; at < track.samples.size(); at += 512) {
      const std::size_t n = std::min<std::size_t>(512, track.samples.size() - at);
      const double due_s = double(at + n) / track.sample_rate;
      std::this_thread::sleep_until(
          t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(due_s)));
      session.push(std::span<const float>(track.samples).subspan(at, n));
      clock.pushed(session.time_s());
      const double late = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - due_s;
      worst_lag_s = std::max(worst_lag_s, late);
    }
    clock.ended();
    session.finish();
  } catch (const std::exception &e) {
    // On the session's thread instead, the first move stalls the audio, so
    // the stream clock stops and the backend faults: "the dance clock stopped".
    FAIL() << e.what() << " (after " << ev.moves.size() << " moves)";
  }

  EXPECT_LT(worst_lag_s, 0.25) << "the audio waited for the robot";
  EXPECT_TRUE(ev.ended);
  EXPECT_TRUE(ev.warnings.empty()) << ev.warnings.front();
  ASSERT_GE(ev.moves.size(), 3u);  // moves from 6 s of context on, 2 s each
  for (const dance::LiveMove &m : ev.moves) {
    EXPECT_TRUE(m.reached[0] && m.reached[1]) << "move " << m.index << " " << m.from_pose << " -> " << m.to_pose;
    EXPECT_TRUE(m.fault.empty()) << m.fault;
    EXPECT_NEAR(m.duration_s, 2.0, 0.1);
  }
  // Every goal was sent ahead of its start on the stream's clock: none late.
  const robot::RosStats stats = backend.stats();
  EXPECT_EQ(stats.late_starts, 0);
  EXPECT_EQ(stats.goals_sent, 2 * (1 + long(ev.moves.size())));
}

}  // namespace
