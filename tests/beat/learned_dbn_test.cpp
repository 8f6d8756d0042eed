// Tests for the learned tracker's decoders (src/beat/learned/dbn.cpp, track.cpp)
// on hand-made activations whose beats are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "robodance/beat/learned.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

// An activation with a peak (1, neighbours 0.5) at each beat frame and a
// small floor elsewhere.
std::vector<float> activation(const std::vector<double>& beat_frames, std::size_t frames, float floor = 0.02f,
                              float peak = 0.9f) {
  std::vector<float> a(frames, floor);
  for (double f : beat_frames) {
    const long k = std::lround(f);
    for (long d = -1; d <= 1; ++d)
      if (k + d >= 0 && k + d < long(frames)) a[std::size_t(k + d)] = std::max(a[std::size_t(k + d)], d ? peak / 2 : peak);
  }
  return a;
}

std::vector<double> grid(double first, double period, std::size_t frames) {
  std::vector<double> g;
  for (double f = first; f < double(frames); f += period) g.push_back(f);
  return g;
}

double f_measure_frames(const std::vector<double>& ref, const std::vector<double>& est) {
  std::vector<double> r, e;
  for (double v : ref) r.push_back(v / 100.0);
  for (double v : est) e.push_back(v / 100.0);
  return test::beat_f_measure(r, e);
}

TEST(BeatDbn, FindsEveryBeatOfASteadyActivation) {
  for (double bpm : {60.0, 90.0, 120.0, 174.0, 200.0}) {
    const std::size_t T = 3000;
    const auto ref = grid(37.0, 6000.0 / bpm, T);
    const auto beats = decode_beats_dbn(activation(ref, T));
    EXPECT_GE(f_measure_frames(ref, beats), 0.99) << bpm << " BPM";
    ASSERT_GE(beats.size(), 2u);
    for (std::size_t k = 0; k < std::min(beats.size(), ref.size()); ++k)
      EXPECT_NEAR(beats[k], ref[k], 1.0) << bpm << " BPM, beat " << k;
  }
}

TEST(BeatDbn, FollowsATempoChange) {
  // 100 BPM for 15 s, then 130 BPM.
  std::vector<double> ref;
  double f = 50.0;
  for (; f < 1500.0; f += 60.0) ref.push_back(f);
  for (; f < 3000.0; f += 6000.0 / 130.0) ref.push_back(f);
  const auto beats = decode_beats_dbn(activation(ref, 3000));
  EXPECT_GE(f_measure_frames(ref, beats), 0.97);
}

TEST(BeatDbn, IgnoresWeakOffbeatsAndMissingBeats) {
  const std::size_t T = 3000;
  const auto ref = grid(20.0, 50.0, T);  // 120 BPM
  std::vector<double> with_gaps;
  for (std::size_t k = 0; k < ref.size(); ++k)
    if (k % 7 != 3) with_gaps.push_back(ref[k]);  // every 7th beat silent
  auto a = activation(with_gaps, T);
  for (double r : ref) a[std::size_t(r + 25.0) % T] = 0.3f;  // weaker off-beats
  EXPECT_GE(f_measure_frames(ref, decode_beats_dbn(a)), 0.97);
}

TEST(BeatDbn, TheTempoPriorChoosesBetweenTwoPlausibleLevels) {
  // Strong peaks every 0.7 s (86 BPM) and weak ones half-way: both 86 and
  // 171 BPM explain them, and the prior decides.
  const std::size_t T = 3000;
  const auto strong = grid(10.0, 70.0, T), weak = grid(45.0, 70.0, T);
  auto a = activation(strong, T, 0.02f, 0.8f);
  const auto w = activation(weak, T, 0.0f, 0.25f);
  for (std::size_t t = 0; t < T; ++t) a[t] = std::max(a[t], w[t]);
  BeatDbnConfig fast, slow;
  fast.prior_bpm = 170.0;
  slow.prior_bpm = 85.0;
  fast.prior_weight = slow.prior_weight = 0.3;
  const auto bf = decode_beats_dbn(a, fast), bs = decode_beats_dbn(a, slow);
  ASSERT_GE(bf.size(), 10u);
  ASSERT_GE(bs.size(), 10u);
  EXPECT_NEAR((bf.back() - bf.front()) / double(bf.size() - 1), 35.0, 1.0);
  EXPECT_NEAR((bs.back() - bs.front()) / double(bs.size() - 1), 70.0, 2.0);
}

