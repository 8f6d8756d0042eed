// Tests for src/beat/paper/davies.cpp: the two-state tracker on click tracks and
// drum patterns with known beats (tests/support), silence, tempo changes,
// and the agreement of its two entry points.
#include "robodance/beat/davies.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "robodance/audio/synth.hpp"
#include "robodance/beat/onset.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

constexpr int kRate = 44100;
constexpr double kTolerance_s = 0.07;   // mir_eval's F-measure window
constexpr double kSettle_s = 6.0;       // one analysis window before scoring

struct Tracked {
  std::vector<double> times_s;
  std::vector<TrackedBeat> beats;
  Analysis last;
};

Tracked track(const std::vector<float>& x, const DaviesConfig& cfg = {}) {
  DaviesTracker tracker(cfg);
  Tracked r;
  const std::size_t hop = cfg.hop;
  for (std::size_t i = 0; i + hop <= x.size(); i += hop)
    for (const TrackedBeat& b : tracker.push_audio({x.data() + i, hop})) r.beats.push_back(b);
  for (const TrackedBeat& b : tracker.finish()) r.beats.push_back(b);
  const double duration_s = double(x.size()) / cfg.sample_rate;
  for (const TrackedBeat& b : r.beats)
    if (b.time_s < duration_s) r.times_s.push_back(b.time_s);
  r.last = tracker.last_analysis();
  return r;
}

std::vector<double> after(const std::vector<double>& t, double from_s, double to_s = 1e9) {
  std::vector<double> out;
  for (double v : t)
    if (v >= from_s && v < to_s) out.push_back(v);
  return out;
}

// Share of estimated beats that fall on a reference beat.
double precision(const std::vector<double>& reference, const std::vector<double>& estimate) {
  if (estimate.empty()) return 0.0;
  return double(test::count_near(estimate, reference, kTolerance_s)) / double(estimate.size());
}

class ClickTrack : public ::testing::TestWithParam<double> {};

// The Rayleigh prior (peak 120 BPM) ranks the beat period tau against 2 tau,
// which explain a plain click track equally well: w(tau) = w(2 tau) at
// tau = beta sqrt(2 ln 2 / 3), i.e. 176 BPM. Above ~170 BPM the tracker
// therefore taps every other click, by design of the model (aubio does the
// same); below it, at the click rate itself.
constexpr double kHalvingAbove_bpm = 165.0;

TEST_P(ClickTrack, TempoAndBeatsAfterTheFirstWindow) {
  const double bpm = GetParam();
  const std::vector<float> x = test::click_track(bpm, 30.0, kRate);
  const Tracked r = track(x);
  const std::vector<double> reference = after(test::beat_grid(bpm, 30.0), kSettle_s);
  const std::vector<double> estimate = after(r.times_s, kSettle_s);
  const bool halved = bpm > kHalvingAbove_bpm && std::abs(r.last.bpm - bpm / 2) < 0.02 * bpm / 2;
  const double expected_bpm = halved ? bpm / 2 : bpm;
  EXPECT_NEAR(r.last.bpm, expected_bpm, 0.02 * expected_bpm);
  EXPECT_EQ(r.last.state, TrackerState::context);
  if (halved) {
    EXPECT_GE(precision(reference, estimate), 0.95);  // every other click, not the gaps between
  } else {
    EXPECT_GE(test::beat_f_measure(reference, estimate), 0.9);
  }
  // No duplicates at the 1.5 s block boundaries: consecutive beats are at
  // least min_beat_gap periods apart (the period each was predicted with; the
  // first partial windows may still hold another metrical level).
  const double gap = DaviesConfig{}.min_beat_gap;
  for (std::size_t i = 1; i < r.beats.size(); ++i)
    EXPECT_GE(r.beats[i].time_s - r.beats[i - 1].time_s, gap * 60.0 / r.beats[i].bpm - 1e-9)
        << "at " << r.beats[i].time_s << " s";
  // Predictions come ahead of time: the tempo they carry is the analysis's.
  for (const TrackedBeat& b : r.beats) EXPECT_GT(b.bpm, 0.0);
}

INSTANTIATE_TEST_SUITE_P(SixtyToTwoHundredBpm, ClickTrack,
                         ::testing::Values(60.0, 72.0, 80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0, 150.0,
                                           160.0, 175.0, 190.0, 200.0),
                         [](const auto& param_info) { return std::to_string(int(param_info.param)) + "bpm"; });

TEST(DaviesTracker, DrumPatternIsTracked) {
  for (double bpm : {90.0, 120.0}) {
    const Tracked r = track(test::drum_pattern(bpm, 30.0, kRate));
    EXPECT_NEAR(r.last.bpm, bpm, 0.02 * bpm);
    EXPECT_GE(test::beat_f_measure(after(test::beat_grid(bpm, 30.0), kSettle_s), after(r.times_s, kSettle_s)), 0.9)
        << bpm << " BPM";
  }
}

