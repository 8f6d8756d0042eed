// Meter and downbeats from beat-synchronous accents: the low band (kick,
// bass) marks bar starts, so its accents split into bar phases with the most
// contrast at the true beats-per-bar.
#include <algorithm>
#include <cmath>

#include "../checks.hpp"
#include "detail.hpp"

namespace robodance::beat::detail {
namespace {
// Share of the accents' variance explained by their phase modulo m, and the
// strongest phase.
std::pair<double, int> phase_contrast(const std::vector<double>& a, int m) {
  std::vector<double> sum(m, 0.0);
  std::vector<int> count(m, 0);
  double mean = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) sum[k % m] += a[k], ++count[k % m], mean += a[k];
  mean /= double(a.size());
  double total = 0.0;
  for (double v : a) total += (v - mean) * (v - mean);
  double between = 0.0;
  int best = 0;
  for (int j = 0; j < m; ++j) {
    if (count[j] == 0) continue;
    const double mj = sum[j] / count[j];
    between += count[j] * (mj - mean) * (mj - mean);
    if (mj > sum[best] / std::max(1, count[best])) best = j;
  }
  return {total > 0.0 ? between / total : 0.0, best};
}
}  // namespace

MeterEstimate estimate_meter(const OnsetFeatures& f, std::span<const double> beat_frames,
                             const MultifeatureConfig::MeterRules& rules) {
  MeterEstimate m;
  if (beat_frames.size() < std::size_t(rules.min_beats) || f.frames() == 0) return m;
  // Accent: the strongest low-band flux within +-accent_frames of each beat,
  // relative to the file's mean (so loudness does not matter).
  std::vector<double> a;
  a.reserve(beat_frames.size());
  double mean = 0.0;
  for (float v : f.low) mean += v;
  mean = mean / double(f.frames()) + 1e-9;
  for (double bf : beat_frames) a.push_back(accent(f.low, bf, rules.accent_frames) / mean);
  const auto [c3, p3] = phase_contrast(a, 3);
  const auto [c4, p4] = phase_contrast(a, 4);
  // A 4/4 bar also splits in halves (kick on 1 and 3), which a 3/4 bar cannot.
  const auto [c2, p2] = phase_contrast(a, 2);
  (void)p2;
  if (c3 > c4 && c3 > c2) {
    m.meter = 3;
    m.first_downbeat = p3;
  } else {
    m.meter = 4;
    m.first_downbeat = p4;
  }
  return m;
}

}  // namespace robodance::beat::detail
