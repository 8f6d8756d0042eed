// `robodance live` on a real capture device that disappears mid-run: a
// private JACK server (tests/support/jack_device.hpp) with a metronome
// playing into it. Skipped, saying why, where jackd2 is not installed.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "robodance/dance/live.hpp"
#include "support/jack_device.hpp"
#include "support/test_support.hpp"

namespace {
using robodance::test::ChildProcess;
using robodance::test::JackDevice;
using robodance::test::TempDir;
using robodance::test::wait_until;
using Clock = std::chrono::steady_clock;

#define ROBODANCE_REQUIRE_JACK() \
  if (auto why_ = JackDevice::unavailable()) GTEST_SKIP() << *why_

const std::string kCli = ROBODANCE_CLI;

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(f, line);) out.push_back(line);
  return out;
}

// Complete lines of a JSON Lines file being written that hold `key`.
int count_with(const std::string& path, const std::string& key) {
  int n = 0;
  for (const auto& line : lines_of(path)) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.contains(key)) ++n;
  }
  return n;
}

std::string text_of(const std::string& path) {
  std::ostringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

// The tracker follows the device: jack_metro at 100 BPM (26460 frames a
// click) gives beats 0.6 s apart and a tempo of 100 BPM within 2 %; Ctrl-C
// ends the session cleanly.
TEST(LiveJack, TracksTheMetronomesTempoFromTheDevice) {
  ROBODANCE_REQUIRE_JACK();
  TempDir d;
  JackDevice jack(100.0);
  const std::string out = d.file("out.jsonl"), err = d.file("err.txt");
  ChildProcess cli({kCli, "live", "--input", JackDevice::kDevice, "--format", "json", "--timeout", "30"}, out, err);
  ASSERT_TRUE(jack.connect_metronome()) << text_of(err);
  // 6 s of context, then a beat every 0.6 s; a loaded machine gets 2 min.
  ASSERT_TRUE(wait_until([&] { return count_with(out, "beat") >= 16 || !cli.running(); }, 120.0))
      << "fewer than 16 beats in 2 min:\n"
      << text_of(out) << text_of(err);
  ASSERT_TRUE(cli.running()) << "ended early: " << text_of(err);
  cli.signal(SIGINT);
  const auto status = cli.wait(60.0);
  ASSERT_TRUE(status) << "did not end on SIGINT";
  EXPECT_EQ(*status, 0) << text_of(err);

  std::vector<double> beats;
  double bpm = 0.0;
  for (const auto& line : lines_of(out)) {
    const auto j = nlohmann::json::parse(line);
    if (!j.contains("beat")) continue;
    beats.push_back(j.at("beat").get<double>());
    bpm = j.at("bpm").get<double>();
  }
  ASSERT_GE(beats.size(), 16u);
  EXPECT_NEAR(bpm, 100.0, 2.0);
  // The last 10 beats, after the tracker has settled: 0.6 s apart.
  std::vector<double> gaps;
  for (std::size_t i = beats.size() - 10; i < beats.size(); ++i) gaps.push_back(beats[i] - beats[i - 1]);
  std::sort(gaps.begin(), gaps.end());
  EXPECT_NEAR(gaps[gaps.size() / 2], 0.6, 0.012);
}

// The device disappears while the robot dances: the command ends at once
// with a non-zero status and one line naming the device, and the session
// log is complete -- every move made before the loss, then the end line.
TEST(LiveJack, ADeviceLostMidDanceEndsWithOneLineAndACompleteLog) {
  ROBODANCE_REQUIRE_JACK();
  TempDir d;
  JackDevice jack(120.0);
  const std::string out = d.file("out.txt"), err = d.file("err.txt"), log = d.file("session.jsonl");
  // A 30 s input timeout: ending well before it shows the loss was seen as a loss.
  ChildProcess cli({kCli, "live", "--input", JackDevice::kDevice, "--dance", "--log", log, "--timeout", "30"}, out,
                   err);
  ASSERT_TRUE(jack.connect_metronome()) << text_of(err);
  ASSERT_TRUE(wait_until([&] { return count_with(log, "move") >= 2 || !cli.running(); }, 180.0))
      << "fewer than 2 moves in 3 min:\n"
      << text_of(err);
  ASSERT_TRUE(cli.running()) << "ended early: " << text_of(err);
  const int moves_before = count_with(log, "move");

  jack.kill();
  const auto killed = Clock::now();
  const auto status = cli.wait(120.0);
  const double took_s = std::chrono::duration<double>(Clock::now() - killed).count();
  ASSERT_TRUE(status) << "still running 2 min after the device was lost:\n" << text_of(err);
  EXPECT_EQ(*status, 1) << text_of(err);  // an error, not a crash (128 + signal)
  EXPECT_LT(took_s, 15.0) << text_of(err);

  const std::string problem = "device 'system': the device stopped delivering audio (disconnected?)";
  const auto err_lines = lines_of(err);
  ASSERT_FALSE(err_lines.empty());
  EXPECT_EQ(err_lines.back(), "robodance: " + problem) << text_of(err);
  EXPECT_EQ(std::count_if(err_lines.begin(), err_lines.end(),
                          [&](const std::string& l) { return l.find(problem) != std::string::npos; }),
            1)
      << text_of(err);

  const auto parsed = robodance::dance::read_live_log(log);  // throws on a malformed line
  EXPECT_FALSE(parsed.truncated);
  ASSERT_TRUE(parsed.end_s.has_value()) << "no end line";
  EXPECT_EQ(nlohmann::json::parse(lines_of(log).back()).count("end"), 1u);
  EXPECT_GE(int(parsed.moves.size()), moves_before);
  for (std::size_t i = 0; i < parsed.moves.size(); ++i) EXPECT_EQ(parsed.moves[i].index, int(i)) << "a move is missing";
  ASSERT_FALSE(parsed.warnings.empty());
  EXPECT_EQ(parsed.warnings.back(), problem);
  // What the console showed is what the log holds.
  const std::string console = text_of(out);
  int console_moves = 0;
  for (std::size_t at = console.find("\nmove "); at != std::string::npos; at = console.find("\nmove ", at + 1))
    ++console_moves;
  EXPECT_EQ(int(parsed.moves.size()), console_moves) << console;
}

}  // namespace
