// Replays every seed (fuzz/corpus/NAME) and every kept finding
// (fuzz/regressions/NAME) through its fuzz harness (fuzz/harness.hpp) in the
// normal build, so the release and asan suites hold the fuzzers' findings
// fixed: each input is either accepted or refused with robodance::Error,
// never a crash, another exception, a sanitizer report or a hang.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <stdexcept>
#include <vector>

#include "harness.hpp"

namespace fs = std::filesystem;
using robodance::fuzz::Entry;

namespace {

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const fs::path kFuzzDir = fs::path(ROBODANCE_SOURCE_DIR) / "fuzz";

// Runs one input; returns whether the parser accepted it. Fails the test on a
// slow input: libFuzzer's limit is 1 s; a loaded CI machine under ASan gets 10.
bool replay(const Entry& h, const fs::path& p) {
  const auto data = bytes_of(p);
  const auto t0 = std::chrono::steady_clock::now();
  bool accepted = false;
  try {
    accepted = h.run(data);
  } catch (const std::exception& e) {
    ADD_FAILURE() << p << ": an exception other than robodance::Error: " << e.what();
  } catch (...) {
    ADD_FAILURE() << p << ": a non-std exception";
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 10.0) << p << " took " << s << " s";
  return accepted;
}

class Replay : public testing::TestWithParam<Entry> {};

}  // namespace

namespace robodance::fuzz {
void PrintTo(const Entry& e, std::ostream* os) { *os << e.name; }  // gtest's name for a harness
}  // namespace robodance::fuzz

namespace {

// The seeds are the project's own valid files (and a few broken ones): at
// least one must parse, or the fuzzer would start from nothing but refusals.
TEST_P(Replay, SeedsParseOrFailCleanly) {
  const auto seeds = files_in(kFuzzDir / "corpus" / std::string(GetParam().name));
  ASSERT_FALSE(seeds.empty()) << "no seeds for " << GetParam().name;
  int accepted = 0;
  for (const auto& p : seeds) accepted += replay(GetParam(), p) ? 1 : 0;
  EXPECT_GT(accepted, 0) << "no seed of " << GetParam().name << " parses";
}

// Every input a fuzzer (or a reading of the parser) once broke the library
// with, minimised and kept. Each is a file the parser must refuse with its
// clear error -- before its fix some were taken with a wrapped or undefined
// number -- except one named "ok-*", which it must accept.
TEST_P(Replay, RegressionsFailCleanly) {
  for (const auto& p : files_in(kFuzzDir / "regressions" / std::string(GetParam().name))) {
    const bool must_accept = p.filename().string().rfind("ok-", 0) == 0;
    EXPECT_EQ(replay(GetParam(), p), must_accept) << p << (must_accept ? " was refused" : " was accepted");
  }
}

INSTANTIATE_TEST_SUITE_P(Harnesses, Replay, testing::ValuesIn(robodance::fuzz::harnesses().begin(),
                                                               robodance::fuzz::harnesses().end()),
                         [](const testing::TestParamInfo<Entry>& i) { return std::string(i.param.name); });

}  // namespace