TEST(DaviesTracker, AccentsEveryThirdBeatGiveMeterThree) {
  const Tracked three = track(test::click_track(120.0, 30.0, kRate, 0.5, 3));
  EXPECT_EQ(three.last.meter, 3);
  EXPECT_NEAR(three.last.bpm, 120.0, 2.4);
  const Tracked four = track(test::click_track(120.0, 30.0, kRate, 0.5, 4));
  EXPECT_EQ(four.last.meter, 4);
}

TEST(DaviesTracker, FollowsATempoStep) {
  // 100 BPM for 24 s, then 130 BPM for 24 s.
  constexpr double kChange_s = 24.0;
  std::vector<float> x = test::click_track(100.0, kChange_s, kRate);
  const std::vector<float> second = test::click_track(130.0, 24.0, kRate, 0.0);
  x.insert(x.end(), second.begin(), second.end());
  std::vector<double> reference = test::beat_grid(100.0, kChange_s);
  for (double t : test::beat_grid(130.0, 24.0, 0.0)) reference.push_back(kChange_s + t);
  const Tracked r = track(x);
  EXPECT_GE(test::beat_f_measure(after(reference, kSettle_s, kChange_s), after(r.times_s, kSettle_s, kChange_s)), 0.9);
  // The new tempo needs most of a 6 s window plus the consistency check.
  constexpr double kFollow_s = 6.0;
  EXPECT_GE(test::beat_f_measure(after(reference, kChange_s + kFollow_s), after(r.times_s, kChange_s + kFollow_s)),
            0.9);
  EXPECT_NEAR(r.last.bpm, 130.0, 2.6);
}

// Seconds from `change_s` to the first true beat from which the tracker is
// locked up to `end_s`: every true beat before it matched within 70 ms by exactly one
// beat, and no beat between them (double tempo is not a lock). Infinity when
// it never locks.
double relock_s(const std::vector<double>& truth, const std::vector<double>& estimate, double change_s, double end_s) {
  const std::vector<double> candidates = after(truth, change_s, end_s);
  if (candidates.empty()) return std::numeric_limits<double>::infinity();
  const double last = candidates.back();
  for (double from : candidates)
    if (test::beat_f_measure(after(truth, from, end_s), after(estimate, from - kTolerance_s, last + kTolerance_s)) == 1.0)
      return from - change_s;
  return std::numeric_limits<double>::infinity();
}

TEST(DaviesTracker, RelocksQuicklyAfterAThreeToFourTempoStep) {
  // The synthesiser's drum-and-bass loop with an abrupt 3:4 (or 4:3) tempo
  // step at the first bar line after 15 s. The paper's change rule alone
  // waits for the new tempo to win the whole 6 s window and two analyses to
  // agree (4-13 s here, or never: a slower step's double tempo wins), the
  // fast_change rule for the newest half window. A step is seen at the first
  // 1.5 s analysis whose newest half is mostly new tempo, so each step gets
  // 3.5 s and the steps 3 s on average.
  struct Step {
    double bpm, step_bpm;
    unsigned seed;
  };
  constexpr double kDuration_s = 30.0;
  double sum_s = 0.0;
  const std::vector<Step> steps = {{96, 72, 1}, {107, 80.25, 2}, {90, 120, 3}, {100, 75, 4},
                                   {120, 90, 5}, {104, 78, 7},   {96, 128, 8}};
  for (const Step& p : steps) {
    const audio::SynthTrack t = audio::synth_track(
        {.bpm = p.bpm, .duration_s = kDuration_s, .seed = p.seed, .step_bpm = p.step_bpm, .step_s = 15.0});
    double change_s = -1.0;  // the last beat at the old tempo
    for (std::size_t i = 1; i + 1 < t.beats_s.size() && change_s < 0; ++i)
      if (std::abs((t.beats_s[i + 1] - t.beats_s[i]) - (t.beats_s[1] - t.beats_s[0])) > 0.01) change_s = t.beats_s[i];
    ASSERT_GT(change_s, 14.0);
    const Tracked r = track(t.samples);
    const std::string name = std::to_string(int(p.bpm)) + " -> " + std::to_string(int(p.step_bpm)) + " BPM";
    // Locked before the step, or the case says nothing about re-locking.
    ASSERT_LT(relock_s(t.beats_s, r.times_s, kSettle_s, change_s), 60.0 / p.bpm) << name;
    const double relock = relock_s(t.beats_s, r.times_s, change_s, kDuration_s - 1.0);
    EXPECT_LE(relock, 3.5) << name << ", step at " << change_s << " s";
    EXPECT_NEAR(r.last.bpm, p.step_bpm, 0.02 * p.step_bpm) << name;
    sum_s += relock;
  }
  EXPECT_LE(sum_s / double(steps.size()), 3.0);
}

