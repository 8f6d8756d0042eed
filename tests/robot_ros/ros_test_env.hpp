// What the ROS tests share: a private roscore on a free loopback port, the
// simulated robot as a child process, and a dance the gate accepts.
//
// The master: one per test process (roscpp reads ROS_MASTER_URI once, at
// ros::init), started on first use on 127.0.0.1:<free port>, with its logs in
// a temp dir, killed when the process ends. ctest runs every test in a
// process of its own, so each test gets its own roscore.
//
// The child: the test executable itself, run again with
// ROBODANCE_TEST_SIM_CHILD set. A static initializer below sees the variable
// before main() and runs run_sim_robot() instead of the tests, so the robot
// talks to the backend over real TCP, as a real robot would.
#pragma once
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "robodance/error.hpp"
#include "robodance/robot/collision.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "robodance/sim_robot/ros_sim_robot.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define ROBODANCE_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROBODANCE_TEST_ASAN 1
#endif
#endif
#ifdef ROBODANCE_TEST_ASAN
// The ASan runtime's (sanitizer/allocator_interface.h, not installed here).
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();
#else
#include <malloc.h>
#endif

extern char** environ;

namespace robodance::test::ros {

/// Bytes of heap in use now (not RSS: freed memory the allocator keeps, or
/// ASan's quarantine, does not count).
inline double heap_in_use_mb() {
#ifdef ROBODANCE_TEST_ASAN
  return double(__sanitizer_get_current_allocated_bytes()) / 1e6;
#else
  const struct mallinfo2 m = mallinfo2();
  return double(m.uordblks + m.hblkhd) / 1e6;
#endif
}

inline bool roscore_installed() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((d + "/roscore").c_str(), X_OK) == 0) return true;
  return false;
}

#define ROBODANCE_REQUIRE_ROSCORE()                                                                      \
  if (!::robodance::test::ros::roscore_installed())                                                      \
  GTEST_SKIP() << "roscore is not installed (Debian 12: apt-get install ros-core-dev python3-rosmaster " \
                  "python3-roslaunch)"

/// A TCP port nobody listens on now (the kernel's pick).
inline int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

inline bool port_open(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(uint16_t(port));
  const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}

/// Starts `argv` in a process group of its own (so that killing the group
/// takes its children too). Returns the pid.
inline pid_t spawn(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], nullptr, &attr, args.data(), environ);
  posix_spawnattr_destroy(&attr);
  return rc == 0 ? pid : -1;
}

