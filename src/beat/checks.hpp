// Helpers every beat method shares (not installed): the one wording of a
// config check, and the median the tempo figures are made of.
#pragma once
#include <algorithm>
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
