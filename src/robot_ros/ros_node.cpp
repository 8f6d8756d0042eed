// The process's ROS node: started once, found through ROS_MASTER_URI.
#include "robodance/robot_ros/ros_node.hpp"

#include <ros/master.h>
#include <ros/ros.h>

#include <chrono>
#include <cstdlib>
#include <mutex>
#include <thread>

#include "robodance/error.hpp"

namespace robodance::robot::ros_bridge {
namespace {

std::mutex g_mutex;
bool g_started = false;

}  // namespace

std::string master_uri() {
  if (ros::isInitialized()) return ros::master::getURI();
  const char* env = std::getenv("ROS_MASTER_URI");
  return env && *env ? env : "http://localhost:11311";
}

void ensure_node(const std::string& name, bool anonymous, const std::vector<std::string>& ros_args,
                 Seconds timeout_s) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_started) return;
  if (!ros::isInitialized()) {
    ros::M_string remappings;
    for (const std::string& a : ros_args) {
      const std::size_t eq = a.find(":=");
      if (eq == std::string::npos || eq == 0)
        throw Error("ROS argument '" + a + "'", "expected name:=value (e.g. __name:=robodance2, __ns:=/robot2)");
      remappings[a.substr(0, eq)] = a.substr(eq + 2);
    }
    uint32_t options = ros::init_options::NoSigintHandler;
    if (anonymous) options |= ros::init_options::AnonymousName;
    try {
      ros::init(remappings, name, options);
    } catch (const ros::Exception& e) {
      throw Error("ROS arguments", e.what());
    }
  }
  // A second, not forever: a dead master must surface as an error.
  ros::master::setRetryTimeout(ros::WallDuration(1.0));
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ros::master::check()) {
    if (std::chrono::steady_clock::now() >= give_up)
      throw Error("ROS master " + ros::master::getURI(),
                  "no ROS master answers (is roscore running? set ROS_MASTER_URI and ROS_IP)");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ros::start();
  // roscpp's rosout logger reads this parameter at the first message, and
  // the read subscribes to it at the master, which counts as registering the
  // node: a node replaced by another of its name then logs "Shutdown request
  // received", re-registers and replaces the replacement, and both end.
  // Read once now, the parameter is cached and later reads register nothing.
  bool unused = false;
  ros::param::getCached("/rosout_disable_topics_generation", unused);
  g_started = true;
}

void shutdown_node() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (ros::isStarted()) ros::shutdown();
}

std::string node_name() { return ros::isInitialized() ? ros::this_node::getName() : std::string(); }

bool node_ok() { return ros::ok(); }

bool master_alive() { return ros::isInitialized() && ros::master::check(); }

double ros_now_s() { return ros::Time::now().toSec(); }

}  // namespace robodance::robot::ros_bridge
