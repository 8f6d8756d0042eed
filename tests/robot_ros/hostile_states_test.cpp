// Tests for the joint-state checks of src/robot_ros/ros_backend.cpp and
// ros_convert.cpp: broken or hostile /robot/joint_states stop the dance on
// arrival (well before the 0.5 s silence timeout), with an error naming the
// problem, and nothing is sent after; a flood of good states starves nothing.
// The simulated robot runs in this process with its own publishing off: the
// test publishes its joints instead (the robot's q(), 100 Hz), and corrupts
// that stream from a given time on.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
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

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

using Corruption = std::function<void(sensor_msgs::JointState&)>;

class RosHostileStates : public rt::WithFaultyRobot {
 protected:
  void TearDown() override {
    quit_ = true;
    if (mirror_.joinable()) mirror_.join();
  }

  // The robot under `ns`, its joints published by the test every period_s.
  void start(const std::string& ns, double period_s = 0.01) {
    make_robot(ns);
    robot_->set_publishing(false);
    ros::NodeHandle nh;
    pub_ = nh.advertise<sensor_msgs::JointState>(ns + "/joint_states", 100);
    period_s_ = period_s;
    mirror_ = std::thread([this] { mirror(); });
    connect(rt::backend_config(ns));
  }

  void mirror() {
    sensor_msgs::JointState msg;
    for (int i = 0; i < model_.nq(); ++i) msg.name.push_back(model_.joint(i).name);
    auto next = Clock::now();
    while (!quit_) {
      sensor_msgs::JointState m = msg;
      const JointVector q = robot_->q();
      m.position.assign(q.data(), q.data() + q.size());
      m.header.stamp = ros::Time::now();
      const Clock::time_point at = corrupt_at_;
      if (at != Clock::time_point{} && Clock::now() >= at) {
        if (injected_.load() == Clock::time_point{}) injected_ = Clock::now();
        corruption_(m);
      }
      pub_.publish(m);
      ++published_;
      next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s_));
      std::this_thread::sleep_until(next);
    }
  }

  // Corrupts the published states from the middle of the second move on;
  // expects the dance to stop within well under the silence timeout, with
  // `expected` in the error, no goal sent after, none left running.
  void expect_caught(const std::string& ns, const Corruption& c, const std::string& expected) {
    start(ns);
    corruption_ = c;
    const double inject_s = kFirstBeat_s + 1.4 * kMove_s;
    // The backend's clock is 0 now (go_to just returned).
    corrupt_at_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(inject_s));
    std::size_t k = 0;
    const std::string error = dance_until_error(k);
    const double took = since(injected_);
    const std::size_t goals = robot_->goals().size();
    ASSERT_FALSE(error.empty()) << "the dance went on";
    EXPECT_EQ(k, 1u);
    EXPECT_NE(error.find(expected), std::string::npos) << error;
    EXPECT_EQ(error, "ros backend: " + backend_->fault());
    EXPECT_EQ(error.find('\n'), std::string::npos);
    EXPECT_LT(took, 0.2) << error;  // on arrival, not after the 0.5 s timeout
    EXPECT_EQ(goals, 2u * (1 + 2));  // go_to and two moves: no third
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    expect_no_goal_after(goals);
  }

  ros::Publisher pub_;
  std::thread mirror_;
  std::atomic<bool> quit_{false};
  double period_s_ = 0.01;
  Corruption corruption_;
  std::atomic<Clock::time_point> corrupt_at_{Clock::time_point{}}, injected_{Clock::time_point{}};
  std::atomic<long> published_{0};
};

TEST_F(RosHostileStates, NaNStopsTheDance) {
  expect_caught("/nan", [](sensor_msgs::JointState& m) { m.position[0] = kNaN; },
                "/nan/joint_states: left_s0 is NaN");
}

TEST_F(RosHostileStates, InfinityStopsTheDance) {
  expect_caught("/inf", [](sensor_msgs::JointState& m) { m.position[9] = -std::numeric_limits<double>::infinity(); },
                "/inf/joint_states: right_e0 is -inf");
}

TEST_F(RosHostileStates, AFarOutOfRangePositionStopsTheDance) {
  expect_caught("/range", [](sensor_msgs::JointState& m) { m.position[3] = 10.0; },
                "/range/joint_states: left_e1 at 10.000 rad, beyond its limits -0.050 .. 2.618");
}

TEST_F(RosHostileStates, AShortPositionArrayStopsTheDance) {
  expect_caught("/short", [](sensor_msgs::JointState& m) { m.position.pop_back(); },
                "/short/joint_states: 14 names but 13 positions");
}

TEST_F(RosHostileStates, AWrongVelocityArrayStopsTheDance) {
  expect_caught("/vel", [](sensor_msgs::JointState& m) { m.velocity.assign(3, 0.0); },
                "/vel/joint_states: 14 names but 3 velocities");
}

