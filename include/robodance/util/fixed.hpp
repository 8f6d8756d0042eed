/// \file fixed.hpp
/// A number written with a fixed count of decimals, for messages and text
/// output ("0.125", "-3.000"). std::to_chars, not a stream or printf: it
/// ignores the locale, so a robot computer set to a comma locale still
/// writes the numbers other tools read back.
#pragma once
#include <algorithm>
#include <charconv>
#include <string>

namespace robodance::util {

/// x with `digits` decimals (0..17); nan and inf as "nan", "inf", "-inf".
inline std::string fixed(double x, int digits = 3) {
  char buf[360];  // the largest double in full is 309 digits
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed, std::clamp(digits, 0, 17));
  return r.ec == std::errc{} ? std::string(buf, r.ptr) : std::string("?");
}

/// x in the fewest digits that read back as x ("1e+09", "0.1"): a value
/// quoted in a message as a file spelled it.
inline std::string shortest(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return r.ec == std::errc{} ? std::string(buf, r.ptr) : std::string("?");
}

/// x in `digits` significant digits ("1e+30", "2.5e+03"): a magnitude in
/// a message, where all the digits would hide it.
inline std::string significant(double x, int digits = 3) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, std::clamp(digits, 1, 17));
  return r.ec == std::errc{} ? std::string(buf, r.ptr) : std::string("?");
}

}  // namespace robodance::util
