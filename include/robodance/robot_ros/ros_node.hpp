/// \file ros_node.hpp
/// The one ROS 1 node of a process, shared by the ROS backend and the
/// simulated Baxter (roscpp allows a single node per process).
///
/// The master is found the ROS way: ROS_MASTER_URI, and ROS_IP or
/// ROS_HOSTNAME for the address this node advertises. roscpp's own SIGINT
/// handler is not installed: Ctrl-C belongs to the program (RosBackend turns
/// it into a safe stop). Master calls give up after a second instead of
/// roscpp's default of retrying forever, so a lost master is an error, not a
/// hang. Only the ROS layers (robot_ros, sim_robot) include this header.
#pragma once
#include <string>

#include "robodance/units.hpp"

namespace robodance::robot::ros_bridge {

/// Initialises and starts the process's node named `name` (the first caller's
/// name wins) once the master answers. Throws Error("ROS master URI: no ROS
/// master answers (is roscore running? ROS_MASTER_URI=...)") after timeout_s.
void ensure_node(const std::string& name, Seconds timeout_s);

/// Unregisters and stops the node (ros::shutdown): before taking a master
/// down, so that the node does not wait on it at exit. No ROS object of this
/// process may be used afterwards.
void shutdown_node();

/// One look-up at the master (getPid over XML-RPC): true when it answers.
/// Needs ensure_node() first.
bool master_alive();

/// The master this process talks to (ROS_MASTER_URI, or roscpp's default).
std::string master_uri();

/// ROS time now [s since the epoch] (the wall clock unless /use_sim_time).
double ros_now_s();

/// Ctrl-C as a request, not a kill: the first SIGINT sets a flag that
/// sigint_requested() reports; a second one, before the flag is seen to, ends
/// the process the default way (a program that does not stop must still be
/// stoppable). Counted: the previous handler comes back with the last release.
void install_sigint_handler();
void release_sigint_handler();
bool sigint_requested();
/// Clears the flag (a test that raised SIGINT itself).
void clear_sigint();

}  // namespace robodance::robot::ros_bridge
