// Ctrl-C as a request to stop safely (ros_node.hpp).
#include <atomic>
#include <csignal>
#include <mutex>

#include "robodance/robot_ros/ros_node.hpp"

namespace robodance::robot::ros_bridge {
namespace {

// Atomic, not volatile sig_atomic_t: the handler runs on whichever thread the
// signal reaches, and the backend's monitor thread reads the flag (a data
// race under ThreadSanitizer, robot_ros.RosFaults.CtrlCStopsTheDance).
// Lock-free, so the handler may touch it.
std::atomic<int> g_requested{0};
static_assert(std::atomic<int>::is_always_lock_free);
std::mutex g_mutex;
int g_users = 0;
struct sigaction g_previous {};

extern "C" void on_sigint(int) {
  if (g_requested.load()) {
    // Second Ctrl-C: the safe stop did not end the program, so the default does.
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
    return;
  }
  g_requested.store(1);
}

}  // namespace

void install_sigint_handler() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_users++ > 0) return;
  struct sigaction sa {};
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_previous);
}

void release_sigint_handler() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_users == 0 || --g_users > 0) return;
  sigaction(SIGINT, &g_previous, nullptr);
}

bool sigint_requested() { return g_requested.load() != 0; }

void clear_sigint() { g_requested.store(0); }

}  // namespace robodance::robot::ros_bridge
