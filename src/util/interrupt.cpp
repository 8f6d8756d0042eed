// The interrupt flag of long file-writing jobs (interrupt.hpp).
#include "robodance/util/interrupt.hpp"

#include <atomic>
#include <csignal>

#include "robodance/error.hpp"

namespace robodance::util {
namespace {
// Lock-free, so a signal handler may store to it.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
void on_signal(int sig) { g_signal.store(sig); }
}  // namespace

InterruptScope::InterruptScope() {
  g_signal.store(0);
  old_int_ = std::signal(SIGINT, on_signal);
  old_term_ = std::signal(SIGTERM, on_signal);
}

InterruptScope::~InterruptScope() {
  std::signal(SIGINT, old_int_ == SIG_ERR ? SIG_DFL : old_int_);
  std::signal(SIGTERM, old_term_ == SIG_ERR ? SIG_DFL : old_term_);
}

bool interrupted() { return g_signal.load() != 0; }

void throw_if_interrupted(const std::string& what) {
  const int sig = g_signal.load();
  if (sig == 0) return;
  throw Error(what, std::string("interrupted (") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") +
                        "): nothing written, the old file is as it was");
}

}  // namespace robodance::util
