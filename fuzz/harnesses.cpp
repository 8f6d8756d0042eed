#include <array>
#include <mutex>

#include "harness.hpp"
#include "robodance/util/warning.hpp"

namespace robodance::fuzz {

std::span<const Entry> harnesses() {
  static constexpr std::array<Entry, 9> kAll = {{
      {"audio_decoder", audio_decoder},
      {"live_pipe", live_pipe},
      {"poses", poses},
      {"qtable_json", qtable_json},
      {"qtable_csv", qtable_csv},
      {"choreography", choreography},
      {"live_log", live_log},
      {"urdf", urdf},
      {"beat_network", beat_network},
  }};
  return kAll;
}

void quiet_warnings() {
  static std::once_flag once;
  std::call_once(once, [] { util::set_warning_sink([](std::string_view) {}); });
}

}  // namespace robodance::fuzz