// A tempo head's answer that is sure of one beat period over the first
// `switch_frame` frames and of another after.
TempoActivation tempo_answer(std::size_t frames, int first_interval, int then_interval, std::size_t switch_frame) {
  TempoActivation t;
  t.min_interval = 28;
  t.classes = 109 - 28 + 1;
  for (std::size_t r = 0; r * std::size_t(t.stride) < frames; ++r) {
    const int want = r * std::size_t(t.stride) < switch_frame ? first_interval : then_interval;
    for (int k = 0; k < t.classes; ++k) t.log_prob.push_back(t.min_interval + k == want ? -0.01f : -6.0f);
  }
  return t;
}

TEST(BeatDbn, TheTempoHeadChoosesTheLevelAndFollowsItsChange) {
  // The same two-level activation: the head's answer decides, per part.
  const std::size_t T = 3000;
  const auto strong = grid(10.0, 70.0, T), weak = grid(45.0, 70.0, T);
  auto a = activation(strong, T, 0.02f, 0.8f);
  const auto w = activation(weak, T, 0.0f, 0.25f);
  for (std::size_t t = 0; t < T; ++t) a[t] = std::max(a[t], w[t]);
  BeatDbnConfig cfg;
  cfg.tempo_head_weight = 0.1;
  auto mean_period = [](const std::vector<double>& b, double from, double to) {
    std::vector<double> in;
    for (double f : b)
      if (f >= from && f < to) in.push_back(f);
    return in.size() < 2 ? 0.0 : (in.back() - in.front()) / double(in.size() - 1);
  };
  const auto fast = tempo_answer(T, 35, 35, T), slow = tempo_answer(T, 70, 70, T);
  const auto bf = decode_beats_dbn(a, cfg, &fast), bs = decode_beats_dbn(a, cfg, &slow);
  EXPECT_NEAR(mean_period(bf, 0, T), 35.0, 1.0);
  EXPECT_NEAR(mean_period(bs, 0, T), 70.0, 1.0);
  // Sure of 171 BPM for the first 15 s and of 86 after: the level follows.
  const auto change = tempo_answer(T, 35, 70, 1500);
  const auto bc = decode_beats_dbn(a, cfg, &change);
  EXPECT_NEAR(mean_period(bc, 100, 1400), 35.0, 1.0);
  EXPECT_NEAR(mean_period(bc, 1600, T), 70.0, 1.0);
  // Weight 0 ignores the head: the answer of the DBN alone.
  cfg.tempo_head_weight = 0.0;
  EXPECT_EQ(decode_beats_dbn(a, cfg, &fast), decode_beats_dbn(a, cfg));
}

TEST(BeatDbn, BadConfigIsNamed) {
  BeatDbnConfig c;
  c.max_bpm = 40.0;
  try {
    decode_beats_dbn(std::vector<float>(10, 0.1f), c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("beat dbn: max_bpm must be above min_bpm"), std::string::npos) << e.what();
  }
  BeatDbnConfig n;
  n.tempo_head_weight = -1.0;
  EXPECT_THROW(decode_beats_dbn(std::vector<float>(10, 0.1f), n), Error);
  EXPECT_TRUE(decode_beats_dbn({}).empty());
}

