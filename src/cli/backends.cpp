#include "backends.hpp"

#include "robodance/error.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/model.hpp"
#ifdef ROBODANCE_HAVE_ROS
#include "robodance/robot_ros/ros_backend.hpp"
#endif
#ifdef ROBODANCE_HAVE_MUJOCO
#include "robodance/robot_mujoco/mujoco_backend.hpp"
#endif

namespace robodance::cli {

void add_robot_options(CLI::App* cmd, RobotOptions& o) {
  auto* urdf =
      cmd->add_option("--urdf", o.urdf, "Another two-armed robot, from its URDF (give its poses with --poses)");
  // The links name parts of that URDF: Baxter's model would ignore them.
  cmd->add_option("--urdf-base", o.arms.base_link, "URDF link the arms hang from")->capture_default_str()->needs(urdf);
  cmd->add_option("--urdf-left-tip", o.arms.left_tip, "URDF link at the end of the left arm")
      ->capture_default_str()
      ->needs(urdf);
  cmd->add_option("--urdf-right-tip", o.arms.right_tip, "URDF link at the end of the right arm")
      ->capture_default_str()
      ->needs(urdf);
}

robot::Model make_model(const RobotOptions& o) { return o.urdf.empty() ? robot::baxter() : robot::load_urdf(o.urdf, o.arms); }

std::unique_ptr<robot::Backend> make_backend(const std::string& name, const robot::Model& model) {
  if (name == "kinematic") return std::make_unique<robot::KinematicBackend>(model);
#ifdef ROBODANCE_HAVE_MUJOCO
  if (name == "mujoco") return std::make_unique<robot::MujocoBackend>(model);
#endif
#ifdef ROBODANCE_HAVE_ROS
  if (name == "ros") {
    robot::RosBackendConfig cfg;
    cfg.ros_args = ros_arguments();
    return std::make_unique<robot::RosBackend>(model, cfg);
  }
#endif
  throw Error("--backend", "unknown robot backend '" + name + "' (this build has: " + backend_names() + ")");
}

std::unique_ptr<robot::Backend> make_backend(const std::string& name) { return make_backend(name, robot::baxter()); }

Seconds move_margin_s(robot::Backend& backend) { return backend.settle_s(); }

bool tie_real_time_clock(robot::Backend& backend, std::function<Seconds()> clock_s) {
  if (!backend.real_time()) return false;
  backend.set_clock(std::move(clock_s));
  return true;
}

namespace {
std::vector<std::string> backend_list() {
  std::vector<std::string> names{"kinematic"};
#ifdef ROBODANCE_HAVE_MUJOCO
  names.emplace_back("mujoco");
#endif
#ifdef ROBODANCE_HAVE_ROS
  names.emplace_back("ros");
#endif
  return names;
}
}  // namespace

std::string backend_names() {
  std::string names;
  for (const std::string& n : backend_list()) names += (names.empty() ? "" : ", ") + n;
  return names;
}

CLI::Validator backend_check() {
  return CLI::Validator(
      [](std::string& name) -> std::string {
        for (const std::string& n : backend_list())
          if (n == name) return {};
        return "unknown robot backend '" + name + "' (this build has: " + backend_names() + ")";
      },
      "BACKEND");
}

namespace {
std::vector<std::string> g_ros_args;
}

void take_ros_arguments(int& argc, char** argv) {
#ifdef ROBODANCE_HAVE_ROS
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]).find(":=") != std::string::npos)
      g_ros_args.emplace_back(argv[i]);
    else
      argv[kept++] = argv[i];
  }
  argc = kept;
  argv[argc] = nullptr;
#else
  (void)argc;
  (void)argv;
#endif
}

const std::vector<std::string>& ros_arguments() { return g_ros_args; }

robot::PoseSet load_dance_poses(const std::string& file, const robot::Model& model) {
  robot::PoseSet set = robot::load_poses(file, model);
  if (set.size() < 2) throw Error(file, "has one pose: a dance moves between at least two");
  return set;
}

}  // namespace robodance::cli
