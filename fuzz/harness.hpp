// The fuzz harnesses: one per input robodance reads from a user, each a plain
// function shared by its libFuzzer target (fuzz_main.cpp, the fuzz preset) and
// the replay test (tests/fuzz/replay_test.cpp, every build), which runs the
// seeds and the kept regressions through the same code.
//
// A harness returns true when the parser accepted the input and false when it
// refused it with robodance::Error (the clear-error outcome); anything else --
// another exception, a crash, a sanitizer report, a leak -- is a finding.
#pragma once
#include <cstdint>
#include <span>
#include <string_view>

#include "robodance/error.hpp"

namespace robodance::fuzz {

using Bytes = std::span<const std::uint8_t>;
using Harness = bool (*)(Bytes);

bool audio_decoder(Bytes data);   // audio::MonoStream on a file in memory (every libsndfile format)
bool live_pipe(Bytes data);       // audio::open_pipe: byte 0 picks WAV or raw PCM, the rest is the stream
bool poses(Bytes data);           // robot::read_poses against Baxter
bool qtable_json(Bytes data);     // learn::parse_json, then check_matches against Baxter's poses
bool qtable_csv(Bytes data);      // learn::parse_csv, the same
bool choreography(Bytes data);    // dance::parse_choreography
bool live_log(Bytes data);        // dance::parse_live_log
bool urdf(Bytes data);            // robot::parse_urdf (the toy robot's link names)
bool beat_network(Bytes data);    // beat::BeatNetwork::load_bytes, as given and with its checksum made right

struct Entry {
  std::string_view name;  // also the folder of its seeds (fuzz/corpus/NAME) and regressions (fuzz/regressions/NAME)
  Harness run;
};
std::span<const Entry> harnesses();

// Runs f; true when it returns, false when it throws robodance::Error. Every
// other exception passes through (a finding).
template <class F>
bool accepts(F&& f) {
  try {
    f();
    return true;
  } catch (const Error&) {
    return false;
  }
}

// Silences util::warn (a fuzzer would print millions of lines); once per process.
void quiet_warnings();

}  // namespace robodance::fuzz
