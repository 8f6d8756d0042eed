// A log-spaced filterbank over STFT magnitudes, shared by the multifeature
// onsets and the learned tracker's spectrogram (not installed).
#pragma once
#include <algorithm>
#include <cmath>
#include <complex>
#include <span>
#include <vector>

#include "robodance/error.hpp"

namespace robodance::beat::detail {

// |X| * scale per bin into mag, through the scratch re, im (X.size() each).
// Split first: GCC does not vectorise a loop over interleaved complex values.
inline void magnitudes(std::span<const std::complex<float>> X, float scale, float* __restrict re,
                       float* __restrict im, float* __restrict mag) {
  const std::size_t n = X.size();
  for (std::size_t k = 0; k < n; ++k) re[k] = X[k].real() * scale, im[k] = X[k].imag() * scale;
  for (std::size_t k = 0; k < n; ++k) mag[k] = std::sqrt(re[k] * re[k] + im[k] * im[k]);
}

struct LogFilterbank {
  int first_bin = 0, last_bin = 0;  // bins [first, last) feed the bands
  std::vector<int> band_start;      // first bin of each band, then last_bin
  std::vector<float> band_width;    // bins per band
  std::vector<double> band_low_hz;  // frequency of each band's first bin
  int bands = 0;

  LogFilterbank(int sample_rate, int frame, double min_hz, double max_hz, int bands_per_octave) {
    const double bin_hz = double(sample_rate) / frame;
    const double top_hz = std::min(max_hz, sample_rate / 2.0);
    first_bin = std::max(1, int(std::ceil(min_hz / bin_hz)));
    last_bin = std::min(frame / 2, int(std::floor(top_hz / bin_hz)) + 1);
    if (last_bin <= first_bin + 2) throw Error("filterbank", "frame too short for the band range");
    // A band narrower than a bin would repeat its neighbour, so empty bands
    // are dropped and the indices renumbered.
    int prev_raw = -1;
    for (int k = first_bin; k < last_bin; ++k) {
      const double f = k * bin_hz;
      const int raw = int(std::floor(bands_per_octave * std::log2(f / min_hz)));
      if (raw != prev_raw) {
        ++bands;
        band_low_hz.push_back(f);
        band_width.push_back(0.0f);
        band_start.push_back(k);
        prev_raw = raw;
      }
      band_width.back() += 1.0f;
    }
    band_start.push_back(last_bin);
  }

  /// out[b] = log(1 + gain * mean magnitude of band b); `sum` is scratch of bands floats.
  void apply(const float* magnitude, float gain, float* sum, float* out) const {
    // Band by band, each sum in a register: adding into sum[] bin by bin
    // waited on the store of the previous bin's add.
    for (int b = 0; b < bands; ++b) {
      float s = 0.0f;
      for (int k = band_start[std::size_t(b)]; k < band_start[std::size_t(b) + 1]; ++k) s += magnitude[k];
      sum[b] = s;
    }
    for (int b = 0; b < bands; ++b) out[b] = std::log1p(gain * sum[b] / band_width[b]);
  }
};

}  // namespace robodance::beat::detail
