// Tests for util/check.hpp: the one wording of a size check and of a field check.
#include "robodance/util/check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "robodance/error.hpp"

namespace robodance::util {
namespace {

template <class F>
std::string message(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CheckSize, PassesOnTheSizeAndNamesBothOtherwise) {
  EXPECT_NO_THROW(check_size("spectrogram", "push needs exactly", 441, 441, "samples"));
  EXPECT_EQ(message([] { check_size("spectrogram", "push needs exactly", 441, 400, "samples"); }),
            "spectrogram: push needs exactly 441 samples, got 400");
  EXPECT_NO_THROW(check_min_size("comb", "weighting needs at least", 4, 5, "values"));
  EXPECT_EQ(message([] { check_min_size("comb", "weighting needs at least", 4, 3, "values"); }),
            "comb: weighting needs at least 4 values, got 3");
}

TEST(Require, NamesTheComponentFieldRuleAndValue) {
  EXPECT_NO_THROW(require(true, "davies", "hop", ">= 1", 0));
  EXPECT_EQ(message([] { require(false, "davies", "hop", ">= 1", 0); }), "davies: hop must be >= 1, got 0");
  EXPECT_EQ(message([] { require(false, "synth", "peak", "in (0, 0.9)", 0.95); }),
            "synth: peak must be in (0, 0.9), got 0.95");
  EXPECT_EQ(message([] { require(false, "x", "v", "finite", std::numeric_limits<double>::infinity()); }),
            "x: v must be finite, got inf");
  EXPECT_EQ(message([] { require(false, "x", "n", "small", std::size_t(1000000)); }), "x: n must be small, got 1000000");
  constexpr Checks check{"beat dbn"};
  EXPECT_NO_THROW(check(true, "max_bpm", "above min_bpm", 100.0));
  EXPECT_EQ(message([&] { check(false, "max_bpm", "above min_bpm", 100.0); }),
            "beat dbn: max_bpm must be above min_bpm, got 100");
  EXPECT_EQ(message([&] { check.fail("max_bpm", "above min_bpm", -0.5); }),
            "beat dbn: max_bpm must be above min_bpm, got -0.5");
}

}  // namespace
}  // namespace robodance::util
