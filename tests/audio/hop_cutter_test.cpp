// Tests for src/audio/hop_cutter.cpp: blocks of any length come out as the
// same samples in whole hops, in order, with the remainder kept, counted and
// zero-padded on request.
#include "robodance/audio/hop_cutter.hpp"

#include <gtest/gtest.h>

#include "robodance/error.hpp"

#include <numeric>
#include <random>
#include <stdexcept>

namespace robodance::audio {
namespace {

std::vector<float> ramp(std::size_t n) {
  std::vector<float> x(n);
  std::iota(x.begin(), x.end(), 1.0f);
  return x;
}

TEST(HopCutter, BlocksOfAnyLengthGiveTheSameHopsAsOneCut) {
  const std::vector<float> x = ramp(10007);
  for (std::size_t hop : {1u, 7u, 441u, 512u}) {
    std::mt19937 rng{static_cast<unsigned>(hop)};
    std::uniform_int_distribution<std::size_t> len(0, 3 * hop);
    HopCutter cut(hop);
    std::vector<float> got;
    std::size_t at = 0, calls = 0;
    while (at < x.size()) {
      const std::size_t n = std::min(len(rng), x.size() - at);
      cut.push(std::span<const float>(x).subspan(at, n), [&](std::span<const float> h) {
        ASSERT_EQ(h.size(), hop);
        got.insert(got.end(), h.begin(), h.end());
        ++calls;
        // During the call the count stands at the hop's end.
        EXPECT_EQ(cut.samples_pushed(), std::int64_t(got.size()));
      });
      at += n;
    }
    EXPECT_EQ(calls, x.size() / hop) << "hop " << hop;
    ASSERT_EQ(got.size() + cut.pending().size(), x.size());
    EXPECT_TRUE(std::equal(got.begin(), got.end(), x.begin()));
    EXPECT_TRUE(std::equal(cut.pending().begin(), cut.pending().end(), x.begin() + long(got.size())));
    EXPECT_EQ(cut.samples_pushed(), std::int64_t(x.size()));
  }
}

TEST(HopCutter, WholeHopsInABlockArePassedInPlace) {
  const std::vector<float> x = ramp(25);
  HopCutter cut(10);
  std::vector<const float*> starts;
  cut.push(std::span<const float>(x).first(3), [&](std::span<const float> h) { starts.push_back(h.data()); });
  EXPECT_TRUE(starts.empty());
  cut.push(std::span<const float>(x).subspan(3), [&](std::span<const float> h) { starts.push_back(h.data()); });
  ASSERT_EQ(starts.size(), 2u);
  // Samples 1-10 straddled two blocks: a copy, lying outside x.
  EXPECT_TRUE(starts[0] < x.data() || starts[0] >= x.data() + x.size());
  EXPECT_EQ(starts[1], x.data() + 10);   // samples 11-20 lay whole in the second
  EXPECT_EQ(cut.pending().size(), 5u);
}

TEST(HopCutter, ZeroPaddedTailIsAWholeHopOnce) {
  HopCutter cut(4);
  EXPECT_TRUE(cut.take_zero_padded().empty());
  const std::vector<float> x = ramp(6);
  int hops = 0;
  cut.push(x, [&](std::span<const float>) { ++hops; });
  EXPECT_EQ(hops, 1);
  const auto tail = cut.take_zero_padded();
  ASSERT_EQ(tail.size(), 4u);
  EXPECT_EQ(tail[0], 5.0f);
  EXPECT_EQ(tail[1], 6.0f);
  EXPECT_EQ(tail[2], 0.0f);
  EXPECT_EQ(tail[3], 0.0f);
  EXPECT_TRUE(cut.pending().empty());
  EXPECT_TRUE(cut.take_zero_padded().empty());
  EXPECT_EQ(cut.samples_pushed(), 6);  // padding is not counted as pushed
}

TEST(HopCutter, ThrowingCallbackDropsTheRestAndLeavesTheCutterUsable) {
  HopCutter cut(3);
  const std::vector<float> x = ramp(10);
  int calls = 0;
  EXPECT_THROW(cut.push(x,
                        [&](std::span<const float>) {
                          if (++calls == 2) throw std::runtime_error("stop");
                        }),
               std::runtime_error);
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(cut.pending().empty());
  std::vector<float> next;
  cut.push(x, [&](std::span<const float> h) { next.insert(next.end(), h.begin(), h.end()); });
  EXPECT_EQ(next, std::vector<float>(x.begin(), x.begin() + 9));
}

TEST(HopCutter, RejectsAnEmptyHop) {
  try {
    HopCutter cut(0);
    ADD_FAILURE() << "a hop of 0 accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "hop cutter: a hop must be at least 1 sample, got 0");
  }
}

}  // namespace
}  // namespace robodance::audio