/// Signals the process group of `pid` and reaps it, SIGKILL after `grace_s`.
inline void stop_group(pid_t pid, int sig, double grace_s) {
  if (pid <= 0) return;
  ::kill(-pid, sig);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
  while (std::chrono::steady_clock::now() < until) {
    if (::waitpid(pid, nullptr, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(-pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
}

/// The process's master: the environment is set up on construction
/// (ROS_MASTER_URI, ROS_IP=127.0.0.1, logs in a temp dir); start() runs roscore.
class Master {
 public:
  Master() : port_(free_port()) {
    log_dir_ = std::filesystem::temp_directory_path() / ("robodance_ros_" + std::to_string(::getpid()));
    std::filesystem::create_directories(log_dir_);
    ::setenv("ROS_MASTER_URI", uri().c_str(), 1);
    ::setenv("ROS_IP", "127.0.0.1", 1);
    ::unsetenv("ROS_HOSTNAME");
    ::setenv("ROS_HOME", log_dir_.c_str(), 1);
    ::setenv("ROS_LOG_DIR", log_dir_.c_str(), 1);
  }
  ~Master() {
    kill(SIGINT);  // roscore takes its children down on SIGINT
    std::error_code ec;
    std::filesystem::remove_all(log_dir_, ec);
  }
  std::string uri() const { return "http://127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }

  /// Runs roscore and waits until it answers (false after 20 s). `bare`:
  /// rosmaster alone, the process roscore runs as its own session, so that
  /// kill() can take the master down at once, like a machine that dies.
  bool start(bool bare = false) {
    if (pid_ > 0) return true;
    pid_ = bare ? spawn({"rosmaster", "--core", "-p", std::to_string(port_)})
                : spawn({"roscore", "-p", std::to_string(port_)});
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < until) {
      if (port_open(port_)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  /// SIGKILL: the master vanishes at once, as when its machine goes down.
  void kill(int sig = SIGKILL) {
    stop_group(pid_, sig, 5.0);
    pid_ = -1;
  }

 private:
  int port_;
  pid_t pid_ = -1;
  std::filesystem::path log_dir_;
};

inline Master& master() {
  static Master m;
  return m;
}

/// The fixture of a test that needs the master: skips (saying why) without
/// roscore, fails when it does not come up. A fixture that adds to SetUp
/// calls this one first and returns when it skipped or failed.
class WithMaster : public ::testing::Test {
 protected:
  void SetUp() override {
    ROBODANCE_REQUIRE_ROSCORE();
    ASSERT_TRUE(master().start()) << "roscore did not come up at " << master().uri();
  }
  bool stopped() const { return IsSkipped() || HasFatalFailure(); }
};

/// A namespace of its own for each test, so that goals and states of one
/// robot never reach another test's backend.
inline robot::RosSimRobotConfig sim_config(const std::string& ns) {
  robot::RosSimRobotConfig cfg;
  cfg.joint_states_topic = ns + "/joint_states";
  cfg.action_namespace = ns + "/limb";
  return cfg;
}

inline robot::RosBackendConfig backend_config(const std::string& ns) {
  robot::RosBackendConfig cfg;
  cfg.joint_states_topic = ns + "/joint_states";
  cfg.action_namespace = ns + "/limb";
  cfg.handle_sigint = false;  // the test runner keeps its Ctrl-C
  return cfg;
}

inline const robot::Pose& pose(const robot::PoseSet& set, const std::string& name) {
  const int i = set.index_of(name);
  if (i < 0) throw std::runtime_error("no pose " + name);
  return set.poses[std::size_t(i)];
}

/// A dance of n moves from `start` through the pose set: each next pose is
/// the first one in set order (after the previous) that differs, fits the
/// velocity rule in `window_s` and has a collision-free path.
inline std::vector<robot::JointVector> dance(const robot::Model& model, const robot::PoseSet& set,
                                             const robot::JointVector& start, int n, double window_s) {
  std::vector<robot::JointVector> moves;
  robot::JointVector cur = start;
  std::size_t k = 0;
  for (int m = 0; m < n; ++m) {
    bool found = false;
    for (std::size_t tries = 0; tries < set.poses.size() && !found; ++tries, ++k) {
      const robot::JointVector& q = set.poses[k % set.poses.size()].q;
      if ((q - cur).cwiseAbs().maxCoeff() < 0.2) continue;
      if (!robot::fits_in(model, cur, q, window_s)) continue;
      if (robot::find_path_collision(model, cur, q)) continue;
      moves.push_back(q);
      cur = q;
      found = true;
    }
    if (!found) break;
  }
  return moves;
}

/// A test on Baxter with the master up: its model, its 21 poses, home.
class WithBaxter : public WithMaster {
 protected:
  const robot::Model model_ = robot::baxter();
  const robot::PoseSet poses_ = robot::baxter_poses();
  const robot::JointVector home_ = pose(poses_, "home").q;
};

/// The fault tests' fixture: the simulated robot in this process (so the
/// test can inject its faults), a backend that brought it home, and four
/// 1.5 s moves from 0.4 s on its clock.
class WithFaultyRobot : public WithBaxter {
 protected:
  static constexpr double kMove_s = 1.5;
  static constexpr double kFirstBeat_s = 0.4;

  /// The robot at home under `ns`; it publishes its joints unless told not to.
  void make_robot(const std::string& ns) {
    robot_ = std::make_unique<robot::RosSimRobot>(model_, sim_config(ns), home_);
  }
  /// The backend: brings the robot home (its clock starts there) and plans the moves.
  void connect(const robot::RosBackendConfig& cfg) {
    backend_ = std::make_unique<robot::RosBackend>(model_, cfg);
    backend_->go_to(home_);
    targets_ = dance(model_, poses_, home_, 4, kMove_s - backend_->settle_s());
    ASSERT_EQ(targets_.size(), 4u);
  }

  /// Dances the targets until an error; returns it ("" when none) and the move it stopped in.
  std::string dance_until_error(std::size_t& stopped_at) {
    try {
      for (stopped_at = 0; stopped_at < targets_.size(); ++stopped_at)
        backend_->execute(robot::make_move_command(model_, backend_->observe(), targets_[stopped_at],
                                                   kFirstBeat_s + double(stopped_at) * kMove_s, kMove_s));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  /// After a fault the backend refuses every command, the robot got no goal
  /// after the `goals_at_fault` it had, and none is left running.
  void expect_no_goal_after(std::size_t goals_at_fault) {
    EXPECT_THROW(backend_->execute(robot::make_move_command(model_, targets_[1], targets_[2], 30.0, kMove_s)), Error);
    EXPECT_THROW(backend_->go_to(home_), Error);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_EQ(robot_->goals().size(), goals_at_fault) << "a goal was sent after the fault";
    for (const robot::SimGoalRecord& g : robot_->goals()) EXPECT_NE(g.outcome, "ACTIVE") << "a goal was left running";
  }

  std::unique_ptr<robot::RosSimRobot> robot_;
  std::unique_ptr<robot::RosBackend> backend_;
  std::vector<robot::JointVector> targets_;
};

/// Words of `s`, split at spaces.
inline std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// The simulated robot in a child process (this executable, see the top):
/// its topics under `ns` (empty: the default names, relative to the node's
/// namespace), with ROS arguments `ros_args` ("__name:=x __ns:=/y").
class SimChild {
 public:
  explicit SimChild(const std::string& ns, const std::string& ros_args = "") {
    ::setenv("ROBODANCE_TEST_SIM_CHILD", ns.c_str(), 1);
    ::setenv("ROBODANCE_TEST_SIM_ARGS", ros_args.c_str(), 1);
    pid_ = spawn({"/proc/self/exe", "--gtest_filter=-*"});
    ::unsetenv("ROBODANCE_TEST_SIM_CHILD");
    ::unsetenv("ROBODANCE_TEST_SIM_ARGS");
  }
  ~SimChild() { stop(SIGTERM); }
  bool running() const { return pid_ > 0; }
  void stop(int sig) {
    stop_group(pid_, sig, 3.0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

/// In the child: serve Baxter at home under the namespace given, until SIGTERM.
inline bool run_sim_child_if_asked() {
  const char* ns = std::getenv("ROBODANCE_TEST_SIM_CHILD");
  if (!ns) return false;
  try {
    robot::RosSimRobotConfig cfg = *ns ? sim_config(ns) : robot::RosSimRobotConfig{};
    if (const char* args = std::getenv("ROBODANCE_TEST_SIM_ARGS")) cfg.ros_args = words(args);
    robot::run_sim_robot(cfg, std::cerr, pose(robot::baxter_poses(), "home").q);
  } catch (const std::exception& e) {
    std::cerr << "sim child: " << e.what() << "\n";
    std::_Exit(1);
  }
  std::_Exit(0);
}

inline const bool kSimChildRan = run_sim_child_if_asked();

}  // namespace robodance::test::ros
