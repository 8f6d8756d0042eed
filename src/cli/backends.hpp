// The robot backends the command can drive, by name.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::cli {

/// The robot: Baxter as the project describes it, or any two-armed robot from a URDF.
struct RobotOptions {
  std::string urdf;               ///< empty: Baxter
  robot::UrdfArms arms{"base", "left_hand", "right_hand"};
};
void add_robot_options(CLI::App* cmd, RobotOptions& o);
robot::Model make_model(const RobotOptions& o);
/// A pose file to dance between: loaded and checked (robot::load_poses), and
/// holding at least two poses.
robot::PoseSet load_dance_poses(const std::string& file, const robot::Model& model);

/// "kinematic" (default), and "mujoco" / "ros" where this build has them.
std::unique_ptr<robot::Backend> make_backend(const std::string& name, const robot::Model& model);
/// The same for Baxter.
std::unique_ptr<robot::Backend> make_backend(const std::string& name);
std::string backend_names();
/// --backend's check: one of backend_names(), else "unknown robot backend
/// 'NAME' (this build has: ...)" as a usage error, before any work.
CLI::Validator backend_check();

/// ROS's command-line arguments (name:=value: remappings, __name:=,
/// __ns:=, _param:=) are taken out of argv before the options are parsed,
/// as ros::removeROSArgs does, and given to the ROS node (--backend ros,
/// sim-robot). Only in a build with ROS: elsewhere they stay, and are errors.
void take_ros_arguments(int& argc, char** argv);
const std::vector<std::string>& ros_arguments();

/// The part of a move's duration the backend cannot give the arms
/// (RosBackend::settle_s(); 0 for a simulator).
Seconds move_margin_s(robot::Backend& backend);

/// For a backend whose moves take real time (the real robot): ties its clock
/// to `clock_s` (e.g. the live stream's time, so a move stamped at a beat's
/// stream time starts when that audio is heard) and returns true. False,
/// and nothing done, for a simulator (its clock is the commands' own).
bool tie_real_time_clock(robot::Backend& backend, std::function<Seconds()> clock_s);

}  // namespace robodance::cli
