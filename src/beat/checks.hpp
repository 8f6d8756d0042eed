// Helpers every beat method shares (not installed): the accent near a beat
// and the median the tempo figures are made of. (The config checks' wording
// is util::require, robodance/util/check.hpp.)
#pragma once
#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "robodance/util/check.hpp"

namespace robodance::beat::detail {

/// The accent of `x` near `frame`: its maximum within +-w frames of the
/// nearest frame (0 when none of them is inside x; x is >= 0).
inline double accent(std::span<const float> x, double frame, int w) {
  const long c = std::lround(frame);
  double mx = 0.0;
  for (long i = std::max(0L, c - w); i <= std::min(long(x.size()) - 1, c + w); ++i)
    mx = std::max(mx, double(x[std::size_t(i)]));
  return mx;
}

/// Median (the mean of the middle two for an even count); 0 when empty.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + long(mid)));
}

}  // namespace robodance::beat::detail
