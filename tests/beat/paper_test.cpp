// Tests for src/beat/paper/paper.cpp: track_paper over WAV files written in a temp
// folder (through the audio layer) and over samples in memory.
#include "robodance/beat/paper.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

constexpr int kRate = 44100;

std::vector<double> after(const std::vector<double>& t, double from_s) {
  std::vector<double> out;
  std::copy_if(t.begin(), t.end(), std::back_inserter(out), [&](double v) { return v >= from_s; });
  return out;
}

TEST(TrackPaper, ClickTrackFromAWavFile) {
  test::TempDir dir;
  const std::string path = dir.file("clicks.wav");
  const std::vector<float> x = test::click_track(120.0, 20.0, kRate);
  audio::write_wav(path, x, kRate, 1);
  audio::MonoStream stream(path);
  const Beats b = track_paper(stream);
  EXPECT_NEAR(b.bpm, 120.0, 2.4);
  EXPECT_NEAR(b.duration_s, 20.0, 1e-9);
  EXPECT_FALSE(b.silent);
  EXPECT_GE(test::beat_f_measure(after(test::beat_grid(120.0, 20.0), 6.0), after(b.times_s, 6.0)), 0.9);
  EXPECT_TRUE(std::is_sorted(b.times_s.begin(), b.times_s.end()));
  ASSERT_FALSE(b.times_s.empty());
  EXPECT_GE(b.times_s.front(), 0.0);
  EXPECT_LT(b.times_s.back(), b.duration_s);
  // One tempo point per 1.5 s analysis (13 in 20 s) plus the end-of-stream one.
  EXPECT_EQ(b.tempo_curve.size(), 14u);
  for (const TempoPoint& p : b.tempo_curve) EXPECT_NEAR(p.bpm, 120.0, 3.0) << "at " << p.time_s << " s";
  EXPECT_TRUE(b.meter == 3 || b.meter == 4);
}

TEST(TrackPaper, FileAndMemoryGiveTheSameBeats) {
  test::TempDir dir;
  const std::string path = dir.file("drums.wav");
  const std::vector<float> x = test::drum_pattern(96.0, 15.0, kRate);
  audio::write_wav(path, x, kRate, 1, /*pcm16=*/false);  // float: the very same samples
  audio::MonoStream stream(path, {.sample_rate = kRate, .block_frames = 1000});  // blocks not a multiple of the hop
  const Beats from_file = track_paper(stream);
  const Beats from_memory = track_paper(x);
  EXPECT_EQ(from_file.times_s, from_memory.times_s);
  EXPECT_EQ(from_file.bpm, from_memory.bpm);
  EXPECT_NEAR(from_memory.bpm, 96.0, 1.92);
}

TEST(TrackPaper, BpmIsSixtyOverTheMedianBeatInterval) {
  const Beats b = track_paper(test::drum_pattern(128.0, 20.0, kRate));
  ASSERT_GT(b.times_s.size(), 10u);
  std::vector<double> intervals;
  for (std::size_t i = 1; i < b.times_s.size(); ++i) intervals.push_back(b.times_s[i] - b.times_s[i - 1]);
  std::sort(intervals.begin(), intervals.end());
  const std::size_t m = intervals.size() / 2;
  const double median = intervals.size() % 2 ? intervals[m] : 0.5 * (intervals[m - 1] + intervals[m]);
  EXPECT_DOUBLE_EQ(b.bpm, 60.0 / median);
  EXPECT_NEAR(b.bpm, 128.0, 2.56);
}

TEST(TrackPaper, SilenceIsSilent) {
  test::TempDir dir;
  const std::string path = dir.file("silence.wav");
  audio::write_wav(path, std::vector<float>(10 * kRate, 0.0f), kRate, 1);
  audio::MonoStream stream(path);
  const Beats b = track_paper(stream);
  EXPECT_TRUE(b.silent);
  EXPECT_TRUE(b.times_s.empty());
  EXPECT_EQ(b.bpm, 0.0);
  EXPECT_TRUE(b.tempo_curve.empty());
  EXPECT_NEAR(b.duration_s, 10.0, 1e-9);
}

TEST(TrackPaper, ShortClipsDoNotCrash) {
  for (double seconds : {0.0, 0.01, 0.5, 2.0, 5.0}) {
    const std::vector<float> x = test::click_track(120.0, seconds, kRate, 0.1);
    Beats b;
    ASSERT_NO_THROW(b = track_paper(x)) << seconds << " s";
    EXPECT_NEAR(b.duration_s, double(x.size()) / kRate, 1e-9);
    for (double t : b.times_s) EXPECT_LT(t, b.duration_s);
    if (seconds >= 2.0) {
      EXPECT_FALSE(b.times_s.empty()) << seconds << " s";
      EXPECT_NEAR(b.bpm, 120.0, 2.4) << seconds << " s";
    }
  }
}

TEST(TrackPaper, RejectsAStreamAtAnotherRate) {
  test::TempDir dir;
  const std::string path = dir.file("clip.wav");
  audio::write_wav(path, test::click_track(120.0, 2.0, kRate), kRate, 1);
  audio::MonoStream stream(path, {.sample_rate = 22050});
  EXPECT_THROW(track_paper(stream), Error);
}

TEST(TrackPaper, CorpusFileIsTrackedIfPresent) {
  ROBODANCE_REQUIRE_SHARED("corpus/synth");
  audio::MonoStream stream((shared_path_ / "rock-00.flac").string());
  const Beats b = track_paper(stream);
  EXPECT_NEAR(b.bpm, 128.72, 0.02 * 128.72);  // rock-00.bpm
  EXPECT_EQ(b.meter, 4);
}

}  // namespace
}  // namespace robodance::beat
