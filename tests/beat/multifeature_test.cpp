// Tests for the multifeature tracker (src/beat/multifeature/track.cpp and the
// tempo, beat-decoding, level and meter stages it wires): synthesised signals
// whose beats are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "robodance/beat/multifeature.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

constexpr double kDuration_s = 20.0;
constexpr double kBpmTolerance = 0.02;  // the brief: within 2 %
constexpr double kMinF = 0.95;

std::vector<double> in_range(const std::vector<double>& t, double lo, double hi) {
  std::vector<double> out;
  for (double v : t)
    if (v >= lo && v < hi) out.push_back(v);
  return out;
}

class ClickTempo : public ::testing::TestWithParam<double> {};

TEST_P(ClickTempo, BpmAndBeats) {
  const double bpm = GetParam();
  const Beats b = track_multifeature(test::click_track(bpm, kDuration_s));
  EXPECT_FALSE(b.silent);
  EXPECT_NEAR(b.bpm, bpm, kBpmTolerance * bpm);
  EXPECT_GE(test::beat_f_measure(test::beat_grid(bpm, kDuration_s), b.times_s), kMinF);
  EXPECT_TRUE(std::is_sorted(b.times_s.begin(), b.times_s.end()));
  EXPECT_DOUBLE_EQ(b.duration_s, kDuration_s);
}

class DrumTempo : public ::testing::TestWithParam<double> {};

TEST_P(DrumTempo, BpmAndBeats) {
  const double bpm = GetParam();
  const Beats b = track_multifeature(test::drum_pattern(bpm, kDuration_s));
  EXPECT_NEAR(b.bpm, bpm, kBpmTolerance * bpm);
  EXPECT_GE(test::beat_f_measure(test::beat_grid(bpm, kDuration_s), b.times_s), kMinF);
  EXPECT_EQ(b.meter, 4);
  ASSERT_FALSE(b.tempo_curve.empty());
  for (const TempoPoint& p : b.tempo_curve) EXPECT_NEAR(p.bpm, bpm, 0.05 * bpm) << "at " << p.time_s << " s";
}

const double kTempi[] = {60.0, 75.0, 90.0, 105.0, 120.0, 140.0, 160.0, 180.0, 200.0};
INSTANTIATE_TEST_SUITE_P(Tempi, ClickTempo, ::testing::ValuesIn(kTempi));
INSTANTIATE_TEST_SUITE_P(Tempi, DrumTempo, ::testing::ValuesIn(kTempi));

TEST(Multifeature, WaltzIsInThree) {
  const double bpm = 120.0;
  const Beats b = track_multifeature(test::drum_pattern(bpm, kDuration_s, 44100, 0.5, 3));
  EXPECT_EQ(b.meter, 3);
  EXPECT_NEAR(b.bpm, bpm, kBpmTolerance * bpm);
  EXPECT_GE(test::beat_f_measure(test::beat_grid(bpm, kDuration_s), b.times_s), kMinF);
  // Downbeats every third beat, on the pattern's bar starts (0.5 s + 3k beats).
  ASSERT_GE(b.downbeats_s.size(), 5u);
  const double bar_s = 3 * 60.0 / bpm;
  for (double d : b.downbeats_s) {
    const double bars = (d - 0.5) / bar_s;
    EXPECT_NEAR(bars, std::round(bars), 0.07 / bar_s) << d;
  }
}

TEST(Multifeature, FourFourIsInFour) {
  const Beats b = track_multifeature(test::drum_pattern(100.0, kDuration_s));
  EXPECT_EQ(b.meter, 4);
  EXPECT_GE(b.downbeats_s.size(), 6u);
}

