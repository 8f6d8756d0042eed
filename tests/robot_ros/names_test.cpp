// Tests for the node names of src/robot_ros/ros_node.cpp and the ROS
// arguments of the command line (src/cli/backends.cpp): clients get
// anonymous names, so several share a master; a simulated robot keeps its
// fixed name (one per namespace) unless renamed, and says so when a second
// one with its name replaces it.
#include <gtest/gtest.h>
#include <ros/master.h>
#include <ros/ros.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "robodance/robot_ros/ros_node.hpp"
#include "ros_test_env.hpp"
#include "support/child_process.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;

constexpr double kMove_s = 1.5;

// Homes and dances `moves` moves on `backend`; "" or the error.
std::string short_dance(RosBackend& backend, int moves) {
  try {
    const Model& model = backend.model();
    const JointVector home = rt::pose(baxter_poses(), "home").q;
    backend.go_to(home);
    const auto targets = rt::dance(model, baxter_poses(), home, moves, kMove_s - backend.settle_s());
    if (int(targets.size()) != moves) return "no dance";
    for (int k = 0; k < moves; ++k) {
      const MoveResult r =
          backend.execute(make_move_command(model, backend.observe(), targets[std::size_t(k)], 0.4 + k * kMove_s, kMove_s));
      if (!r.reached[0] || !r.reached[1]) return "move " + std::to_string(k) + " not reached";
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// In a child started with ROBODANCE_TEST_CLIENT_CHILD=<ns>: a client with
// the default (anonymous) name dances on the robot under <ns>; exit 0 when it
// all went well.
bool run_client_child_if_asked() {
  const char* ns = std::getenv("ROBODANCE_TEST_CLIENT_CHILD");
  if (!ns) return false;
  std::string error;
  try {
    RosBackendConfig cfg = rt::backend_config(ns);
    if (const char* args = std::getenv("ROBODANCE_TEST_CLIENT_ARGS")) cfg.ros_args = rt::words(args);
    RosBackend backend(baxter(), cfg);
    std::cerr << "client child: node " << ros_bridge::node_name() << "\n";
    error = short_dance(backend, 3);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!error.empty()) std::cerr << "client child: " << error << "\n";
  std::_Exit(error.empty() ? 0 : 1);
}
const bool kClientChildRan = run_client_child_if_asked();

std::vector<std::string> nodes() {
  std::vector<std::string> n;
  ros::master::getNodes(n);
  return n;
}
bool has_node(const std::string& name) {
  const auto n = nodes();
  return std::find(n.begin(), n.end(), name) != n.end();
}
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class RosNames : public rt::WithMaster {
};

// Two robots, each in its namespace with the default node name, and two
// clients with the default name on one master: both dance, neither is killed.
TEST_F(RosNames, TwoClientsOnOneMasterBothDance) {
  // A bad ROS argument is refused before anything starts.
  RosBackendConfig bad = rt::backend_config("/a/robot");
  bad.ros_args = {"__name"};
  try {
    RosBackend backend(baxter(), bad);
    FAIL() << "a ROS argument without := was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ROS argument '__name': expected name:=value"), std::string::npos) << e.what();
  }

  rt::SimChild robot_a("", "__ns:=/a"), robot_b("", "__ns:=/b");
  ASSERT_TRUE(robot_a.running() && robot_b.running());
  RosBackend backend(baxter(), rt::backend_config("/a/robot"));  // waits for robot a
  const std::string me = ros_bridge::node_name();
  EXPECT_EQ(me.rfind("/robodance_", 0), 0u) << me;  // anonymous: a suffix
  EXPECT_GT(me.size(), std::string("/robodance_").size()) << me;

  ::setenv("ROBODANCE_TEST_CLIENT_CHILD", "/b/robot", 1);
  test::ChildProcess other({"/proc/self/exe", "--gtest_filter=-*"}, "", ::testing::TempDir() + "client_b.err");
  ::unsetenv("ROBODANCE_TEST_CLIENT_CHILD");
  const std::string error = short_dance(backend, 3);
  EXPECT_EQ(error, "");
  EXPECT_TRUE(backend.fault().empty()) << backend.fault();
  EXPECT_TRUE(has_node("/a/robodance_sim_robot"));
  EXPECT_TRUE(has_node("/b/robodance_sim_robot"));
  const auto status = other.wait(30.0);
  EXPECT_EQ(status, std::optional<int>(0)) << slurp(::testing::TempDir() + "client_b.err");
  const std::string other_log = slurp(::testing::TempDir() + "client_b.err");
  EXPECT_NE(other_log.find("client child: node /robodance_"), std::string::npos) << other_log;
  EXPECT_EQ(other_log.find("client child: node " + me + "\n"), std::string::npos) << "both had the same name";
  EXPECT_TRUE(ros_bridge::node_ok());
}

// `robodance sim-robot __name:=baxter2 __ns:=/b2`: the command line's ROS
// arguments reach the node; a client finds the robot under /b2.
TEST_F(RosNames, TheCommandLineRenamesTheSimRobot) {
  const std::string out = ::testing::TempDir() + "renamed.out";
  test::ChildProcess robot({ROBODANCE_CLI, "sim-robot", "__name:=baxter2", "__ns:=/b2", "--rate", "100"}, out, "");
  RosBackendConfig cfg = rt::backend_config("/b2/robot");
  cfg.connect_timeout_s = 10.0;
  RosBackend backend(baxter(), cfg);  // the robot's states and both action servers answer under /b2
  EXPECT_TRUE(has_node("/b2/baxter2"));
  EXPECT_FALSE(has_node("/robodance_sim_robot"));
  EXPECT_TRUE(test::wait_until([&] { return slurp(out).find("serving") != std::string::npos; }, 5.0));
  EXPECT_NE(slurp(out).find("sim-robot: /b2/baxter2 serving /b2/robot/limb/left/follow_joint_trajectory, "
                            "/b2/robot/limb/right/follow_joint_trajectory and /b2/robot/joint_states"),
            std::string::npos)
      << slurp(out);
  robot.signal(SIGINT);
  EXPECT_EQ(robot.wait(10.0), std::optional<int>(0));
}

// A second robot with the same name in the same namespace replaces the first
// (the ROS way), which stops and says why instead of serving on as a ghost.
TEST_F(RosNames, ASecondSimRobotOfTheSameNameReplacesTheFirstWhichSaysSo) {
  ros_bridge::ensure_node("names_test", true, {}, 5.0);
  const std::string err = ::testing::TempDir() + "first.err";
  const std::string out = ::testing::TempDir() + "first.out";
  test::ChildProcess first({ROBODANCE_CLI, "sim-robot", "__ns:=/dup"}, out, err);
  // Serving, i.e. done registering: two nodes of one name that register at
  // once take turns replacing each other at the master, and both end.
  ASSERT_TRUE(test::wait_until([&] { return slurp(out).find("serving") != std::string::npos; }, 10.0));
  ASSERT_TRUE(test::wait_until([] { return has_node("/dup/robodance_sim_robot"); }, 10.0));
  const std::string err2 = ::testing::TempDir() + "second.err";
  test::ChildProcess second({ROBODANCE_CLI, "sim-robot", "__ns:=/dup"}, "", err2);
  const auto status = first.wait(10.0);
  EXPECT_EQ(status, std::optional<int>(1));
  EXPECT_NE(slurp(err).find("robodance: sim-robot: ROS shut the node /dup/robodance_sim_robot down (another node "
                            "registered with its name?)"),
            std::string::npos)
      << slurp(err);
  EXPECT_TRUE(second.running()) << slurp(err2);
  second.signal(SIGTERM);
  EXPECT_EQ(second.wait(10.0), std::optional<int>(0));
}

// Two clients given one name (__name:=dancer): the first is replaced, and
// its dance stops saying so rather than as a lost robot.
TEST_F(RosNames, AClientReplacedByOneOfItsNameSaysSo) {
  rt::SimChild robot("", "__ns:=/c");
  RosBackendConfig cfg = rt::backend_config("/c/robot");
  cfg.ros_args = {"__name:=dancer"};
  RosBackend backend(baxter(), cfg);
  EXPECT_EQ(ros_bridge::node_name(), "/dancer");
  backend.go_to(rt::pose(baxter_poses(), "home").q);
  ::setenv("ROBODANCE_TEST_CLIENT_CHILD", "/c/robot", 1);
  ::setenv("ROBODANCE_TEST_CLIENT_ARGS", "__name:=dancer", 1);
  test::ChildProcess other({"/proc/self/exe", "--gtest_filter=-*"});
  ::unsetenv("ROBODANCE_TEST_CLIENT_CHILD");
  ::unsetenv("ROBODANCE_TEST_CLIENT_ARGS");
  EXPECT_TRUE(test::wait_until([&] { return !backend.fault().empty(); }, 10.0));
  EXPECT_EQ(backend.fault(), "ROS shut this node (/dancer) down (did another node take its name?)");
  other.signal(SIGTERM);
}

}  // namespace
