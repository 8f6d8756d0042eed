// Tests for dance/choreography.cpp: the dance along the tracked beats.
#include "robodance/dance/choreography.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robot/small_model.hpp"

namespace robodance::dance {
namespace {

using test::small_model;
using test::small_poses;

beat::Beats grid(double bpm, double duration_s, double first_s = 0.5) {
  beat::Beats b;
  b.bpm = bpm;
  b.duration_s = duration_s;
  for (double t = first_s; t < duration_s; t += 60.0 / bpm) b.times_s.push_back(t);
  return b;
}

learn::QTable learned(const robot::Model& m, const robot::PoseSet& poses, double bpm) {
  robot::KinematicBackend b(m);
  return learn::learn(b, poses, 60.0 / bpm).table;
}

TEST(Choreography, GreedyMovesSpanFourBeatsFromTheFirstBeat) {
  const robot::Model m = small_model();
  const robot::PoseSet poses = small_poses();
  const learn::QTable table = learned(m, poses, 80);
  const beat::Beats beats = grid(80, 30.0);  // 39 beats: 0.5, 1.25, ...
  robot::KinematicBackend b(m);
  const Choreography c = choreograph(b, poses, table, beats);
  ASSERT_EQ(c.moves.size(), (beats.times_s.size() - 1) / 4);
  EXPECT_EQ(c.bpm, 80);
  EXPECT_EQ(c.beats_per_move, 4);
  EXPECT_EQ(c.moves.front().from_name, "home");
  for (std::size_t k = 0; k < c.moves.size(); ++k) {
    const DanceMove& mv = c.moves[k];
    EXPECT_DOUBLE_EQ(mv.start_s, beats.times_s[4 * k]);
    EXPECT_DOUBLE_EQ(mv.end_s, beats.times_s[4 * k + 4]);
    EXPECT_EQ(mv.to, table.best_action(mv.from)) << "move " << k;  // the paper's policy
    EXPECT_EQ(mv.reward, 2.0) << "move " << k;                      // every move fits in 3 s
    if (k > 0) {
      EXPECT_EQ(mv.from, c.moves[k - 1].to);
    }
  }
  EXPECT_DOUBLE_EQ(c.fraction_with_reward(2.0), 1.0);
  // The trace: 100 Hz from the start of the track to the last deadline.
  ASSERT_FALSE(c.trace.empty());
  EXPECT_DOUBLE_EQ(c.trace.front().t_s, 0.0);
  EXPECT_NEAR(c.trace.back().t_s, c.moves.back().end_s - 0.01, 0.01);
  for (std::size_t i = 1; i < c.trace.size(); ++i) ASSERT_NEAR(c.trace[i].t_s - c.trace[i - 1].t_s, 0.01, 1e-9);
  EXPECT_EQ(c.joint_names, m.joint_names());
}

TEST(Choreography, StartsOnTheFirstDownbeatAndFollowsATempoChange) {
  const robot::Model m = small_model();
  const robot::PoseSet poses = small_poses();
  const learn::QTable table = learned(m, poses, 80);
  beat::Beats beats = grid(80, 15.0);
  // From beat 9 on the tempo jumps to 120 BPM.
  const double t9 = beats.times_s[9];
  beats.times_s.resize(10);
  for (double t = t9 + 0.5; t < 20.0; t += 0.5) beats.times_s.push_back(t);
  beats.downbeats_s = {beats.times_s[1] + 0.02};  // bars start on the second beat
  EXPECT_EQ(first_move_beat(beats), 1);
  robot::KinematicBackend b(m);
  const Choreography c = choreograph(b, poses, table, beats);
  ASSERT_GE(c.moves.size(), 4u);
  EXPECT_DOUBLE_EQ(c.moves[0].start_s, beats.times_s[1]);
  EXPECT_NEAR(c.moves[0].end_s - c.moves[0].start_s, 3.0, 1e-9);  // 4 beats at 80 BPM
  EXPECT_DOUBLE_EQ(c.moves[2].start_s, beats.times_s[9]);
  EXPECT_NEAR(c.moves[2].end_s - c.moves[2].start_s, 2.0, 1e-9);  // 4 beats at 120 BPM
  // A downbeat on no beat (more than half a beat before the first) is ignored.
  beats.downbeats_s = {beats.times_s[0] - 0.5};
  EXPECT_EQ(first_move_beat(beats), 0);
}

TEST(Choreography, VariedKeepsThePlus2MovesAndUsesMorePoses) {
  const robot::Model m = small_model();
  const robot::PoseSet poses = small_poses();
  const learn::QTable table = learned(m, poses, 180);
  const beat::Beats beats = grid(180, 60.0);
  ChoreographyConfig greedy_cfg, varied_cfg;
  varied_cfg.policy = Policy::varied;
  robot::KinematicBackend b1(m), b2(m), b3(m);
  const Choreography greedy = choreograph(b1, poses, table, beats, greedy_cfg);
  const Choreography varied = choreograph(b2, poses, table, beats, varied_cfg);
  EXPECT_DOUBLE_EQ(greedy.fraction_with_reward(2.0), 1.0);
  EXPECT_GE(varied.fraction_with_reward(2.0), 0.95);
  EXPECT_GT(varied.distinct_poses(), greedy.distinct_poses());
  EXPECT_EQ(varied.distinct_poses(), 4);
  // Deterministic with its seed.
  const Choreography again = choreograph(b3, poses, table, beats, varied_cfg);
  ASSERT_EQ(again.moves.size(), varied.moves.size());
  for (std::size_t k = 0; k < again.moves.size(); ++k) EXPECT_EQ(again.moves[k].to, varied.moves[k].to);
}

TEST(Choreography, TakesTheNextMoveWhenTheGateRefusesTheBest) {
  // "down" is the best move from "up", but the path crosses the other arm.
  const robot::Model m = small_model();
  robot::PoseSet poses;
  poses.poses.push_back({"up", test::small_q(-1.5707963, 1.5707963, 0, 0)});
  poses.poses.push_back({"down", test::small_q(-1.5707963, -1.5707963, 0, 0)});
  poses.poses.push_back({"side", test::small_q(-1.5707963, 2.0, 0, 0)});
  learn::QTable table = learn::QTable::for_poses(poses);
  table.set(0, 1, 20.0);
  robot::KinematicBackend b(m);
  const Choreography c = choreograph(b, poses, table, grid(80, 8.0));
  ASSERT_FALSE(c.moves.empty());
  EXPECT_EQ(c.moves[0].to_name, "side");
  EXPECT_FALSE(c.moves[0].held);
}

TEST(Choreography, OnARealRobotTheMovesThatFitInWhatItsBackendGivesComeFirst) {
  // "far" is the table's favourite and fits in 4 beats, but not in 4 beats
  // less the backend's margin; "near" fits in both.
  const robot::Model m = small_model();
  robot::PoseSet poses;
  poses.poses.push_back({"home", test::small_q(0, 0, 0, 0)});
  poses.poses.push_back({"far", test::small_q(1.2, 0, 0, 0)});
  poses.poses.push_back({"near", test::small_q(0.3, 0, 0, 0)});
  const double t_far = robot::min_profile_duration(m, poses.poses[0].q, poses.poses[1].q);
  const double t_near = robot::min_profile_duration(m, poses.poses[0].q, poses.poses[2].q);
  ASSERT_LT(t_near, t_far);
  const double move_s = t_far + 0.2, bpm = 240.0 / move_s;
  learn::QTable table = learn::QTable::for_poses(poses);
  table.set(0, 1, 20.0);
  table.set(0, 2, 15.0);
  ChoreographyConfig cfg;
  robot::KinematicBackend b0(m);
  const Choreography plain = choreograph(b0, poses, table, grid(bpm, 3 * move_s), cfg);
  ASSERT_FALSE(plain.moves.empty());
  EXPECT_EQ(plain.moves[0].to_name, "far");
  cfg.move_margin_s = move_s - 0.5 * (t_far + t_near);
  robot::KinematicBackend b1(m);
  const Choreography real = choreograph(b1, poses, table, grid(bpm, 3 * move_s), cfg);
  ASSERT_FALSE(real.moves.empty());
  EXPECT_EQ(real.moves[0].to_name, "near");
}

TEST(Choreography, LearnsWithThePeriodOfTheTrackTightWindows) {
  EXPECT_NEAR(learning_beat_period(grid(80, 60)), 0.75, 1e-9);  // steady: its beat period
  beat::Beats accel;  // 100 windows speeding up from 0.8 s to 0.6 s a beat
  double t = 0.5;
  for (int i = 0; i <= 400; ++i) {
    accel.times_s.push_back(t);
    t += 0.8 - 0.2 * (i / 4) / 99.0;
  }
  // The 5th percentile of the windows: the 6th fastest of 100, at 0.6 + 0.2 * 5 / 99.
  EXPECT_NEAR(learning_beat_period(accel), 0.6 + 0.2 * 5 / 99.0, 1e-9);
  beat::Beats few;
  few.bpm = 120;
  few.times_s = {0.5, 1.0};
  EXPECT_DOUBLE_EQ(learning_beat_period(few), 0.5);
}

TEST(Choreography, RefusesASilentTrackAndATableOfAnotherPoseSet) {
  const robot::Model m = small_model();
  const robot::PoseSet poses = small_poses();
  robot::KinematicBackend b(m);
  beat::Beats silent;
  silent.silent = true;
  EXPECT_THROW(choreograph(b, poses, learn::QTable::for_poses(poses), silent), Error);
  robot::PoseSet other = poses;
  other.poses.pop_back();
  EXPECT_THROW(choreograph(b, other, learn::QTable::for_poses(poses), grid(80, 10)), Error);
  // Fewer than 5 beats: no move.
  EXPECT_TRUE(choreograph(b, poses, learn::QTable::for_poses(poses), grid(80, 3.0)).moves.empty());
  EXPECT_EQ(parse_policy("varied"), Policy::varied);
  EXPECT_THROW(parse_policy("random"), Error);
}

TEST(Choreography, OnBaxterTheVariedDanceKeepsPlus2AndUsesEightPosesAMinute) {
  const robot::Model m = robot::baxter();
  const robot::PoseSet poses = robot::baxter_poses();
  const learn::QTable table = learned(m, poses, 113);
  ChoreographyConfig cfg;
  cfg.policy = Policy::varied;
  cfg.record_hz = 0.0;
  robot::KinematicBackend b(m);
  const Choreography c = choreograph(b, poses, table, grid(113, 90.0), cfg);
  EXPECT_GE(c.fraction_with_reward(2.0), 0.95);
  EXPECT_GE(c.distinct_poses_per_minute(), 8.0);
  EXPECT_TRUE(c.trace.empty());
}

}  // namespace
}  // namespace robodance::dance
