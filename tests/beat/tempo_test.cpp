// Tests for src/beat/paper/tempo.cpp: the building blocks of Davies' tracker on
// hand-made onset functions and autocorrelations with known answers.
#include "robodance/beat/tempo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "robodance/error.hpp"

namespace robodance::beat {
namespace {

// 120 BPM at 512 / 44.1 kHz, the Rayleigh lag of the paper's setting.
constexpr double kBeta = 60.0 * 44100.0 / 512.0 / 120.0;

std::vector<float> impulse_train(int n, int period, int first = 0, float accent = 1.0f, int accent_every = 0) {
  std::vector<float> x(n, 0.0f);
  int k = 0;
  for (int i = first; i < n; i += period, ++k) x[i] = (accent_every > 0 && k % accent_every == 0) ? accent : 1.0f;
  return x;
}

TEST(AdaptiveThreshold, RemovesTheLocalMeanAndRectifies) {
  std::vector<float> x(11, 0.0f), out(11);
  x[5] = 5.0f;
  adaptive_threshold(x, 2, out);  // window of 5 around the spike: mean 1
  EXPECT_FLOAT_EQ(out[5], 4.0f);
  for (int i : {0, 1, 2, 3, 4, 6, 7, 8, 9, 10}) EXPECT_EQ(out[i], 0.0f) << i;  // below the mean: rectified
  std::vector<float> flat(20, 3.0f), flat_out(20);
  adaptive_threshold(flat, 8, flat_out);
  for (float v : flat_out) EXPECT_NEAR(v, 0.0f, 1e-6f);
  // At the edge the mean covers only what is inside: x[0] = 6 with 0, 0 after it.
  std::vector<float> edge = {6.0f, 0.0f, 0.0f, 0.0f}, edge_out(4);
  adaptive_threshold(edge, 2, edge_out);
  EXPECT_FLOAT_EQ(edge_out[0], 4.0f);
  EXPECT_THROW(adaptive_threshold(edge, 2, std::span(edge_out).first(3)), Error);
}

TEST(UnbiasedAutocorrelation, PeaksAtThePeriodWithEqualHeightsAtItsMultiples) {
  const std::vector<float> x = impulse_train(512, 40);  // impulses at 0, 40, ..., 480 (13)
  std::vector<float> acf(512);
  unbiased_autocorrelation(x, acf);
  EXPECT_FLOAT_EQ(acf[0], 13.0f / 512.0f);
  EXPECT_FLOAT_EQ(acf[40], 12.0f / 472.0f);  // 12 pairs over 512 - 40 products
  EXPECT_FLOAT_EQ(acf[80], 11.0f / 432.0f);
  for (int lag = 1; lag < 512; ++lag) {
    if (lag % 40 != 0) {
      EXPECT_EQ(acf[lag], 0.0f) << lag;
    }
  }
  // Unbiased: the multiples are (nearly) equal instead of decaying linearly.
  for (int m = 2; m <= 10; ++m) EXPECT_NEAR(acf[40 * m] / acf[40], 1.0, 0.08) << m;
  EXPECT_EQ(argmax(acf, 1, 60), 40);
  // Lags past the signal are 0.
  std::vector<float> long_acf(600, 1.0f);
  unbiased_autocorrelation(x, long_acf);
  EXPECT_EQ(long_acf[550], 0.0f);
}

TEST(Weighting, RayleighPeaksAtBetaAndGaussianAtItsCentre) {
  std::vector<float> w(129);
  rayleigh_weighting(kBeta, w);
  EXPECT_EQ(w[0], 0.0f);
  EXPECT_EQ(argmax(w, 0, 129), 43);
  // tau / beta^2 exp(-tau^2 / 2 beta^2) by hand at tau = 86 (60 BPM).
  EXPECT_NEAR(w[86], 86.0 / (kBeta * kBeta) * std::exp(-86.0 * 86.0 / (2 * kBeta * kBeta)), 1e-7);
  std::vector<float> g(100);
  gaussian_weighting(50.0, 4.0, g);
  EXPECT_FLOAT_EQ(g[50], 1.0f);
  EXPECT_NEAR(g[54], std::exp(-0.5), 1e-6);
  std::vector<float> r(10);
  recency_weighting(2.0, r);
  EXPECT_FLOAT_EQ(r[0], 1.0f);
  EXPECT_FLOAT_EQ(r[2], 0.5f);
  EXPECT_FLOAT_EQ(r[4], 0.25f);
  EXPECT_THROW(rayleigh_weighting(0.0, w), Error);
  EXPECT_THROW(gaussian_weighting(1.0, -1.0, g), Error);
}

TEST(CombFilterBank, PicksThePeriodOfASyntheticAcf) {
  // An ACF with peaks (3 lags wide) at every multiple of 40.
  std::vector<float> acf(512, 0.0f);
  for (int m = 40; m < 512; m += 40) {
    acf[m] = 1.0f;
    acf[m - 1] = acf[m + 1] = 0.5f;
  }
  std::vector<float> rayleigh(129), out(129);
  rayleigh_weighting(kBeta, rayleigh);
  comb_filter_bank(acf, 4, rayleigh, out);
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_EQ(argmax(out, 1, 129), 40);
  // Flat weighting: 40 and 80 both collect four peaks; 20 only every other one.
  std::vector<float> flat(129, 1.0f);
  comb_filter_bank(acf, 4, flat, out);
  EXPECT_GT(out[40], 1.9f * out[20]);
  EXPECT_NEAR(out[80], out[40], 1e-5f);
  // By hand, tau = 40, weights 1: 1 + (0.5+1+0.5)/3 + (0.5+1+0.5)/5 + (0.5+1+0.5)/7
  // (element p spans 2p-1 lags: p=1 is acf[40] alone, p=2 is acf[79..81], ...).
  EXPECT_NEAR(out[40], 1.0 + 2.0 / 3 + 2.0 / 5 + 2.0 / 7, 1e-5);
  EXPECT_THROW(comb_filter_bank(acf, 4, std::span(flat).first(10), out), Error);
  EXPECT_THROW(comb_filter_bank(acf, 0, flat, out), Error);
}

TEST(CombFilterBank, RayleighPrefers120BpmBetweenEqualCandidates) {
  // The ACF of an impulse train at 43 samples (120 BPM): the comb at 43 and
  // at 86 (60 BPM) collect the same four peaks, so only the prior decides.
  const std::vector<float> x = impulse_train(512, 43);
  std::vector<float> acf(512), flat(129, 1.0f), rayleigh(129), out(129);
  unbiased_autocorrelation(x, acf);
  comb_filter_bank(acf, 4, flat, out);
  ASSERT_NEAR(out[86] / out[43], 1.0, 0.1);
  rayleigh_weighting(kBeta, rayleigh);
  comb_filter_bank(acf, 4, rayleigh, out);
  EXPECT_EQ(argmax(out, 1, 129), 43);
  EXPECT_GT(out[43], 2.0f * out[86]);  // w(43)/w(86) = exp(3/2)/2 = 2.24
}

TEST(CombFilterBank, ShortAcfScalesByTheElementsThatFit) {
  // 100 lags: at tau = 30 elements 1..3 fit (90 < 100), at tau = 60 only 1.
  std::vector<float> acf(100, 1.0f), flat(61, 1.0f), out(61);
  comb_filter_bank(acf, 4, flat, out);
  // Every element of a flat ACF averages to 1: the sum of 4 whatever fits.
  EXPECT_NEAR(out[30], 4.0f, 1e-5f);
  EXPECT_NEAR(out[60], 4.0f, 1e-5f);
}

TEST(QuadraticPeak, RecoversTheVertexOfAParabola) {
  std::vector<float> y(20);
  for (int i = 0; i < 20; ++i) y[i] = float(-(i - 10.3) * (i - 10.3));
  EXPECT_NEAR(quadratic_peak_position(y, argmax(y, 0, 20)), 10.3, 1e-4);
  EXPECT_EQ(quadratic_peak_position(y, 0), 0.0);  // an edge: no neighbours
}

TEST(Meter, ThreeFromAccentsEveryThirdBeatFourFromEveryFourth) {
  std::vector<float> acf(512);
  unbiased_autocorrelation(impulse_train(512, 40, 0, 3.0f, 3), acf);
  EXPECT_EQ(meter_from_acf(acf, 40.0), 3);
  unbiased_autocorrelation(impulse_train(512, 40, 0, 3.0f, 4), acf);
  EXPECT_EQ(meter_from_acf(acf, 40.0), 4);
  // Slow beats: six periods do not fit, three against four still decides.
  unbiased_autocorrelation(impulse_train(512, 100, 0, 3.0f, 3), acf);
  EXPECT_EQ(meter_from_acf(acf, 100.0), 3);
}

TEST(ImpulseTrainAlignment, FindsTheAgeOfTheLastBeat) {
  // Beats 7 samples before the newest one, every 40: ages 7, 47, 87, ...
  std::vector<float> odf(512, 0.0f);
  for (int age = 7; age < 512; age += 40) odf[511 - age] = 1.0f;
  odf[511 - 27] = 3.0f;  // one loud off-beat hit does not outweigh the train
  std::vector<float> recency(512), score(41);
  recency_weighting(86.0, recency);
  ASSERT_EQ(impulse_train_alignment(odf, 40.0, recency, score), 40);
  EXPECT_EQ(argmax(score, 0, 40), 7);
  // A fractional period still lands on the train (rounded ages).
  std::fill(odf.begin(), odf.end(), 0.0f);
  for (double age = 12; age < 512; age += 43.07) odf[511 - long(std::lround(age))] = 1.0f;
  std::vector<float> score2(44);
  EXPECT_EQ(impulse_train_alignment(odf, 43.07, recency, score2), 44);
  EXPECT_EQ(argmax(score2, 0, 44), 12);
  EXPECT_THROW(impulse_train_alignment(odf, 40.0, recency, std::span(score).first(10)), Error);
  EXPECT_THROW(impulse_train_alignment(odf, 0.5, recency, score), Error);
}

TEST(Meter, PeakLagsWidenWhereTheAcfIsRead) {
  // A waltz whose bar peaks sit two lags late (at 122 and 242 for a period of
  // 40): read within +-2 lags they say 3, at the exact multiples nothing does.
  std::vector<float> acf(512, 0.0f);
  acf[80] = acf[160] = 0.5f;
  acf[122] = acf[242] = 1.0f;
  EXPECT_EQ(meter_from_acf(acf, 40.0), 3);
  EXPECT_EQ(meter_from_acf(acf, 40.0, 0), 4);
  EXPECT_THROW(meter_from_acf(acf, 40.0, -1), Error);
}

}  // namespace
}  // namespace robodance::beat
