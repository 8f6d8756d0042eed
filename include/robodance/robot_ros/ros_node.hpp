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
#include <vector>

#include "robodance/units.hpp"

namespace robodance::robot::ros_bridge {

/// Initialises and starts the process's node (the first caller's settings
/// win) once the master answers. `name` is the default name; `anonymous`
/// gives it a unique suffix (ros::init_options::AnonymousName: several such
/// nodes may run on one master); `ros_args` are the ROS command-line
/// arguments, applied as ros::init applies them: "from:=to" remaps a name,
/// "__name:=n" renames the node (and turns the suffix off), "__ns:=/ns" puts
/// it and its relative names in a namespace, "_param:=value" sets a private
/// parameter. Throws Error("ROS argument ...") for an argument without
/// ":=" or an invalid name, and Error("ROS master URI: no ROS master answers
/// (is roscore running? ROS_MASTER_URI=...)") after timeout_s.
void ensure_node(const std::string& name, bool anonymous, const std::vector<std::string>& ros_args,
                 Seconds timeout_s);

/// The node's full name ("/robodance_1734..."); "" before ensure_node().
std::string node_name();
/// False once ROS has shut the node down: the master's request (another node
/// registered with the same name) or shutdown_node().
bool node_ok();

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
