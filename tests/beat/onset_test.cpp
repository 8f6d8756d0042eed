// Tests for src/beat/paper/onset.cpp: the complex-domain onset function on
// hand-made spectra (hand-computed values) and on STFT frames of known signals.
#include "robodance/beat/onset.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#include "robodance/beat/stft.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {
namespace {

using cf = std::complex<float>;

std::vector<cf> phasors(int bins, double phase, float magnitude = 1.0f) {
  return std::vector<cf>(bins, std::polar(magnitude, static_cast<float>(phase)));
}

// Onset values of every hop of `x` through the paper's STFT.
std::vector<float> onset_values(const std::vector<float>& x, bool rectified = false) {
  Stft stft;
  ComplexDomainOnset onset({.bins = stft.config().bins(), .rectified = rectified});
  std::vector<float> out;
  for (std::size_t i = 0; i + 512 <= x.size(); i += 512) out.push_back(onset.push(stft.push({x.data() + i, 512})));
  return out;
}

TEST(ComplexDomainOnset, HandComputedValuesOnItsOwnSpectra) {
  constexpr int kBins = 4;
  ComplexDomainOnset onset({.bins = kBins});
  // Frame 0 is predicted from silence: the whole magnitude deviates.
  EXPECT_NEAR(onset.push(phasors(kBins, 0.0)), 4.0, 1e-5);
  // Frame 1: phase 0.3, predicted 2*0 - 0 = 0 (frame -1 is silent, phase 0):
  // |e^{j0.3} - 1| = 2 sin(0.15) per bin.
  EXPECT_NEAR(onset.push(phasors(kBins, 0.3)), 4.0 * 2.0 * std::sin(0.15), 1e-5);
  // Frame 2: phase advancing linearly (0, 0.3, 0.6) is predicted exactly.
  EXPECT_NEAR(onset.push(phasors(kBins, 0.6)), 0.0, 1e-5);
  // Frame 3: a phase jump of pi/2 on top of the predicted 0.9: |j - 1| = sqrt 2.
  EXPECT_NEAR(onset.push(phasors(kBins, 0.9 + std::numbers::pi / 2)), 4.0 * std::sqrt(2.0), 1e-4);
  // Frame 4: magnitude doubles at the predicted phase: deviation 1 per bin.
  const double predicted = 2 * (0.9 + std::numbers::pi / 2) - 0.6;
  EXPECT_NEAR(onset.push(phasors(kBins, predicted, 2.0f)), 4.0, 1e-4);
}

TEST(ComplexDomainOnset, RectifiedIgnoresFallingMagnitudes) {
  ComplexDomainOnset plain({.bins = 3}), rectified({.bins = 3, .rectified = true});
  for (auto* o : {&plain, &rectified}) {
    o->push(phasors(3, 0.0, 2.0f));
    o->push(phasors(3, 0.0, 2.0f));
  }
  // Magnitude halves at the predicted phase: plain counts |1 - 2| per bin, rectified nothing.
  EXPECT_NEAR(plain.push(phasors(3, 0.0, 1.0f)), 3.0, 1e-5);
  EXPECT_EQ(rectified.push(phasors(3, 0.0, 1.0f)), 0.0f);
}

TEST(ComplexDomainOnset, ClickPeaksInTheFramesThatContainIt) {
  // One impulse at sample 20*512 + 100: frames 20 and 21 contain it (frame k's
  // window is [(k-1)*512, (k+1)*512)), frame 22 is the first without it.
  std::vector<float> x(40 * 512, 0.0f);
  x[20 * 512 + 100] = 1.0f;
  const std::vector<float> odf = onset_values(x);
  const auto peak = std::max_element(odf.begin(), odf.end()) - odf.begin();
  EXPECT_TRUE(peak == 20 || peak == 21) << "peak in frame " << peak;
  for (int k = 0; k < 20; ++k) EXPECT_EQ(odf[k], 0.0f) << "frame " << k << " sees nothing yet";
  for (std::size_t k = 24; k < odf.size(); ++k) EXPECT_EQ(odf[k], 0.0f) << "frame " << k;
  EXPECT_GT(odf[peak], 10.0f);
}

TEST(ComplexDomainOnset, SteadySineIsPredictedAfterTheFirstFrames) {
  // 440 Hz is between bins (43.07 Hz apart): every bin still advances its
  // phase linearly, which the prediction follows exactly.
  std::vector<float> x(60 * 512);
  for (std::size_t n = 0; n < x.size(); ++n) x[n] = 0.5f * float(std::sin(2.0 * std::numbers::pi * 440.0 * n / 44100.0));
  const std::vector<float> odf = onset_values(x);
  const float start = *std::max_element(odf.begin(), odf.begin() + 3);
  ASSERT_GT(start, 1.0f);
  for (std::size_t k = 4; k < odf.size(); ++k) EXPECT_LT(odf[k], 1e-3f * start) << "frame " << k;
}

TEST(ComplexDomainOnset, ResetPredictsFromSilenceAgain) {
  ComplexDomainOnset onset({.bins = 2});
  const float first = onset.push(phasors(2, 0.5));
  onset.push(phasors(2, 0.5));
  onset.reset();
  EXPECT_FLOAT_EQ(onset.push(phasors(2, 0.5)), first);
}

TEST(ComplexDomainOnset, RejectsBadInput) {
  EXPECT_THROW(ComplexDomainOnset({.bins = 0}), Error);
  ComplexDomainOnset onset({.bins = 4});
  EXPECT_THROW(onset.push(phasors(3, 0.0)), Error);
  std::vector<cf> bad = phasors(4, 0.0);
  bad[2] = {std::nanf(""), 0.0f};
  EXPECT_THROW(onset.push(bad), Error);
  std::string message;
  try {
    onset.push(phasors(5, 0.0));
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_EQ(message, "onset: push needs a spectrum of 4 bins, got 5");
}

}  // namespace
}  // namespace robodance::beat