TEST(BeatDbn, AFixedBeatRegionHearsTheWeakBeatsOfBroadPeaks) {
  // 128 BPM, peaks 9 frames wide, strong and weak beats alternating: the
  // network's activation on a kick-snare pattern. A region a fixed 3 frames
  // wide scores the weak beats as beats at either level, so 128 BPM wins.
  const std::size_t T = 2000;
  const double period = 6000.0 / 128.0;
  const auto ref = grid(50.0, period, T);
  const float shape[] = {0.05f, 0.2f, 0.4f, 1.0f, 0.9f, 0.7f, 0.45f, 0.25f, 0.1f};
  std::vector<float> a(T, 0.0f);
  for (std::size_t k = 0; k < ref.size(); ++k)
    for (long d = 0; d < 9; ++d) {
      const long f = std::lround(ref[k]) - 3 + d;
      if (f >= 0 && f < long(T)) a[std::size_t(f)] += (k % 2 ? 0.2f : 0.45f) * shape[d];
    }
  BeatDbnConfig c;
  c.beat_region_frames = 3;
  const auto beats = decode_beats_dbn(a, c);
  EXPECT_GE(f_measure_frames(ref, beats), 0.95);
  BeatDbnFilter f(c);
  for (std::size_t t = 0; t < T; ++t) {
    f.push(a[t]);
    if (t > 500) {
      EXPECT_NEAR(f.bpm(), 128.0, 5.0) << t;
    }
  }
  BeatDbnConfig wide;
  wide.beat_region_frames = 15;  // more than half of 215 BPM's 28-frame period
  EXPECT_THROW(BeatDbnFilter{wide}, Error);
  wide.beat_region_frames = -1;
  EXPECT_THROW(decode_beats_dbn(a, wide), Error);
}

TEST(BeatDbnFilter, PredictsTheNextBeatOfASteadyActivation) {
  for (double bpm : {75.0, 120.0, 180.0}) {
    const std::size_t T = 1500;
    const double period = 6000.0 / bpm;
    const auto ref = grid(13.0, period, T);
    const auto a = activation(ref, T);
    BeatDbnFilter f;
    int checked = 0;
    for (std::size_t t = 0; t < T; ++t) {
      f.push(a[t]);
      if (t < 500) continue;  // 5 s to lock
      EXPECT_NEAR(f.bpm(), bpm, 0.04 * bpm) << t;
      const double next = double(t) + f.frames_to_next_beat();
      // The reference beat after t (the filter's beat is the peak's frame).
      const auto it = std::upper_bound(ref.begin(), ref.end(), double(t));
      if (it == ref.end()) break;
      const double expect = std::round(*it);
      // Near a peak, which of its frames is "the beat" is ambiguous by one.
      if (expect - double(t) < 3.0 || (it != ref.begin() && double(t) - *(it - 1) < 3.0)) continue;
      EXPECT_NEAR(next, expect, 2.0) << bpm << " BPM at frame " << t;
      ++checked;
    }
    EXPECT_GT(checked, 500) << bpm;
    EXPECT_GT(f.confidence(), 0.5);
  }
}