TEST(Multifeature, FollowsATempoStep) {
  // 100 BPM for 15 s, then 140 BPM: the second pattern starts on the beat
  // after the last one of the first.
  const double bpm1 = 100.0, bpm2 = 140.0, split_s = 15.0;
  std::vector<float> x = test::drum_pattern(bpm1, split_s);
  const auto grid1 = test::beat_grid(bpm1, split_s);
  const double start2 = grid1.back() + 60.0 / bpm1;
  const std::vector<float> y = test::drum_pattern(bpm2, 15.0, 44100, 0.0);
  x.resize(std::size_t(start2 * 44100), 0.0f);
  x.insert(x.end(), y.begin(), y.end());
  std::vector<double> truth = grid1;
  for (double t : test::beat_grid(bpm2, 15.0, 0.0)) truth.push_back(start2 + t);

  const Beats b = track_multifeature(x);
  const double end_s = double(x.size()) / 44100;
  EXPECT_GE(test::beat_f_measure(in_range(truth, 0, start2), in_range(b.times_s, 0, start2)), 0.9);
  EXPECT_GE(test::beat_f_measure(in_range(truth, start2, end_s), in_range(b.times_s, start2, end_s)), 0.9);
  bool slow = false, fast = false;
  for (const TempoPoint& p : b.tempo_curve) {
    if (p.time_s < start2 - 2 && std::abs(p.bpm - bpm1) < 0.04 * bpm1) slow = true;
    if (p.time_s > start2 + 2 && std::abs(p.bpm - bpm2) < 0.04 * bpm2) fast = true;
  }
  EXPECT_TRUE(slow) << "no tempo-curve point near 100 BPM before the step";
  EXPECT_TRUE(fast) << "no tempo-curve point near 140 BPM after the step";
}

TEST(Multifeature, FollowsAnAccelerando) {
  // Clicks whose tempo rises linearly from 90 to 130 BPM over 30 s.
  const int sr = 44100;
  const double duration = 30.0, bpm0 = 90.0, bpm1 = 130.0;
  std::vector<float> x(std::size_t(duration * sr), 0.0f);
  std::vector<double> truth;
  for (double t = 0.5; t < duration - 0.1;) {
    truth.push_back(t);
    const std::vector<float> click = test::click_track(60.0, 0.02, sr, 0.0);
    const std::size_t at = std::size_t(t * sr);
    for (std::size_t i = 0; i < click.size() && at + i < x.size(); ++i) x[at + i] += click[i];
    t += 60.0 / (bpm0 + (bpm1 - bpm0) * t / duration);
  }
  const Beats b = track_multifeature(x);
  EXPECT_GE(test::beat_f_measure(truth, b.times_s), kMinF);
  ASSERT_GE(b.tempo_curve.size(), 4u);
  EXPECT_LT(b.tempo_curve.front().bpm, 100.0);
  EXPECT_GT(b.tempo_curve.back().bpm, 120.0);
}

TEST(Multifeature, SilenceIsSilent) {
  const Beats b = track_multifeature(std::vector<float>(10 * 44100, 0.0f));
  EXPECT_TRUE(b.silent);
  EXPECT_TRUE(b.times_s.empty());
  EXPECT_DOUBLE_EQ(b.duration_s, 10.0);
}

TEST(Multifeature, NoAudioAtAll) {
  const Beats b = track_multifeature(std::vector<float>{});
  EXPECT_TRUE(b.silent);
  EXPECT_TRUE(b.times_s.empty());
}

TEST(Multifeature, ShortClipIsSaneOrEmpty) {
  const double bpm = 120.0, dur = 3.0;
  const Beats b = track_multifeature(test::drum_pattern(bpm, dur));
  EXPECT_TRUE(std::is_sorted(b.times_s.begin(), b.times_s.end()));
  for (double t : b.times_s) {
    EXPECT_GE(t, 0.0);
    EXPECT_LE(t, dur);
  }
  if (!b.times_s.empty()) {
    EXPECT_GE(test::beat_f_measure(test::beat_grid(bpm, dur), b.times_s), 0.8);
  }
}

TEST(Multifeature, WhiteNoiseDoesNotCrash) {
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0.0f, 0.1f);
  std::vector<float> x(8 * 44100);
  for (float& v : x) v = n(rng);
  const Beats b = track_multifeature(x);
  EXPECT_FALSE(b.silent);
  EXPECT_TRUE(std::is_sorted(b.times_s.begin(), b.times_s.end()));
}

TEST(Multifeature, DecodeBeatsOnASyntheticOnsetFunction) {
  // An impulse every 50 frames with a flat tempo path of 50: every impulse is a beat.
  std::vector<float> odf(1000, 0.0f);
  for (std::size_t t = 20; t < odf.size(); t += 50) odf[t] = 1.0f;
  TempoPath path;
  path.period_frames.assign(odf.size(), 50.0f);
  const std::vector<double> beats = decode_beats(odf, path);
  ASSERT_EQ(beats.size(), 20u);
  for (std::size_t k = 0; k < beats.size(); ++k) EXPECT_DOUBLE_EQ(beats[k], 20.0 + 50.0 * double(k));
}