TEST(DaviesTracker, ANewTempoChoosesItsPhaseFreely) {
  // 120 BPM, then 90 BPM whose first click is 0.3 s late on the old grid's
  // continuation: the first beats predicted at the new tempo must already be
  // on its phase. (Clean clicks win against the old phase prior too; the
  // prior's harm shows on the corpus's accel tracks, bench/live.sh.)
  constexpr double kChange_s = 24.0, kOffset_s = 0.3;
  std::vector<float> x = test::click_track(120.0, kChange_s, kRate);
  const std::vector<float> second = test::click_track(90.0, 24.0, kRate, kOffset_s);
  x.insert(x.end(), second.begin(), second.end());
  std::vector<double> reference;
  for (double t : test::beat_grid(90.0, 24.0, kOffset_s)) reference.push_back(kChange_s + t);
  const Tracked r = track(x);
  const auto first_new = std::find_if(r.beats.begin(), r.beats.end(), [&](const TrackedBeat& b) {
    return b.time_s > kChange_s && std::abs(b.bpm - 90.0) < 3.0;
  });
  ASSERT_NE(first_new, r.beats.end());
  std::vector<double> next;  // the first 4 beats predicted at the new tempo
  for (auto it = first_new; it != r.beats.end() && next.size() < 4; ++it) next.push_back(it->time_s);
  EXPECT_EQ(precision(reference, next), 1.0) << "first new-tempo beat at " << first_new->time_s << " s";
}

TEST(DaviesTracker, SilenceGivesNoBeats) {
  const std::vector<float> zeros(20 * kRate, 0.0f);
  Tracked r = track(zeros);
  EXPECT_TRUE(r.beats.empty());
  EXPECT_TRUE(r.last.silent);
  EXPECT_EQ(r.last.bpm, 0.0);
  // Dither far below the gate (-80 dBFS) is silence too.
  std::vector<float> dither(20 * kRate);
  for (std::size_t i = 0; i < dither.size(); ++i) dither[i] = (i % 2 ? 1e-5f : -1e-5f) * float(1 + i % 7);
  r = track(dither);
  EXPECT_TRUE(r.beats.empty());
  // Music, then silence: nothing is predicted once a whole step has been silent.
  std::vector<float> x = test::click_track(120.0, 12.0, kRate);
  x.resize(24 * kRate, 0.0f);
  r = track(x);
  ASSERT_FALSE(r.times_s.empty());
  EXPECT_LT(r.times_s.back(), 12.0 + 1.6);
}

TEST(DaviesTracker, OnsetPathEqualsAudioPath) {
  // The drum pattern's noise floor keeps every frame above the silence gate,
  // so the onset values fed by hand are exactly push_audio's.
  const std::vector<float> x = test::drum_pattern(110.0, 20.0, kRate);
  DaviesTracker by_audio, by_odf;
  Stft stft;
  ComplexDomainOnset onset({.bins = stft.config().bins()});
  std::vector<TrackedBeat> a, b;
  for (std::size_t i = 0; i + 512 <= x.size(); i += 512) {
    const std::span<const float> hop(x.data() + i, 512);
    for (const TrackedBeat& t : by_audio.push_audio(hop)) a.push_back(t);
    const float value = onset.push(stft.push(hop));
    ASSERT_EQ(value, by_audio.last_onset_value());
    for (const TrackedBeat& t : by_odf.push_odf(value)) b.push_back(t);
  }
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 20u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].time_s, b[i].time_s);
    EXPECT_EQ(a[i].bpm, b[i].bpm);
  }
}

TEST(DaviesTracker, BeatsAreAnnouncedAheadOfTime) {
  // Every beat is returned by the push of a sample earlier than the beat.
  const std::vector<float> x = test::click_track(120.0, 20.0, kRate);
  DaviesTracker tracker;
  int beats = 0;
  for (std::size_t i = 0; i + 512 <= x.size(); i += 512) {
    for (const TrackedBeat& b : tracker.push_audio({x.data() + i, 512})) {
      EXPECT_GT(b.odf_index, double(tracker.odf_samples() - 1));
      EXPECT_LE(b.odf_index, double(tracker.odf_samples() - 1 + tracker.config().step) + 1e-9);
      EXPECT_DOUBLE_EQ(b.time_s, tracker.config().time_of(b.odf_index));
      ++beats;
    }
  }
  EXPECT_GT(beats, 30);
  EXPECT_EQ(tracker.analyses(), tracker.odf_samples() / 128);
}

