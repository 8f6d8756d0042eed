// Helpers every beat method shares (not installed): the one wording of a
// config check, the accent near a beat, and the median the tempo figures are
// made of.
#pragma once
#include <algorithm>
#include <cmath>
#include <span>
#include <sstream>
#include <vector>

#include "robodance/error.hpp"

namespace robodance::beat::detail {

/// Throws Error("<component>: <field> must be <rule>, got <value>") unless ok.
template <class T>
void require(bool ok, const char* component, const char* field, const char* rule, T got) {
  if (ok) return;
  std::ostringstream s;
  s << field << " must be " << rule << ", got " << got;
  throw Error(component, s.str());
}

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
