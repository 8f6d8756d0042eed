// Tests for the safety rules of src/robot_ros/ros_backend.cpp, with the
// simulated robot of src/sim_robot/ in this process (its fault injection
// needs it here): every fault stops the dance within a second, with a clear
// one-line error, cancels the goals and sends nothing more.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "robodance/robot_ros/ros_node.hpp"
#include "robodance/sim_robot/ros_sim_robot.hpp"
#include "ros_test_env.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

class RosFaults : public rt::WithFaultyRobot {
 protected:
  // A robot at home under `ns` and a backend that has brought it home.
  void start(const std::string& ns, RosBackendConfig cfg = {}) {
    make_robot(ns);
    RosBackendConfig c = rt::backend_config(ns);
    c.handle_sigint = cfg.handle_sigint;
    connect(c);
  }

  // After a fault: the arms come to rest (after braking: the servos are
  // limited in acceleration) and hold, and nothing more reaches the robot.
  void expect_stopped_for_good(std::size_t goals_at_fault) {
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    const JointVector q0 = robot_->q();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_LT((robot_->q() - q0).cwiseAbs().maxCoeff(), 1e-3) << "the arms kept moving";
    expect_no_goal_after(goals_at_fault);
  }
};

TEST_F(RosFaults, SilentJointStatesStopTheDance) {
  start("/silent");
  Clock::time_point cut;
  std::thread injector([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(kFirstBeat_s + 1.4 * kMove_s));
    cut = Clock::now();
    robot_->set_publishing(false);
  });
  std::size_t k = 0;
  const std::string error = dance_until_error(k);
  const double took = since(cut);
  injector.join();
  ASSERT_FALSE(error.empty());
  EXPECT_EQ(k, 1u);
  EXPECT_GT(took, 0.0);
  EXPECT_LT(took, 1.0);
  EXPECT_EQ(error, "ros backend: " + backend_->fault());
  EXPECT_NE(error.find("/silent/joint_states silent for"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  const std::size_t goals = robot_->goals().size();
  EXPECT_EQ(goals, 2u * (1 + 2));  // go_to and two moves, both arms
  // The cancel reached the robot: the running move's goals were preempted.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto log = robot_->goals();
  EXPECT_EQ(log[log.size() - 1].outcome, "PREEMPTED");
  EXPECT_EQ(log[log.size() - 2].outcome, "PREEMPTED");
  expect_stopped_for_good(goals);
}

// States that stopped 0.3 s before a move's goals go out (inside the 0.5 s
// silence timeout): the move is not sent on them.
TEST_F(RosFaults, GoalsAreNotSentOnStaleStates) {
  start("/stale_send");
  const double send_s = kFirstBeat_s + 2 * kMove_s - backend_->config().lead_s;  // the third move's goals
  std::thread injector([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(send_s - 0.3));
    robot_->set_publishing(false);
  });
  std::size_t k = 0;
  const std::string error = dance_until_error(k);
  injector.join();
  EXPECT_EQ(k, 2u);
  EXPECT_NE(error.find("execute: the latest /stale_send/joint_states is 0.3"), std::string::npos) << error;
  EXPECT_NE(error.find("s old (more than 0.20 s); nothing sent"), std::string::npos) << error;
  const std::size_t goals = robot_->goals().size();
  EXPECT_EQ(goals, 2u * (1 + 2));
  expect_stopped_for_good(goals);
}

