/// \file jack_device.hpp
/// A real capture device for the live-input tests, on a machine without a
/// sound card: a private JACK server (jackd, Debian's jackd2, with its dummy
/// driver: a sound card in software, clocked at real time) that PortAudio's
/// JACK host API lists as the input device "system", and jack_metro (same
/// package) playing a click at a known tempo into it. kill() ends the server
/// with SIGKILL -- the device truly disappears under a running stream, as an
/// unplugged USB card does (PortAudio's stream stops being active).
///
/// Why JACK and not an ALSA PCM: an ALSA `file` plugin reading a FIFO (given
/// through ALSA_CONFIG_PATH or ~/.asoundrc) does capture for real, but its
/// timing comes from its slave (`null`), and when the FIFO's writer closes it
/// goes on delivering silence as fast as it can: ALSA plugins never report a
/// lost file, so such a device can stall but never disappear. snd-aloop needs
/// a kernel module a container does not have.
///
/// The server has a name of its own (JACK_DEFAULT_SERVER, set in this process
/// and so inherited by the commands it runs and by PortAudio), so tests run
/// in parallel and neither see nor disturb another JACK server.
#pragma once
#include <memory>
#include <optional>
#include <string>

#include "support/child_process.hpp"
#include "support/test_support.hpp"

namespace robodance::test {

class JackDevice {
 public:
  /// Why the device cannot be had here (jackd2's tools are not installed),
  /// for GTEST_SKIP(); nullopt when they are.
  static std::optional<std::string> unavailable();

  /// Starts the server (44.1 kHz, 512-frame periods, 2 capture channels) and,
  /// when bpm > 0, the metronome (jack_metro rounds its period to whole
  /// frames: 60 * 44100 / bpm). Throws std::runtime_error when it cannot.
  explicit JackDevice(double bpm = 0.0);
  ~JackDevice();
  JackDevice(const JackDevice&) = delete;
  JackDevice& operator=(const JackDevice&) = delete;

  /// Connects the metronome to every input port of the JACK client `client`
  /// ("PortAudio", the name PortAudio's clients get) once they exist, waiting
  /// up to timeout_s. Returns false when they did not appear.
  bool connect_metronome(const std::string& client = "PortAudio", double timeout_s = 30.0);
  /// SIGKILL to the server: the device disappears.
  /// Returns once the server has ended; idempotent.
  void kill();
  /// The device's name as PortAudio lists it.
  static constexpr const char* kDevice = "system";

 private:
  std::unique_ptr<ChildProcess> start_server();

  TempDir dir_;
  std::string server_, metro_port_, log_;
  std::unique_ptr<ChildProcess> jackd_, metro_;
};

}  // namespace robodance::test
