// Tests for src/robot_ros/ros_backend.cpp and ros_node.cpp without a master:
// none at the start, and one that dies mid-dance. One test, in two phases:
// roscpp reads ROS_MASTER_URI once per process, so both use the same port.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "robodance/sim_robot/ros_sim_robot.hpp"
#include "ros_test_env.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

TEST(RosNoMaster, NoMasterFailsFastAndALostMasterStopsTheDance) {
  ROBODANCE_REQUIRE_ROSCORE();
  const Model model = baxter();
  const JointVector home = rt::pose(baxter_poses(), "home").q;
  rt::Master& master = rt::master();  // the environment points at a port nobody serves yet

  // Phase 1: nothing answers at ROS_MASTER_URI.
  RosBackendConfig cfg = rt::backend_config("/nomaster");
  cfg.connect_timeout_s = 1.0;
  const Clock::time_point t0 = Clock::now();
  try {
    RosBackend backend(model, cfg);
    FAIL() << "connected without a master";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no ROS master answers"), std::string::npos) << msg;
    EXPECT_NE(msg.find(master.uri()), std::string::npos) << msg;
  }
  EXPECT_LT(since(t0), 2.0);

  // Phase 2: the master comes, the dance starts, the master dies.
  ASSERT_TRUE(master.start(/*bare=*/true));
  RosSimRobot robot(model, rt::sim_config("/nomaster"), home);
  cfg.connect_timeout_s = 5.0;
  RosBackend backend(model, cfg);
  backend.go_to(home);
  const double move_s = 1.5;
  const auto targets = rt::dance(model, baxter_poses(), home, 3, move_s - backend.settle_s());
  ASSERT_EQ(targets.size(), 3u);

  Clock::time_point killed;
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(0.4 + 1.3 * move_s));
    killed = Clock::now();
    master.kill();
  });
  std::string error;
  std::size_t k = 0;
  try {
    for (; k < targets.size(); ++k)
      backend.execute(make_move_command(model, backend.observe(), targets[k], 0.4 + double(k) * move_s, move_s));
  } catch (const Error& e) {
    error = e.what();
  }
  const double took = since(killed);
  killer.join();
  EXPECT_EQ(k, 1u);
  EXPECT_NE(error.find("ros backend: lost the ROS master at " + master.uri()), std::string::npos) << error;
  EXPECT_LT(took, 1.0);
  // The robot (whose connections outlive the master) got the cancel and no more goals.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto log = robot.goals();
  EXPECT_EQ(log.size(), 2u * (1 + 2));
  EXPECT_EQ(log.back().outcome, "PREEMPTED");
  EXPECT_THROW(backend.execute(make_move_command(model, targets[1], targets[2], 20.0, move_s)), Error);
  EXPECT_EQ(robot.goals().size(), log.size());

  // A master again, so that the node's unregistering at exit is quick.
  EXPECT_TRUE(master.start(/*bare=*/true));
}

}  // namespace