TEST_F(RosFaults, PathToleranceAbortStopsTheDance) {
  start("/jam");
  // Jam the joint that moves most in the second move, as it starts.
  const int joint = [&] {
    Eigen::Index i = 0;
    (targets_[1] - targets_[0]).cwiseAbs().maxCoeff(&i);
    return int(i);
  }();
  ASSERT_GT(std::abs(targets_[1][joint] - targets_[0][joint]), 0.5);
  std::thread injector([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(kFirstBeat_s + kMove_s));
    robot_->jam_joint(joint);
  });
  std::size_t k = 0;
  const std::string error = dance_until_error(k);
  const Clock::time_point caught = Clock::now();
  injector.join();
  ASSERT_FALSE(error.empty());
  EXPECT_EQ(k, 1u);
  EXPECT_NE(error.find("PATH_TOLERANCE_VIOLATED"), std::string::npos) << error;
  EXPECT_NE(error.find(model_.joint(joint).name), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);

  // The abort, seen by the robot, and the stop, seen by the caller: within a second.
  const auto log = robot_->goals();
  const SimGoalRecord* aborted = nullptr;
  for (const auto& g : log)
    if (g.outcome == "ABORTED") aborted = &g;
  ASSERT_NE(aborted, nullptr);
  EXPECT_EQ(aborted->error_code, -4);  // PATH_TOLERANCE_VIOLATED
  const double abort_age = ros_bridge::ros_now_s() - aborted->ended_s;
  EXPECT_LT(abort_age - since(caught), 1.0);
  // The other arm's goal was cancelled: it holds.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  int preempted = 0;
  for (const auto& g : robot_->goals()) preempted += g.outcome == "PREEMPTED";
  EXPECT_EQ(preempted, 1);
  robot_->jam_joint(joint, false);
  expect_stopped_for_good(log.size());
}

TEST_F(RosFaults, CtrlCStopsTheDance) {
  RosBackendConfig cfg;
  cfg.handle_sigint = true;
  start("/sigint", cfg);
  std::thread injector([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(kFirstBeat_s + 0.5 * kMove_s));
    std::raise(SIGINT);
  });
  const Clock::time_point began = Clock::now();
  std::size_t k = 0;
  const std::string error = dance_until_error(k);
  injector.join();
  EXPECT_EQ(error, "ros backend: interrupted (SIGINT)");
  EXPECT_EQ(k, 0u);
  EXPECT_LT(since(began), kFirstBeat_s + 0.5 * kMove_s + 1.0);
  expect_stopped_for_good(robot_->goals().size());
  ros_bridge::clear_sigint();
}

TEST_F(RosFaults, MoveFromElsewhereIsRefusedBeforeSending) {
  start("/elsewhere");
  const std::size_t goals = robot_->goals().size();
  // Checked from another pose than where the arms are: its collision check does not hold.
  const MoveCommand cmd = make_move_command(model_, targets_[1], targets_[2], kFirstBeat_s, kMove_s);
  try {
    backend_->execute(cmd);
    FAIL() << "a move checked from elsewhere was executed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("refused a move checked from elsewhere"), std::string::npos) << e.what();
  }
  expect_stopped_for_good(goals);
}

TEST_F(RosFaults, FirstMoveNeedsGoTo) {
  robot_ = std::make_unique<RosSimRobot>(model_, rt::sim_config("/nohome"), home_);
  RosBackend backend(model_, rt::backend_config("/nohome"));
  const MoveCommand cmd = make_move_command(model_, backend.observe(), rt::pose(poses_, "arms_up").q, 0.5, 2.0);
  EXPECT_THROW(backend.execute(cmd), Error);
  EXPECT_TRUE(robot_->goals().empty());
  EXPECT_TRUE(backend.fault().empty());  // a refusal, not a fault: go_to still works
}

// A call that comes after its start keeps the robot safe (no stamp in the
// past) and its deadline: it starts late, and says so.
TEST_F(RosFaults, LateCallStartsLateButKeepsTheDeadline) {
  start("/late");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double planned = 0.1;  // already past
  const MoveResult r =
      backend_->execute(make_move_command(model_, backend_->observe(), targets_[0], planned, kMove_s));
  EXPECT_TRUE(r.reached[0] && r.reached[1]);
  const RosStats s = backend_->stats();
  EXPECT_EQ(s.late_starts, 1);
  EXPECT_GT(s.moves.back().stamp_s, s.moves.back().sent_s);  // still in the future when sent
  EXPECT_LT(backend_->clock_s(), planned + kMove_s);          // returned before the planned deadline
}

}  // namespace
