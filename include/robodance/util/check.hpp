/// \file check.hpp
/// The library's two checks, in one wording each (every failure throws
/// robodance::Error, "component: problem"):
///   - a size (Pinocchio's PINOCCHIO_CHECK_ARGUMENT_SIZE in spirit):
///       "spectrogram: push needs exactly 441 samples, got 400";
///   - a field of a config: "davies: hop must be >= 1, got 0".
/// The message is built only on failure, so the checks cost a comparison on
/// the streaming objects' push paths and allocate nothing when they pass.
#pragma once
#include <cstddef>
#include <sstream>
#include <string>
#include <string_view>

#include "robodance/error.hpp"

namespace robodance::util {

/// How a checked value appears in a message: as `std::ostream <<` writes it
/// (integers in full, floating point as %g: 0.95, 100, -1, inf, nan).
template <class T>
std::string check_value(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Throws Error(component, "<needs> <expected> <unit>, got <got>") unless got == expected, e.g.
///   check_size("spectrogram", "push needs exactly", 441, hop.size(), "samples").
[[noreturn]] void size_error(std::string_view component, std::string_view needs, std::size_t expected,
                             std::size_t got, std::string_view unit);
inline void check_size(std::string_view component, std::string_view needs, std::size_t expected, std::size_t got,
                       std::string_view unit) {
  if (got != expected) [[unlikely]]
    size_error(component, needs, expected, got, unit);
}
/// The same for a lower bound: throws unless got >= least.
inline void check_min_size(std::string_view component, std::string_view needs, std::size_t least, std::size_t got,
                           std::string_view unit) {
  if (got < least) [[unlikely]]
    size_error(component, needs, least, got, unit);
}

/// Throws Error(component, "<field> must be <rule>, got <value>").
template <class T>
[[noreturn]] void field_error(std::string_view component, std::string_view field, std::string_view rule,
                              const T& got) {
  throw Error(std::string(component), std::string(field) + " must be " + std::string(rule) + ", got " + check_value(got));
}
/// field_error() unless ok, e.g. require(hop >= 1, "davies", "hop", ">= 1", hop).
template <class T>
void require(bool ok, std::string_view component, std::string_view field, std::string_view rule, const T& got) {
  if (!ok) [[unlikely]]
    field_error(component, field, rule, got);
}

/// require() for one component, so a validate() names it once:
///   const util::Checks require{"davies"};  require(hop >= 1, "hop", ">= 1", hop);
struct Checks {
  std::string_view component;
  template <class T>
  void operator()(bool ok, std::string_view field, std::string_view rule, const T& got) const {
    util::require(ok, component, field, rule, got);
  }
  template <class T>
  [[noreturn]] void fail(std::string_view field, std::string_view rule, const T& got) const {
    util::field_error(component, field, rule, got);
  }
};

}  // namespace robodance::util