TEST(MultifeatureConfig, NarrowTempoPathBandCannotFollowAStep) {
  // Impulses at 100 BPM for 20 s, then 130 BPM: the default band (~45 %)
  // follows the step, a band of one state either side does not.
  std::vector<float> odf(4000, 0.0f);
  for (double t = 10.0; t < 2000.0; t += 60.0) odf[std::size_t(t)] = 1.0f;
  for (double t = 2000.0; t < 4000.0; t += 6000.0 / 130.0) odf[std::size_t(t)] = 1.0f;
  const auto spread = [&](const MultifeatureConfig& cfg) {
    const TempoPath path = estimate_tempo_path(odf, cfg);
    const auto [lo, hi] = std::minmax_element(path.period_frames.begin(), path.period_frames.end());
    return double(*hi) / double(*lo);
  };
  MultifeatureConfig narrow;
  narrow.tempo.path_band_octaves = 0.01;
  EXPECT_GT(spread({}), 1.2);
  EXPECT_LT(spread(narrow), 1.03);
}

std::vector<float> steady_chord(double seconds) {
  std::vector<float> x(std::size_t(seconds * 44100));
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double t = double(i) / 44100.0;
    x[i] = float(0.2 * (std::sin(2 * std::numbers::pi * 261.6 * t) + std::sin(2 * std::numbers::pi * 329.6 * t) + std::sin(2 * std::numbers::pi * 392.0 * t)));
  }
  return x;
}

// A steady chord has one onset, its start, and no beat: no beats (every
// tracker gave some, at 124-150 BPM). Two clicks on it are still too few;
// a click track on it is followed. min_onsets 1 is the old silence rule.
TEST(Multifeature, ASteadySoundHasNoBeats) {
  std::vector<float> x = steady_chord(20.0);
  Beats b = track_multifeature(x);
  EXPECT_TRUE(b.silent);
  EXPECT_TRUE(b.times_s.empty());
  MultifeatureConfig old;
  old.track.min_onsets = 1;
  EXPECT_FALSE(track_multifeature(x, old).silent);
  const std::vector<float> clicks = test::click_track(120.0, 20.0);
  std::vector<float> two = x;
  for (double t : {6.0, 13.0})
    for (std::size_t i = 0; i < 200; ++i) two[std::size_t(t * 44100) + i] += 0.8f * float(i % 2 ? 1 : -1);
  EXPECT_TRUE(track_multifeature(two).silent);
  for (std::size_t i = 0; i < x.size() && i < clicks.size(); ++i) x[i] = 0.5f * x[i] + clicks[i];
  b = track_multifeature(x);
  EXPECT_FALSE(b.silent);
  EXPECT_GE(test::beat_f_measure(test::beat_grid(120.0, 20.0), b.times_s), 0.9);
  MultifeatureConfig bad;
  bad.track.min_onsets = 0;
  EXPECT_THROW(bad.validate(), Error);
}

TEST(MultifeatureConfig, SilenceFluxDecidesWhatIsSilent) {
  const std::vector<float> x = test::click_track(120.0, 10.0);
  EXPECT_FALSE(track_multifeature(x).silent);
  MultifeatureConfig deaf;
  deaf.track.silence_flux = 1e6;  // no click reaches it
  const Beats b = track_multifeature(x, deaf);
  EXPECT_TRUE(b.silent);
  EXPECT_TRUE(b.times_s.empty());
}

TEST(MultifeatureConfig, LevelMovesCorrectADoubledTempo) {
  // At 60 BPM the drum pattern's eighths (hats) form a 120 BPM pulse; the
  // level check halves it. Without moves the 120 BPM reading stays.
  const std::vector<float> x = test::drum_pattern(60.0, kDuration_s);
  EXPECT_NEAR(track_multifeature(x).bpm, 60.0, kBpmTolerance * 60.0);
  MultifeatureConfig fixed;
  fixed.level.max_moves = 0;
  EXPECT_NEAR(track_multifeature(x, fixed).bpm, 120.0, kBpmTolerance * 120.0);
}

TEST(MultifeatureConfig, MeterNeedsMinBeats) {
  const std::vector<float> waltz = test::drum_pattern(120.0, kDuration_s, 44100, 0.5, 3);
  MultifeatureConfig cfg;
  cfg.meter.min_beats = 1000;  // more beats than the clip has: meter unknown (4), no downbeats
  const Beats b = track_multifeature(waltz, cfg);
  EXPECT_EQ(b.meter, 4);
  EXPECT_TRUE(b.downbeats_s.empty());
  EXPECT_FALSE(b.times_s.empty());
}

}  // namespace
}  // namespace robodance::beat
