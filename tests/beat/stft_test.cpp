// Tests for src/beat/stft.cpp's checks: robodance::Error, the library's one exception type.
#include "robodance/beat/stft.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "robodance/error.hpp"

namespace robodance::beat {
namespace {

std::string message(StftConfig cfg) {
  try {
    Stft s(cfg);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(StftChecks, ABadConfigThrowsError) {
  EXPECT_EQ(message({44100, 1023, 512}), "stft: frame must be even and >= 2, got 1023");
  EXPECT_EQ(message({44100, 1024, 0}), "stft: hop must be in 1..frame, got 0");
  EXPECT_EQ(message({0, 1024, 512}), "stft: sample rate must be positive, got 0");
}

TEST(StftChecks, AWrongHopThrowsError) {
  Stft s({44100, 1024, 512});
  const std::vector<float> hop(511, 0.0f);
  try {
    s.push(hop);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "stft: push needs exactly 512 samples, got 511");
  }
}

}  // namespace
}  // namespace robodance::beat
