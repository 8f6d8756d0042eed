// Tests for util/warning.cpp: the library's warnings reach the program's sink,
// or stderr by default.
#include "robodance/util/warning.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

namespace robodance::util {
namespace {

TEST(Warning, DefaultIsOneLineOnStderr) {
  testing::internal::CaptureStderr();
  warn("stdin: overrun: 12 ms of audio lost");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "robodance: stdin: overrun: 12 ms of audio lost\n");
}

TEST(Warning, AnInstalledSinkGetsThemAndTheDefaultComesBack) {
  std::vector<std::string> got;
  const WarningSink before = set_warning_sink([&](std::string_view m) { got.emplace_back(m); });
  EXPECT_FALSE(before);  // the default
  testing::internal::CaptureStderr();
  warn("one");
  warn("two");
  const WarningSink mine = set_warning_sink({});
  warn("three");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "robodance: three\n");
  EXPECT_EQ(got, (std::vector<std::string>{"one", "two"}));
  ASSERT_TRUE(mine);
  mine("four");
  EXPECT_EQ(got.back(), "four");
}

TEST(Warning, ThreadsWarnWhileTheSinkChanges) {
  std::atomic<int> a{0}, b{0};
  set_warning_sink([&](std::string_view) { ++a; });
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([] {
      for (int i = 0; i < 2000; ++i) warn("x");
    });
  for (int i = 0; i < 200; ++i) set_warning_sink(i % 2 ? WarningSink([&](std::string_view) { ++a; })
                                                        : WarningSink([&](std::string_view) { ++b; }));
  for (auto& t : threads) t.join();
  set_warning_sink({});
  EXPECT_EQ(a + b, 4 * 2000);
}

}  // namespace
}  // namespace robodance::util