// The forward algorithm written plainly, the state space rebuilt from the
// config's documented meaning: tempo i has period T_i (every whole frame in
// the range, or tempo_states log-spaced ones), position p since the beat,
// the beat region p < after or p >= T_i - before (a 1/lambda of the period
// or beat_region_frames), a tempo change exp(-lambda |T_j / T_i - 1|) at the
// beat (normalised, under 1e-12 impossible), a log-Gaussian tempo prior per
// frame, every state moved one position per frame, the whole normalised to 1.
struct PlainForward {
  std::vector<int> period, before, after;
  std::vector<double> prior;
  std::vector<std::vector<double>> alpha;  // [tempo][position]
  std::vector<double> trans;               // [from * n + to]
  double lambda_obs;
  std::size_t best_tempo = 0;
  int best_pos = 0;
  double confidence = 0.0;
  explicit PlainForward(const BeatDbnConfig& c) : lambda_obs(c.observation_lambda) {
    const double lo = 60.0 * c.frame_rate_hz / c.max_bpm, hi = 60.0 * c.frame_rate_hz / c.min_bpm;
    if (c.tempo_states == 0)
      for (int T = int(std::lround(lo)); T <= int(std::lround(hi)); ++T) period.push_back(T);
    for (int k = 0; k < c.tempo_states; ++k) {
      const double e = std::log2(lo) + (std::log2(hi) - std::log2(lo)) * k / (c.tempo_states - 1);
      const int T = int(std::lround(std::exp2(e)));
      if (period.empty() || T != period.back()) period.push_back(T);
    }
    for (int T : period) {
      const int region = c.beat_region_frames ? c.beat_region_frames
                                              : std::max(1, int(std::ceil(double(T) / c.observation_lambda)));
      before.push_back(region / 2);
      after.push_back(region - region / 2);
      const double z = std::log2(60.0 * c.frame_rate_hz / T / c.prior_bpm) / c.prior_octaves;
      prior.push_back(std::exp(-0.5 * z * z * c.prior_weight));
    }
    const std::size_t n = period.size();
    std::size_t states = 0;
    for (int T : period) states += std::size_t(T);
    for (int T : period) alpha.emplace_back(std::size_t(T), 1.0 / double(states));
    trans.assign(n * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0.0;
      for (std::size_t j = 0; j < n; ++j) sum += std::exp(-c.transition_lambda * std::abs(double(period[j]) / period[i] - 1.0));
      for (std::size_t j = 0; j < n; ++j) {
        const double p = std::exp(-c.transition_lambda * std::abs(double(period[j]) / period[i] - 1.0)) / sum;
        trans[i * n + j] = p > 1e-12 ? p : 0.0;
      }
    }
  }
  void push(float activation, bool first) {
    const std::size_t n = period.size();
    const double a = std::clamp(double(activation), 1e-6, 1.0 - 1e-6), off = (1.0 - a) / (lambda_obs - 1.0);
    if (!first) {
      std::vector<double> fresh(n, 0.0);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) fresh[j] += alpha[i].back() * trans[i * n + j];
      for (std::size_t i = 0; i < n; ++i) {
        std::rotate(alpha[i].rbegin(), alpha[i].rbegin() + 1, alpha[i].rend());
        alpha[i][0] = fresh[i];
      }
    }
    double total = 0.0, best = -1.0;
    for (std::size_t i = 0; i < n; ++i)
      for (int p = 0; p < period[i]; ++p) {
        double& v = alpha[i][std::size_t(p)];
        v *= ((p < after[i] || p >= period[i] - before[i]) ? a : off) * prior[i];
        total += v;
        if (v > best) best = v, best_tempo = i, best_pos = p;
      }
    double near = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      double mass = 0.0;
      for (double& v : alpha[i]) mass += (v /= total);
      if (std::abs(double(period[i]) / period[best_tempo] - 1.0) <= 0.04) near += mass;
    }
    confidence = near;
  }
};

TEST(BeatDbnFilter, EqualsThePlainForwardAlgorithm) {
  // A noisy, wandering activation: 110 BPM with jitter, dropped beats and
  // off-beat peaks, then 140 BPM.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> beats;
  for (double f = 30.0; f < 4000.0; f += (f < 2000.0 ? 6000.0 / 110.0 : 6000.0 / 140.0) + (u(rng) - 0.5) * 3.0)
    if (u(rng) > 0.15) beats.push_back(f);
  std::vector<float> a = activation(beats, 4000);
  for (std::size_t t = 0; t < a.size(); ++t) a[t] = std::min(1.0f, a[t] + float(0.2 * u(rng) * u(rng) * u(rng)));
  BeatDbnConfig prior, log_spaced, fixed_region;
  prior.prior_bpm = 80.0, prior.prior_weight = 0.03;
  log_spaced.tempo_states = 30;
  fixed_region.beat_region_frames = 3;
  for (const BeatDbnConfig& cfg : {BeatDbnConfig{}, LearnedTrackerConfig{}.dbn, prior, log_spaced, fixed_region}) {
    BeatDbnFilter f(cfg);
    PlainForward plain(cfg);
    for (std::size_t t = 0; t < a.size(); ++t) {
      f.push(a[t]);
      plain.push(a[t], t == 0);
      ASSERT_EQ(f.beat_period(), plain.period[plain.best_tempo]) << t;
      ASSERT_EQ(f.frames_to_next_beat(), plain.period[plain.best_tempo] - plain.best_pos) << t;
      ASSERT_NEAR(f.confidence(), plain.confidence, 1e-9) << t;
    }
    EXPECT_EQ(f.frames(), 4000);
    EXPECT_NEAR(f.bpm(), 140.0, 0.06 * 140.0);  // 30 log-spaced tempi are 4.8 % apart
  }
}

