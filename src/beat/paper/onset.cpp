#include "robodance/beat/onset.hpp"

#include <cmath>
#include <string>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

void OnsetConfig::validate() const {
  if (bins < 1) util::field_error("onset", "bins", ">= 1", bins);
}

ComplexDomainOnset::ComplexDomainOnset(OnsetConfig cfg) : cfg_(cfg) {
  cfg_.validate();
  magnitude_1_.assign(cfg_.bins, 0.0f);
  phasor_1_.assign(cfg_.bins, {1.0f, 0.0f});
  phasor_2_.assign(cfg_.bins, {1.0f, 0.0f});
}

void ComplexDomainOnset::reset() {
  std::fill(magnitude_1_.begin(), magnitude_1_.end(), 0.0f);
  std::fill(phasor_1_.begin(), phasor_1_.end(), std::complex<float>{1.0f, 0.0f});
  std::fill(phasor_2_.begin(), phasor_2_.end(), std::complex<float>{1.0f, 0.0f});
}

float ComplexDomainOnset::push(std::span<const std::complex<float>> spectrum) {
  util::check_size("onset", "push needs a spectrum of", std::size_t(cfg_.bins), spectrum.size(), "bins");
  double gamma = 0.0;
  for (int k = 0; k < cfg_.bins; ++k) {
    // Plain real arithmetic: std::complex's operator* and abs go through
    // __mulsc3 / hypot (inf and NaN handling), ten times slower here.
    const float re = spectrum[k].real(), im = spectrum[k].imag();
    const float magnitude = std::sqrt(re * re + im * im);
    if (!std::isfinite(magnitude)) throw Error("onset", "non-finite spectrum value in bin " + std::to_string(k));
    // Unit phasors instead of angles: exp(j(2 phi1 - phi2)) = u1 * u1 * conj(u2)
    // needs no atan2/sincos, and a silent bin keeps phase 0 as atan2(0, 0) would.
    const float a = phasor_1_[k].real(), b = phasor_1_[k].imag();
    const float c = phasor_2_[k].real(), d = -phasor_2_[k].imag();
    const float sq_re = a * a - b * b, sq_im = 2.0f * a * b;     // u1^2
    const float pr = sq_re * c - sq_im * d, pi = sq_re * d + sq_im * c;  // * conj(u2)
    const float m1 = magnitude_1_[k];
    if (!cfg_.rectified || magnitude >= m1) {
      const float dr = re - m1 * pr, di = im - m1 * pi;
      gamma += std::sqrt(dr * dr + di * di);
    }
    phasor_2_[k] = phasor_1_[k];
    phasor_1_[k] = magnitude > 0.0f ? std::complex<float>{re / magnitude, im / magnitude} : std::complex<float>{1.0f, 0.0f};
    magnitude_1_[k] = magnitude;
  }
  return static_cast<float>(gamma);
}

}  // namespace robodance::beat
