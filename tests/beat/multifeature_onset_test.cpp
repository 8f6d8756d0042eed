// Tests for src/beat/multifeature/onset.cpp, odf.cpp and config.cpp: the
// streaming features, the onset function and the config's validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "robodance/beat/multifeature.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

TEST(MultifeatureConfig, DefaultsAreValid) {
  const MultifeatureConfig cfg;
  EXPECT_NO_THROW(cfg.validate());
  EXPECT_DOUBLE_EQ(cfg.frame_rate_hz(), 100.0);  // 441-sample hop at 44.1 kHz
}

TEST(MultifeatureConfig, BadValuesThrowNamingTheField) {
  auto expect_bad = [](MultifeatureConfig cfg, const std::string& field) {
    try {
      cfg.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  MultifeatureConfig c;
  c.hop = 0;
  expect_bad(c, "hop");
  c = {};
  c.frame = 1001;
  expect_bad(c, "frame");
  c = {};
  c.max_bpm = c.min_bpm;
  expect_bad(c, "max_bpm");
  c = {};
  c.low_weight = c.mid_weight = c.high_weight = c.complex_weight = 0.0;
  expect_bad(c, "weights");
  c = {};
  c.period_band = 0.0;
  expect_bad(c, "period_band");
  c = {};
  c.prior_octaves = -1.0;
  expect_bad(c, "prior_octaves");
  EXPECT_THROW(MultifeatureOnset{c}, Error);
}

TEST(MultifeatureOnset, OneFramePerHopWhateverTheChunking) {
  const MultifeatureConfig cfg;
  const std::vector<float> x = test::click_track(120.0, 4.0);
  MultifeatureOnset whole(cfg), chunked(cfg);
  whole.push_samples(x);
  for (std::size_t i = 0; i < x.size(); i += 1000)
    chunked.push_samples(std::span<const float>(x).subspan(i, std::min<std::size_t>(1000, x.size() - i)));
  const OnsetFeatures& a = whole.features();
  const OnsetFeatures& b = chunked.features();
  ASSERT_EQ(a.frames(), x.size() / std::size_t(cfg.hop));
  ASSERT_EQ(a.frames(), b.frames());
  for (std::size_t t = 0; t < a.frames(); ++t) {
    EXPECT_FLOAT_EQ(a.low[t], b.low[t]);
    EXPECT_FLOAT_EQ(a.complex_domain[t], b.complex_domain[t]);
  }
  EXPECT_THROW(whole.push(std::vector<float>(cfg.hop - 1, 0.0f)), Error);
}

TEST(MultifeatureOnset, AFrameOfItsStftGivesWhatTheHopGives) {
  const MultifeatureConfig cfg;
  const std::vector<float> x = test::drum_pattern(110.0, 3.0);
  MultifeatureOnset by_hop(cfg), by_frame(cfg);
  Stft stft(cfg.stft());
  for (std::size_t at = 0; at + std::size_t(cfg.hop) <= x.size(); at += std::size_t(cfg.hop)) {
    const auto hop = std::span<const float>(x).subspan(at, std::size_t(cfg.hop));
    by_hop.push(hop);
    by_frame.push_spectrum(stft.push(hop));
  }
  const OnsetFeatures& a = by_hop.features();
  const OnsetFeatures& b = by_frame.features();
  ASSERT_EQ(a.frames(), x.size() / std::size_t(cfg.hop));
  EXPECT_EQ(a.low, b.low);  // bit for bit
  EXPECT_EQ(a.mid, b.mid);
  EXPECT_EQ(a.high, b.high);
  EXPECT_EQ(a.complex_domain, b.complex_domain);
  const std::vector<std::complex<float>> short_frame(10);
  EXPECT_EQ(test::error_of([&] { by_frame.push_spectrum(short_frame); }),
            "multifeature onset: push_spectrum needs exactly 1025 bins, got 10");
}

TEST(MultifeatureOnset, SilenceGivesNoFlux) {
  MultifeatureOnset onset;
  onset.push_samples(std::vector<float>(44100, 0.0f));
  const OnsetFeatures& f = onset.features();
  for (std::size_t t = 0; t < f.frames(); ++t) {
    EXPECT_EQ(f.low[t] + f.mid[t] + f.high[t], 0.0f);
    EXPECT_EQ(f.complex_domain[t], 0.0f);
  }
}

TEST(MultifeatureOnset, OnsetFunctionPeaksOnClicks) {
  const MultifeatureConfig cfg;
  const double bpm = 100.0, first = 0.5, duration = 10.0;
  MultifeatureOnset onset(cfg);
  onset.push_samples(test::click_track(bpm, duration, cfg.sample_rate, first));
  const std::vector<float> odf = onset_function(onset.features(), cfg);
  const double fps = cfg.frame_rate_hz();
  const auto clicks = test::beat_grid(bpm, duration, first);
  // Each click: the strongest value within +-50 ms (after the detector's
  // latency) is far above the largest value in the quiet half between clicks.
  for (std::size_t k = 0; k + 1 < clicks.size(); ++k) {
    const long c = std::lround((clicks[k] + cfg.latency_s) * fps);
    float peak = 0.0f, between = 0.0f;
    for (long i = c - 5; i <= c + 5; ++i) peak = std::max(peak, odf[std::size_t(i)]);
    const long q0 = std::lround((clicks[k] + 0.25 * 0.6) * fps), q1 = std::lround((clicks[k] + 0.75 * 0.6) * fps);
    for (long i = q0; i <= q1; ++i) between = std::max(between, odf[std::size_t(i)]);
    EXPECT_GT(peak, 5.0f * between + 0.1f) << "click " << k << " at " << clicks[k] << " s";
  }
}

TEST(MultifeatureConfig, RuleGroupsRejectBadValuesNamingTheField) {
  const auto message = [](const MultifeatureConfig& cfg) -> std::string {
    try {
      cfg.validate();
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  MultifeatureConfig c;
  c.onset.normalise_floor = 0.0;
  EXPECT_EQ(message(c), "multifeature: onset.normalise_floor must be positive, got 0");
  c = {};
  c.tempo.harmonics = 0;
  EXPECT_EQ(message(c), "multifeature: tempo.harmonics must be in 1..16, got 0");
  c = {};
  c.track.max_period_change = 0.6;  // would overflow the one-byte backpointer
  EXPECT_EQ(message(c), "multifeature: track.max_period_change must be in [0, 0.5], got 0.6");
  c = {};
  c.level.onbeat_min = -0.1;
  EXPECT_EQ(message(c), "multifeature: level.onbeat_min must be in [0, 1], got -0.1");
  c = {};
  c.level.backbeat_min = std::nan("");
  EXPECT_EQ(message(c), "multifeature: level.backbeat_min must be finite and >= 0, got nan");
  c = {};
  c.meter.accent_frames = -1;
  EXPECT_EQ(message(c), "multifeature: meter.accent_frames must be in 0..50, got -1");
}

TEST(MultifeatureOnset, FluxMaxFilterLowersTheFlux) {
  // SuperFlux's maximum filter compares with the neighbouring bands too, so
  // without it (flux_max_bands = 0) the flux can only be larger.
  MultifeatureConfig plain;
  plain.onset.flux_max_bands = 0;
  const std::vector<float> x = test::drum_pattern(100.0, 4.0);
  MultifeatureOnset with_filter, without(plain);
  with_filter.push_samples(x);
  without.push_samples(x);
  const OnsetFeatures& a = with_filter.features();
  const OnsetFeatures& b = without.features();
  ASSERT_EQ(a.frames(), b.frames());
  double sum_a = 0.0, sum_b = 0.0;
  for (std::size_t t = 0; t < a.frames(); ++t) {
    EXPECT_LE(a.mid[t], b.mid[t] + 1e-4f) << t;
    sum_a += a.low[t] + a.mid[t] + a.high[t];
    sum_b += b.low[t] + b.mid[t] + b.high[t];
  }
  EXPECT_GT(sum_b, 1.05 * sum_a);
}

}  // namespace
}  // namespace robodance::beat
