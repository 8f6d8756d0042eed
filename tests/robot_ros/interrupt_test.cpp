// Ctrl-C while the command learns on the robot (the paper's way: most of an
// hour of real time): the arms stop, the table learned so far is kept, and
// the exit status says it was interrupted.
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <iterator>

#include "ros_test_env.hpp"
#include "support/child_process.hpp"
#include "support/test_support.hpp"

namespace {

namespace rt = robodance::test::ros;
using robodance::test::ChildProcess;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class RosInterrupt : public rt::WithMaster {
 protected:
  void SetUp() override {
    WithMaster::SetUp();
    if (stopped()) return;
    ASSERT_EQ(robodance::test::run_command(cli_ + " example -o '" + wav_ + "' --bpm 160 --duration 20").status, 0);
  }

  /// Runs `args` until its stderr says a move on the robot was learned, then
  /// Ctrl-C; its exit status and stderr.
  std::pair<int, std::string> interrupt_after_first_move(const std::vector<std::string>& args) {
    std::vector<std::string> argv{cli_};
    argv.insert(argv.end(), args.begin(), args.end());
    ChildProcess cmd(argv, dir_.file("out.txt"), err_);
    const bool learning = robodance::test::wait_until(
        [&] { return read_text(err_).find("learning on the robot: 1/1000 moves") != std::string::npos; }, 60.0);
    EXPECT_TRUE(learning) << read_text(err_);
    cmd.signal(SIGINT);
    const std::optional<int> status = cmd.wait(10.0);
    EXPECT_TRUE(status.has_value()) << "still running 10 s after Ctrl-C";
    return {status.value_or(-1), read_text(err_)};
  }

  /// The number of moves a saved table says it learned.
  static int moves_in(const std::string& json) {
    const std::string key = "\"moves\": ";
    const auto at = json.find(key);
    return at == std::string::npos ? -1 : std::atoi(json.c_str() + at + key.size());
  }

  const std::string cli_ = ROBODANCE_CLI;
  robodance::test::TempDir dir_;
  const std::string wav_ = dir_.file("track.wav"), err_ = dir_.file("err.txt");
};

TEST_F(RosInterrupt, LearnKeepsTheTableLearnedSoFar) {
  rt::SimChild robot("/robot");
  ASSERT_TRUE(robot.running());
  const std::string q = dir_.file("q.json");
  const auto [status, err] = interrupt_after_first_move({"learn", wav_, "--backend", "ros", "-o", q});
  EXPECT_EQ(status, 130) << err;
  EXPECT_NE(err.find("interrupted (Ctrl-C) after "), std::string::npos) << err;
  const std::string table = read_text(q);
  const int moves = moves_in(table);
  EXPECT_GE(moves, 1) << table;
  EXPECT_LT(moves, 1000) << table;
  EXPECT_NE(err.find("after " + std::to_string(moves) + " of 1000 moves"), std::string::npos) << err;
}

TEST_F(RosInterrupt, DanceLearningOnTheRobotKeepsItsTableAndDoesNotDance) {
  rt::SimChild robot("/robot");
  ASSERT_TRUE(robot.running());
  const std::string out = dir_.file("dance.json");
  const auto [status, err] =
      interrupt_after_first_move({"dance", wav_, "--backend", "ros", "--learn-on-robot", "-o", out});
  EXPECT_EQ(status, 130) << err;
  EXPECT_NE(err.find(dir_.file("dance.q.json") + " holds the table learned so far"), std::string::npos) << err;
  EXPECT_GE(moves_in(read_text(dir_.file("dance.q.json"))), 1);
  EXPECT_FALSE(std::filesystem::exists(out)) << "no dance after Ctrl-C";
}

}  // namespace
