// Timing of the ROS backend on loopback: how far after its planned beat the
// (simulated) robot starts each move, and how long a goal takes to be
// accepted (sendGoal to ACTIVE: a round trip through actionlib).
//
// It runs a private rosmaster on a free loopback port, the simulated Baxter
// in a child process (real TCP, as with the robot), and a dance through the
// pose set. Needs ROS 1 (built only with it).
//
//   robodance_bench_ros_latency [--moves 24] [--bpm 160]
//
// The bench glob builds every bench/*_bench.cpp; without ROS (no
// ROBODANCE_HAVE_ROS, see cmake/RosMessages.cmake) this one only says so.
#ifndef ROBODANCE_HAVE_ROS
#include <cstdio>
int main() {
  std::puts("ros_latency_bench: this build has no ROS 1 bridge (cmake/RosMessages.cmake found no ROS)");
  return 0;
}
#else
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "robodance/error.hpp"
#include "robodance/robot/collision.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_backend.hpp"
#include "robodance/robot_ros/ros_node.hpp"
#include "robodance/sim_robot/ros_sim_robot.hpp"

extern char** environ;

namespace {

using namespace robodance;
using namespace robodance::robot;

int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

bool port_open(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(uint16_t(port));
  const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}

void stop(pid_t pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  for (int i = 0; i < 150 && ::waitpid(pid, nullptr, WNOHANG) != pid; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t i = std::size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

void row(const char* what, const std::vector<double>& v_s) {
  std::printf("%-34s %6zu %9.2f %9.2f %9.2f %9.2f\n", what, v_s.size(), 1e3 * quantile(v_s, 0.5),
              1e3 * quantile(v_s, 0.99), 1e3 * *std::min_element(v_s.begin(), v_s.end()),
              1e3 * *std::max_element(v_s.begin(), v_s.end()));
}

}  // namespace

int main(int argc, char** argv) {
  int moves = 24;
  double bpm = 160.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--moves")) moves = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--bpm")) bpm = std::atof(argv[i + 1]);
  }
  const double move_s = 4 * 60.0 / bpm;

  // The environment of every ROS process here, before any of them starts.
  const int port = free_port();
  const std::string uri = "http://127.0.0.1:" + std::to_string(port);
  const auto log_dir = std::filesystem::temp_directory_path() / ("robodance_bench_ros_" + std::to_string(::getpid()));
  std::filesystem::create_directories(log_dir);
  ::setenv("ROS_MASTER_URI", uri.c_str(), 1);
  ::setenv("ROS_IP", "127.0.0.1", 1);
  ::setenv("ROS_HOME", log_dir.c_str(), 1);
  ::setenv("ROS_LOG_DIR", log_dir.c_str(), 1);

  const std::string port_s = std::to_string(port);
  char* master_argv[] = {const_cast<char*>("rosmaster"), const_cast<char*>("--core"), const_cast<char*>("-p"),
                         const_cast<char*>(port_s.c_str()), nullptr};
  pid_t master = -1;
  if (posix_spawnp(&master, "rosmaster", nullptr, nullptr, master_argv, environ) != 0) {
    std::cerr << "ros_latency_bench: cannot run rosmaster (install python3-rosmaster)\n";
    return 1;
  }
  for (int i = 0; i < 400 && !port_open(port); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));

  const Model model = baxter();
  const PoseSet poses = baxter_poses();
  const JointVector home = poses.poses[std::size_t(poses.index_of("home"))].q;

  // The robot in a child: forked before this process has any thread.
  const pid_t robot = ::fork();
  if (robot == 0) {
    try {
      run_sim_robot(RosSimRobotConfig{}, std::cerr, home);
    } catch (const std::exception& e) {
      std::cerr << "sim robot: " << e.what() << "\n";
      std::_Exit(1);
    }
    std::_Exit(0);
  }

  int status = 0;
  try {
    RosBackendConfig cfg;
    RosBackend backend(model, cfg);
    backend.go_to(home);
    const double window_s = move_s - backend.settle_s();
    JointVector cur = home;
    std::size_t next = 0;
    std::vector<JointVector> targets;
    while (int(targets.size()) < moves) {
      const JointVector& q = poses.poses[next++ % poses.poses.size()].q;
      if ((q - cur).cwiseAbs().maxCoeff() < 0.2 || !fits_in(model, cur, q, window_s) ||
          find_path_collision(model, cur, q))
        continue;
      targets.push_back(q);
      cur = q;
    }
    int reached = 0;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const MoveResult r =
          backend.execute(make_move_command(model, backend.observe(), targets[k], 0.5 + double(k) * move_s, move_s));
      reached += r.reached[0] && r.reached[1];
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));

    const RosStats stats = backend.stats();
    std::vector<double> lag, abs_lag, accept, slack;
    int succeeded = 0, goals = 0;
    for (std::size_t k = 1; k < stats.moves.size(); ++k) {  // [0] is go_to
      const RosMoveTiming& m = stats.moves[k];
      slack.push_back(m.stamp_s - m.sent_s);
      for (int a = 0; a < kArms; ++a) {
        lag.push_back(m.start_lag_s[std::size_t(a)]);
        abs_lag.push_back(std::abs(m.start_lag_s[std::size_t(a)]));
        accept.push_back(m.accept_latency_s[std::size_t(a)]);
        succeeded += m.outcome[std::size_t(a)] == "SUCCEEDED";
        ++goals;
      }
    }
    std::printf("ROS backend on loopback: %d moves of %.3f s (4 beats at %.0f BPM), simulated Baxter in a child "
                "process\n",
                moves, move_s, bpm);
    std::printf("%-34s %6s %9s %9s %9s %9s\n", "[ms]", "n", "median", "p99", "min", "max");
    row("move start - planned beat", lag);
    row("|move start - planned beat|", abs_lag);
    row("goal accepted (sendGoal->ACTIVE)", accept);
    row("goal sent ahead of its stamp", slack);
    std::printf("goals SUCCEEDED: %d/%d, moves reached: %d/%zu, late starts: %ld\n", succeeded, goals, reached,
                targets.size(), stats.late_starts);
  } catch (const Error& e) {
    std::cerr << "ros_latency_bench: " << e.what() << "\n";
    status = 1;
  }
  stop(robot);
  ros_bridge::shutdown_node();
  stop(master);
  std::error_code ec;
  std::filesystem::remove_all(log_dir, ec);
  return status;
}
#endif  // ROBODANCE_HAVE_ROS