TEST(BeatDbnFilter, ANanActivationRestartsItButKeepsWhatItSaid) {
  const auto a = activation(grid(10.0, 50.0, 1000), 1000);  // 120 BPM
  BeatDbnFilter f;
  for (float v : a) f.push(v);
  const double bpm = f.bpm();
  const int next = f.frames_to_next_beat();
  ASSERT_NEAR(bpm, 120.0, 3.0);
  f.push(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(f.bpm(), bpm);
  EXPECT_EQ(f.frames_to_next_beat(), next);
  EXPECT_EQ(f.confidence(), 0.0);
  EXPECT_EQ(f.frames(), 1001);
  for (float v : activation(grid(10.0, 50.0, 1000), 1000)) f.push(v);
  EXPECT_NEAR(f.bpm(), 120.0, 3.0);  // and locks again
}

TEST(BeatDbnFilter, FollowsATempoStepWithinAFewSeconds) {
  std::vector<double> ref;
  double fr = 20.0;
  for (; fr < 1000.0; fr += 60.0) ref.push_back(fr);         // 100 BPM
  for (; fr < 2500.0; fr += 6000.0 / 130.0) ref.push_back(fr);  // 130 BPM
  const auto a = activation(ref, 2500);
  BeatDbnFilter f;
  for (std::size_t t = 0; t < 2500; ++t) {
    f.push(a[t]);
    if (t == 990) {
      EXPECT_NEAR(f.bpm(), 100.0, 4.0);
    }
    if (t > 1400) {
      EXPECT_NEAR(f.bpm(), 130.0, 5.0) << t;
    }
  }
}

TEST(Bars, MeterAndDownbeatsFromTheDownbeatActivation) {
  for (int meter : {3, 4}) {
    const std::size_t T = 3000;
    const auto beats = grid(12.0, 50.0, T);
    std::vector<double> downs;
    for (std::size_t k = 1; k < beats.size(); k += std::size_t(meter)) downs.push_back(beats[k]);
    const auto down = activation(downs, T, 0.02f, 0.7f);
    const BarEstimate b = decode_bars(down, beats);
    EXPECT_EQ(b.meter, meter);
    ASSERT_FALSE(b.downbeat_index.empty());
    for (std::size_t i : b.downbeat_index) EXPECT_EQ(i % std::size_t(meter), 1u) << "meter " << meter;
  }
}

TEST(Bars, AnyTrackersBeatsGetTheNetworksBars) {
  // Beats found by another tracker (times, not frames): the bars come from
  // the downbeat activation at those times, through the frame offset.
  for (int meter : {3, 4}) {
    Activations a;
    a.frame_rate_hz = 100.0;
    a.frame_offset_s = -0.0132;
    const std::size_t T = 3000;
    const auto frames = grid(12.0, 50.0, T);
    std::vector<double> downs;
    for (std::size_t k = 2; k < frames.size(); k += std::size_t(meter)) downs.push_back(frames[k]);
    a.downbeat = activation(downs, T, 0.02f, 0.7f);
    a.beat.assign(T, 0.0f);
    Beats b;
    for (double f : frames) b.times_s.push_back(f / a.frame_rate_hz + a.frame_offset_s);
    b.meter = 7;
    add_bars(a, b);
    EXPECT_EQ(b.meter, meter);
    ASSERT_EQ(b.downbeats_s.size(), downs.size());
    for (std::size_t i = 0; i < downs.size(); ++i)
      EXPECT_DOUBLE_EQ(b.downbeats_s[i], downs[i] / a.frame_rate_hz + a.frame_offset_s);
  }
  // Too few beats to tell bars, or no activations: the beats keep their own.
  Activations a;
  a.downbeat.assign(1000, 0.5f);
  Beats few;
  few.times_s = {1.0, 1.5, 2.0};
  few.meter = 3;
  few.downbeats_s = {1.0};
  add_bars(a, few);
  EXPECT_EQ(few.meter, 3);
  EXPECT_EQ(few.downbeats_s, std::vector<Seconds>{1.0});
  Beats none = few;
  add_bars(Activations{}, none);
  EXPECT_EQ(none.downbeats_s, few.downbeats_s);
}

// A beat needs onsets to follow: three peaks, or an activation that rises
// once and stays (a steady sound), give none; with min_onsets 3 the three
// peaks are beats. The fields are checked.
TEST(Learned, TooFewOnsetsGiveNoBeats) {
  Activations a;
  const std::size_t T = 2000;
  a.beat = activation({300.0, 350.0, 400.0}, T, 0.02f, 0.9f);
  const Beats three = beats_from_activations(a, 20.0);
  EXPECT_TRUE(three.silent);
  EXPECT_TRUE(three.times_s.empty());
  LearnedConfig cfg;
  cfg.min_onsets = 3;
  const Beats kept = beats_from_activations(a, 20.0, cfg);
  EXPECT_FALSE(kept.silent);
  EXPECT_GE(kept.times_s.size(), 3u);
  Activations steady = a;
  std::fill(steady.beat.begin() + 100, steady.beat.end(), 0.6f);  // rises once, at frame 100
  EXPECT_TRUE(beats_from_activations(steady, 20.0).silent);
  Activations many = a;
  many.beat = activation(grid(300.0, 50.0, 500), T, 0.02f, 0.9f);  // four peaks
  EXPECT_FALSE(beats_from_activations(many, 20.0).silent);
  LearnedConfig bad;
  bad.min_onsets = 0;
  try {
    beats_from_activations(a, 20.0, bad);
    ADD_FAILURE() << "min_onsets 0 accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "learned: min_onsets must be in 1..1000, got 0");
  }
  bad = {};
  bad.onset_activation = 1.0;
  EXPECT_THROW(beats_from_activations(a, 20.0, bad), Error);
}

TEST(Learned, ActivationsBecomeBeatsBpmAndBars) {
  Activations a;
  a.frame_rate_hz = 100.0;
  a.frame_offset_s = -0.0132;
  const std::size_t T = 2000;
  const auto ref = grid(30.0, 50.0, T);
  a.beat = activation(ref, T);
  std::vector<double> downs;
  for (std::size_t k = 0; k < ref.size(); k += 4) downs.push_back(ref[k]);
  a.downbeat = activation(downs, T, 0.02f, 0.7f);
  const Beats b = beats_from_activations(a, 20.0);
  EXPECT_NEAR(b.bpm, 120.0, 0.5);
  EXPECT_EQ(b.meter, 4);
  ASSERT_FALSE(b.times_s.empty());
  EXPECT_NEAR(b.times_s.front(), 0.30 - 0.0132, 0.011);
  ASSERT_GE(b.downbeats_s.size(), 4u);
  EXPECT_NEAR(b.downbeats_s[1] - b.downbeats_s[0], 2.0, 0.02);
  EXPECT_FALSE(b.silent);

  Activations quiet = a;
  std::fill(quiet.beat.begin(), quiet.beat.end(), 0.01f);
  const Beats q = beats_from_activations(quiet, 20.0);
  EXPECT_TRUE(q.silent);
  EXPECT_TRUE(q.times_s.empty());
}

}  // namespace
}  // namespace robodance::beat