TEST(DaviesTracker, ShortClipsGiveABestGuessWithoutCrashing) {
  // 1 s: no analysis ran before finish(); finish() places beats in the clip.
  const Tracked one = track(test::click_track(120.0, 1.0, kRate, 0.1));
  for (double t : one.times_s) EXPECT_LT(t, 1.0);
  EXPECT_FALSE(one.times_s.empty());
  // 4 s: shorter than the window, beats found from what there is.
  const Tracked four = track(test::click_track(120.0, 4.0, kRate));
  EXPECT_GE(precision(test::beat_grid(120.0, 4.1), after(four.times_s, 2.0)), 0.9);  // 4.0 s is a beat too
  // Nothing at all.
  DaviesTracker empty;
  EXPECT_TRUE(empty.finish().empty());
}

TEST(DaviesTracker, TimeOfCompensatesTheFrameCentreAndOnsetLatency) {
  DaviesConfig cfg;
  cfg.onset_latency_s = 0.0;
  // Sample k stands for its frame's centre: (k + 1) * 512 - 512 = k * 512.
  EXPECT_DOUBLE_EQ(cfg.time_of(100.0), 100.0 * 512 / 44100);
  cfg.frame = 2048;
  EXPECT_DOUBLE_EQ(cfg.time_of(100.0), (101.0 * 512 - 1024) / 44100);
  cfg.onset_latency_s = 0.02;
  EXPECT_DOUBLE_EQ(cfg.time_of(100.0), (101.0 * 512 - 1024) / 44100 - 0.02);
  EXPECT_NEAR(DaviesConfig{}.period_of(120.0), 43.07, 0.01);
  EXPECT_DOUBLE_EQ(DaviesConfig{}.bpm_of(DaviesConfig{}.period_of(97.0)), 97.0);
}

TEST(DaviesTracker, ValidatesItsConfig) {
  const auto message = [](DaviesConfig cfg) -> std::string {
    try {
      DaviesTracker t(cfg);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(message({.hop = 0}), "davies: hop must be >= 1, got 0");
  EXPECT_EQ(message({.step = 600}), "davies: step must be in 1..window, got 600");
  EXPECT_EQ(message({.harmonics = 0}), "davies: harmonics must be in 1..16, got 0");
  EXPECT_EQ(message({.min_bpm = 150.0, .max_bpm = 100.0}), "davies: max_bpm must be > min_bpm, got 100");
  EXPECT_EQ(message({.min_bpm = 10.0}), "davies: min_bpm must be a period of at most half the window, got 10");
  DaviesConfig odd;
  odd.frame = 1023;
  EXPECT_EQ(message(odd), "davies: frame must be even and >= hop, got 1023");
  DaviesTracker t;
  const std::vector<float> short_hop(100, 0.0f);
  EXPECT_THROW(t.push_audio(short_hop), Error);
  EXPECT_THROW(t.push_odf(-1.0f), Error);
  EXPECT_THROW(t.push_odf(std::nanf("")), Error);
}

TEST(DaviesTracker, ChangeSigmasGovernTempoChanges) {
  // The step of FollowsATempoStep: with a disagreement threshold no period
  // reaches, the 100 BPM hypothesis is never replaced.
  std::vector<float> x = test::click_track(100.0, 24.0, kRate);
  const std::vector<float> second = test::click_track(130.0, 24.0, kRate, 0.0);
  x.insert(x.end(), second.begin(), second.end());
  EXPECT_NEAR(track(x).last.bpm, 130.0, 2.6);
  DaviesConfig stubborn;
  stubborn.change_sigmas = 1000.0;
  EXPECT_NEAR(track(x, stubborn).last.bpm, 100.0, 5.0);
}

TEST(DaviesTracker, ValidatesItsRuleFields) {
  const auto message = [](const DaviesConfig& cfg) -> std::string {
    try {
      cfg.validate();
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  DaviesConfig c;
  c.change_sigmas = -1.0;
  EXPECT_EQ(message(c), "davies: change_sigmas must be finite and >= 0, got -1");
  c = {};
  c.consistency_sigmas = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(c), "davies: consistency_sigmas must be finite and >= 0, got inf");
  c = {};
  c.phase_prior_periods = -0.5;
  EXPECT_EQ(message(c), "davies: phase_prior_periods must be finite and >= 0, got -0.5");
  c = {};
  c.meter_peak_lags = -1;
  EXPECT_EQ(message(c), "davies: meter_peak_lags must be in 0..16, got -1");
}

}  // namespace
}  // namespace robodance::beat
