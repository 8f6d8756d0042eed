// Tests for src/render/overlay.cpp: what the video's overlay shows at a
// time (tempo, bar and beat, pose now and next, flash, the strip's window
// and playhead), on hand-made clips. The drawn frame: video_test.cpp.
#include "robodance/render/overlay.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace robodance::render {
namespace {

const std::vector<std::string> kPoses = {"arms_up", "wave", "hands_hips", "arms_out", "home"};

// 120 BPM in 4/4, first downbeat at 0.5 s: beats 0.5, 1.0, ... 10.0; bars at
// 0.5, 2.5, 4.5, 6.5, 8.5; one move a bar, each to the next of kPoses.
dance::MotionClip four_four() {
  dance::MotionClip clip;
  for (int k = 0; k < 20; ++k) clip.beats_s.push_back(0.5 + 0.5 * k);
  for (int bar = 0; bar < 5; ++bar) {
    clip.downbeats_s.push_back(0.5 + 2.0 * bar);
    clip.poses.push_back({0.5 + 2.0 * bar, kPoses[std::size_t(bar)]});
  }
  clip.meter = 4;
  clip.bpm = 120.0;
  clip.duration_s = 10.5;
  return clip;
}

void expect_count(const dance::MotionClip& clip, Seconds t, int bar, int beat) {
  const OverlayState o = overlay_at(clip, t);
  EXPECT_EQ(o.bar, bar) << "t = " << t;
  EXPECT_EQ(o.beat, beat) << "t = " << t;
}

TEST(OverlayTest, BarBeatAndPosesOfAFourFourClip) {
  const dance::MotionClip clip = four_four();
  const OverlayState o = overlay_at(clip, 2.6);
  EXPECT_EQ(o.bar, 2);
  EXPECT_EQ(o.beat, 1);
  EXPECT_TRUE(o.downbeat);
  EXPECT_DOUBLE_EQ(o.bpm, 120.0);
  EXPECT_EQ(o.pose, "wave");
  EXPECT_EQ(o.next_pose, "hands_hips");
  EXPECT_DOUBLE_EQ(o.next_pose_s, 4.5);
  EXPECT_EQ(o.beats_to_next, 4);  // 3.0, 3.5, 4.0 and 4.5 itself

  expect_count(clip, 0.2, 0, 0);  // before the first beat
  expect_count(clip, 0.5, 1, 1);
  expect_count(clip, 1.75, 1, 3);
  expect_count(clip, 4.49, 2, 4);
  expect_count(clip, 9.9, 5, 3);
  const OverlayState before = overlay_at(clip, 0.2);
  EXPECT_EQ(before.pose, "");
  EXPECT_EQ(before.next_pose, "arms_up");
  EXPECT_FALSE(before.downbeat);
  EXPECT_EQ(overlay_at(clip, 4.49).pose, "wave");
  EXPECT_EQ(overlay_at(clip, 4.5).pose, "hands_hips");
  const OverlayState last = overlay_at(clip, 9.9);
  EXPECT_EQ(last.pose, "home");
  EXPECT_EQ(last.next_pose, "");
  EXPECT_EQ(last.beats_to_next, 0);
}

TEST(OverlayTest, BarsGoOnPastTheLastDownbeatAndToleratesJitter) {
  dance::MotionClip clip = four_four();
  clip.downbeats_s = {0.5, 2.5};  // the tracker found only two
  expect_count(clip, 2.6, 2, 1);
  expect_count(clip, 4.6, 3, 1);
  expect_count(clip, 9.9, 5, 3);
  clip.downbeats_s = {0.53, 2.47, 4.52};  // a few tens of ms off the beats
  expect_count(clip, 0.5, 1, 1);
  expect_count(clip, 2.5, 2, 1);
  expect_count(clip, 4.0, 2, 4);
  expect_count(clip, 4.5, 3, 1);
}

TEST(OverlayTest, WithoutDownbeatsBarsCountFromTheFirstMove) {
  dance::MotionClip clip = four_four();
  clip.downbeats_s.clear();
  clip.meter = 0;  // unknown: bars of beats_per_move (4)
  expect_count(clip, 0.2, 0, 0);
  expect_count(clip, 2.6, 2, 1);
  expect_count(clip, 1.75, 1, 3);
  expect_count(clip, 9.9, 5, 3);
  clip.meter = 3;  // known, with no downbeats: bars of 3 from the first move
  expect_count(clip, 2.0, 2, 1);
  expect_count(clip, 2.6, 2, 2);
  // A first move later than the first beat (beats before it: a count-in).
  clip.meter = 0;
  clip.poses.front().from_s = 1.5;
  expect_count(clip, 1.2, 0, 0);
  expect_count(clip, 1.5, 1, 1);
  EXPECT_EQ(bar_beat(clip, 0).bar, 0);
  EXPECT_EQ(bar_beat(clip, 2).beat, 1);
  EXPECT_EQ(bar_beat(clip, 99).bar, 0);  // no such beat
}

TEST(OverlayTest, PoseAndTempoFollowTheChoreography) {
  // Four moves of 4 beats: two at 120 BPM (2 s each), two at 100 BPM (2.4 s).
  dance::Choreography c;
  c.bpm = 110.0;
  c.beats_per_move = 4;
  const std::vector<double> starts = {1.0, 3.0, 5.0, 7.4, 9.8};
  for (std::size_t i = 0; i + 1 < starts.size(); ++i) {
    dance::DanceMove m;
    m.start_s = starts[i];
    m.end_s = starts[i + 1];
    m.to_name = kPoses[i];
    c.moves.push_back(m);
  }
  c.duration_s = 11.0;
  const dance::MotionClip clip = dance::clip_moves(c);
  for (double t = 0.0; t < 11.0; t += 0.07) {
    const OverlayState o = overlay_at(clip, t);
    std::string want, next;
    Bpm bpm = 120.0;  // before the first move: the first move's
    for (std::size_t i = 0; i < c.moves.size(); ++i) {
      if (c.moves[i].start_s <= t) {
        want = c.moves[i].to_name;
        next = i + 1 < c.moves.size() ? c.moves[i + 1].to_name : "";
        bpm = 60.0 * 4 / (c.moves[i].end_s - c.moves[i].start_s);
      }
    }
    if (want.empty()) next = c.moves.front().to_name;
    EXPECT_EQ(o.pose, want) << "t = " << t;
    EXPECT_EQ(o.next_pose, next) << "t = " << t;
    EXPECT_NEAR(o.bpm, bpm, 1e-9) << "t = " << t;
  }
  // One move a bar (4 beats a move, meter unknown): each move starts a bar.
  expect_count(clip, 1.0, 1, 1);
  expect_count(clip, 7.4, 4, 1);
  expect_count(clip, 8.1, 4, 2);  // 7.4 + 0.6 (a beat at 100 BPM)
  // The tracker's bars and tempo curve replace the moves'.
  dance::MotionClip tracked = clip;
  beat::Beats beats;
  beats.meter = 3;
  beats.downbeats_s = {1.0};
  beats.tempo_curve = {{0.0, 118.0}, {6.0, 101.0}};
  dance::add_bars(tracked, beats);
  EXPECT_NEAR(overlay_at(tracked, 5.0).bpm, 118.0, 1e-9);
  EXPECT_NEAR(overlay_at(tracked, 6.5).bpm, 101.0, 1e-9);
  expect_count(tracked, 2.5, 2, 1);  // beat 4 from 1.0 s: bar 2 in 3/4
}

TEST(OverlayTest, FlashIsBrightOnABeatAndFadesBeforeTheNext) {
  const dance::MotionClip clip = four_four();
  EXPECT_DOUBLE_EQ(overlay_at(clip, 0.3).flash, 0.0);  // before the first beat
  const OverlayState on = overlay_at(clip, 3.0), half = overlay_at(clip, 3.25);
  EXPECT_GT(on.flash, 0.95);
  EXPECT_LT(half.flash, 0.1);
  EXPECT_GT(overlay_at(clip, 3.02).flash, overlay_at(clip, 3.1).flash);
  EXPECT_FALSE(on.downbeat);
  EXPECT_TRUE(overlay_at(clip, 4.5).downbeat);
}

TEST(OverlayTest, PlayheadMovesThroughTheWindow) {
  dance::MotionClip clip = four_four();
  // A clip shorter than the window: shown whole, the playhead at t / length.
  OverlayState o = overlay_at(clip, 2.1, 20.0);
  EXPECT_DOUBLE_EQ(o.window_from_s, 0.0);
  EXPECT_DOUBLE_EQ(o.window_to_s, 10.5);
  EXPECT_NEAR(o.playhead, 0.2, 1e-9);
  EXPECT_LT(overlay_at(clip, 1.0, 20.0).playhead, overlay_at(clip, 5.0, 20.0).playhead);
  // A minute in a window of 8 s: right to the middle, held there while the
  // window scrolls, then on to the right edge.
  clip.duration_s = 60.0;
  o = overlay_at(clip, 1.0, 8.0);
  EXPECT_DOUBLE_EQ(o.window_from_s, 0.0);
  EXPECT_NEAR(o.playhead, 1.0 / 8.0, 1e-9);
  o = overlay_at(clip, 30.0, 8.0);
  EXPECT_DOUBLE_EQ(o.window_from_s, 26.0);
  EXPECT_DOUBLE_EQ(o.window_to_s, 34.0);
  EXPECT_NEAR(o.playhead, 0.5, 1e-9);
  o = overlay_at(clip, 59.0, 8.0);
  EXPECT_DOUBLE_EQ(o.window_from_s, 52.0);
  EXPECT_NEAR(o.playhead, 7.0 / 8.0, 1e-9);
  // Window 0: the whole track.
  EXPECT_NEAR(overlay_at(clip, 15.0, 0.0).playhead, 0.25, 1e-9);
  // Length from the motion when the clip gives none; nothing at all: 0.
  clip.duration_s = 0.0;
  EXPECT_DOUBLE_EQ(clip_length(clip), 10.0);  // the last beat
  EXPECT_DOUBLE_EQ(overlay_at(dance::MotionClip{}, 1.0).playhead, 0.0);
}

TEST(OverlayTest, TheVideoEndsWithTheMusic) {
  // A file's length far past its music (a broken "end": 1e9) would be drawn
  // frame by frame: with the music's envelope known, the video stops there.
  dance::MotionClip clip = four_four();
  clip.duration_s = 1e9;
  EXPECT_DOUBLE_EQ(clip_length(clip), 1e9);
  clip.envelope.assign(150, 0.5f);
  clip.envelope_hz = 50.0;
  EXPECT_DOUBLE_EQ(clip_length(clip), 3.0);
  clip.duration_s = 2.0;  // a dance shorter than its music keeps its length
  EXPECT_DOUBLE_EQ(clip_length(clip), 2.0);
}

TEST(OverlayTest, LayoutFitsTheFrame) {
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{320, 180}, {1280, 720}, {3840, 2160}}) {
    const OverlayLayout l = overlay_layout(w, h);
    EXPECT_GE(l.strip_h, 16);
    EXPECT_LT(l.strip_h + 2 * l.flash_h, h / 4);
    EXPECT_GE(l.flash_h, 3);
  }
}

}  // namespace
}  // namespace robodance::render
