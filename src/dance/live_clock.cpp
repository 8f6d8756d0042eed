// StreamClock: the live stream's time for a robot that runs in real time.
#include <algorithm>

#include "robodance/dance/live.hpp"

namespace robodance::dance {

void StreamClock::pushed(Seconds stream_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  stream_s_ = stream_s;
  at_ = std::chrono::steady_clock::now();
}

void StreamClock::ended() {
  std::lock_guard<std::mutex> lock(mutex_);
  ended_ = true;
}

Seconds StreamClock::now_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - at_).count();
  return stream_s_ + (ended_ ? since : std::min(since, max_ahead_s_));
}

}  // namespace robodance::dance
