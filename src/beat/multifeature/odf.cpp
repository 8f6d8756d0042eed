// The combined onset function: adaptive per-feature normalisation (moving
// RMS), weighted sum, moving-mean removal, half-wave rectification.
#include <algorithm>
#include <cmath>

#include "detail.hpp"
#include "robodance/beat/multifeature.hpp"

namespace robodance::beat {
namespace detail {

std::vector<double> moving_mean(std::span<const float> x, std::size_t window, bool squared) {
  const std::size_t n = x.size();
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + (squared ? double(x[i]) * x[i] : double(x[i]));
  std::vector<double> out(n);
  const std::size_t half = window / 2;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i > half ? i - half : 0, hi = std::min(n, i + half + 1);
    out[i] = (prefix[hi] - prefix[lo]) / double(hi - lo);
  }
  return out;
}

std::vector<float> normalised(const std::vector<float>& x, double frame_rate_hz, const MultifeatureConfig& cfg) {
  const std::size_t n = x.size();
  std::vector<float> out(n, 0.0f);
  double global = 0.0;
  for (float v : x) global += double(v) * v;
  global = n ? std::sqrt(global / double(n)) : 0.0;
  if (!(global > 0.0)) return out;  // a silent feature adds nothing
  // The floor keeps near-silent passages from being blown up to full scale.
  const double floor = cfg.onset.normalise_floor * global;
  const std::size_t window = std::max<std::size_t>(1, std::size_t(cfg.normalise_window_s * frame_rate_hz));
  const std::vector<double> ms = moving_mean(x, window, true);
  for (std::size_t i = 0; i < n; ++i) out[i] = float(x[i] / std::max(std::sqrt(ms[i]), floor));
  return out;
}

}  // namespace detail

std::vector<float> onset_function(const OnsetFeatures& f, const MultifeatureConfig& cfg) {
  cfg.validate();
  const std::size_t n = f.frames();
  std::vector<float> combined(n, 0.0f);
  if (n == 0) return combined;
  const std::vector<float>* feats[4] = {&f.low, &f.mid, &f.high, &f.complex_domain};
  const double weights[4] = {cfg.low_weight, cfg.mid_weight, cfg.high_weight, cfg.complex_weight};
  double wsum = 0.0;
  for (int k = 0; k < 4; ++k) {
    if (weights[k] <= 0.0) continue;
    const std::vector<float> x = detail::normalised(*feats[k], f.frame_rate_hz, cfg);
    if (std::all_of(x.begin(), x.end(), [](float v) { return v == 0.0f; })) continue;
    wsum += weights[k];
    for (std::size_t i = 0; i < n; ++i) combined[i] += float(weights[k] * x[i]);
  }
  if (wsum <= 0.0) return std::vector<float>(n, 0.0f);
  for (float& v : combined) v = float(v / wsum);
  // Removing the local mean keeps dense passages from lifting every frame.
  const std::vector<double> mean =
      detail::moving_mean(combined, std::size_t(cfg.onset.mean_window_s * f.frame_rate_hz), false);
  for (std::size_t i = 0; i < n; ++i) combined[i] = std::max(0.0f, float(combined[i] - mean[i]));
  return combined;
}

}  // namespace robodance::beat