TEST_F(RosHostileStates, AMissingJointStopsTheDance) {
  expect_caught("/missing",
                [](sensor_msgs::JointState& m) {
                  m.name.pop_back();
                  m.position.pop_back();
                },
                "/missing/joint_states: right_w2 is missing (13 of the 14 arm joints named)");
}

TEST_F(RosHostileStates, ADuplicateJointStopsTheDance) {
  expect_caught("/twice", [](sensor_msgs::JointState& m) { m.name[1] = "left_s0"; },
                "/twice/joint_states: left_s0 is named twice");
}

TEST_F(RosHostileStates, StaleStampsStopTheDance) {
  expect_caught("/stale", [](sensor_msgs::JointState& m) { m.header.stamp -= ros::Duration(2.0); },
                "/stale/joint_states: a state stamped 2.00 s ago");
}

TEST_F(RosHostileStates, OutOfOrderStampsStopTheDance) {
  // Each state stamped a little earlier than the one before.
  auto back = std::make_shared<double>(0.0);
  expect_caught("/order",
                [back](sensor_msgs::JointState& m) {
                  *back += 0.02;
                  m.header.stamp -= ros::Duration(*back);
                },
                "/order/joint_states: stamps went back");
}

// Names the backend does not know, and none of the arm's: another source's
// states, skipped; the robot's own then missing, the silence timeout says so.
TEST_F(RosHostileStates, UnknownNamesOnlyAreSkippedAndTheirSilenceNamed) {
  start("/unknown");
  corruption_ = [](sensor_msgs::JointState& m) {
    for (auto& n : m.name) n = "gripper_" + n;
  };
  corrupt_at_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(kFirstBeat_s + 1.4 * kMove_s));
  std::size_t k = 0;
  const std::string error = dance_until_error(k);
  const double took = since(injected_);
  EXPECT_EQ(k, 1u);
  EXPECT_NE(error.find("/unknown/joint_states: no state naming the arm joints for 0.5"), std::string::npos) << error;
  EXPECT_NE(error.find("messages named none of them"), std::string::npos) << error;
  EXPECT_GT(took, 0.45);  // the timeout counts from the last good state, a tick before
  EXPECT_LT(took, 1.0);
}

// 10 kHz of good states through a whole dance: every move on time and
// reached, and the heap does not grow with the messages.
TEST_F(RosHostileStates, AFloodOfStatesStarvesNothing) {
  start("/flood", 1e-4);
  const double heap0 = rt::heap_in_use_mb();
  const long published0 = published_;
  const auto t0 = Clock::now();
  std::size_t k = 0;
  for (; k < targets_.size(); ++k) {
    const MoveResult r = backend_->execute(
        make_move_command(model_, backend_->observe(), targets_[k], kFirstBeat_s + double(k) * kMove_s, kMove_s));
    EXPECT_TRUE(r.reached[0] && r.reached[1]) << "move " << k;
  }
  const double rate = double(published_ - published0) / since(t0);
  const double grown_mb = rt::heap_in_use_mb() - heap0;
  std::cout << "flood: " << rate << " states/s, heap in use grew " << grown_mb << " MB\n";
  EXPECT_GT(rate, 3000.0) << "the test did not flood";
  EXPECT_LT(grown_mb, 2.0);
  EXPECT_TRUE(backend_->fault().empty()) << backend_->fault();
  const RosStats s = backend_->stats();
  EXPECT_EQ(s.late_starts, 0);
  for (std::size_t m = 1; m < s.moves.size(); ++m)
    for (int a = 0; a < kArms; ++a) EXPECT_LE(s.moves[m].start_lag_s[std::size_t(a)], 0.03) << "move " << m;
}

// A second robot publishing on the robot's topic (another process, with its
// states remapped there): which one is the arm? A fault, before any move.
TEST_F(RosHostileStates, ASecondPublisherOfTheArmJointsStopsTheRobot) {
  start("/twopub");
  const std::size_t goals = robot_->goals().size();
  rt::SimChild other("", "__ns:=/other /other/robot/joint_states:=/twopub/joint_states");
  ASSERT_TRUE(other.running());
  const auto until = Clock::now() + std::chrono::seconds(10);
  while (backend_->fault().empty() && Clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const std::string fault = backend_->fault();
  EXPECT_NE(fault.find("/twopub/joint_states: arm joints from "), std::string::npos) << fault;
  EXPECT_NE(fault.find("/other/robodance_sim_robot"), std::string::npos) << fault;
  EXPECT_NE(fault.find("(two robots on one topic?)"), std::string::npos) << fault;
  std::size_t k = 0;
  EXPECT_NE(dance_until_error(k), "");
  EXPECT_EQ(k, 0u);
  EXPECT_EQ(robot_->goals().size(), goals) << "a goal was sent after the fault";
}

}  // namespace
