// robodance sim-robot: a simulated Baxter on ROS, serving the two
// FollowJointTrajectory actions and /robot/joint_states like the real one,
// so the whole ROS pipeline runs without a robot.
#include <iostream>

#include "backends.hpp"
#include "common.hpp"
#ifdef ROBODANCE_HAVE_ROS
#include "robodance/sim_robot/ros_sim_robot.hpp"
#endif

namespace robodance::cli {

void register_sim_robot_command(CLI::App& app) {
#ifdef ROBODANCE_HAVE_ROS
  static robot::RosSimRobotConfig cfg;
  auto* s = app.add_subcommand("sim-robot",
                               "Serve a simulated Baxter on ROS (JTAS actions, /robot/joint_states at 100 Hz) "
                               "at ROS_MASTER_URI until Ctrl-C");
  s->add_option("--backend", cfg.backend, "Servo model behind the joint states")
      ->check(CLI::IsMember({"kinematic"}))
      ->capture_default_str();
  s->add_option("--rate", cfg.publish_hz, "joint_states rate [Hz]")->check(real_range(1.0, 1000.0))->capture_default_str();
  s->footer("ROS arguments: __name:=NAME renames the node (default robodance_sim_robot, one robot per "
            "namespace), __ns:=/NS serves robot/joint_states and robot/limb/... under /NS, from:=to remaps a name.");
  s->callback([] {
    cfg.ros_args = ros_arguments();
    robot::run_sim_robot(cfg, std::cout);
  });
#else
  (void)app;  // this build has no ROS: the command is not offered
#endif
}

}  // namespace robodance::cli
