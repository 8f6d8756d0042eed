// PortAudio set-up shared by capture (live_device.cpp) and playback
// (playback.cpp): a quiet Pa_Initialize, the device lists and the lookup of a
// device by index or name. Internal to the audio library.
#pragma once
#include <portaudio.h>

#include <string>
#include <vector>

#include "quiet_stderr.hpp"

namespace robodance::audio::pa {

/// ALSA prints its probing of absent cards to stderr while PortAudio starts;
/// the user gets our one-line error instead.
using detail::QuietStderr;

/// Pa_Initialize / Pa_Terminate (PortAudio counts them). Throws
/// Error("WHAT: cannot start PortAudio (...)").
class Session {
 public:
  explicit Session(const char* what);
  ~Session();
  /// Pa_Terminate() closes the open streams first, which hangs on a stream
  /// whose JACK server died (see ~DeviceSource); PortAudio is then left
  /// initialised for the rest of the process.
  void abandon() { abandoned_ = true; }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

 private:
  bool abandoned_ = false;
};

enum class Direction { input, output };

/// The devices with channels in that direction.
std::vector<PaDeviceIndex> devices(Direction dir);
/// "3: NAME (2 channels, 48000 Hz)", the channels in that direction.
std::string describe(PaDeviceIndex i, Direction dir);
/// Those descriptions joined with "; ", or "none".
std::string available(Direction dir);

/// `want` empty: the default device; else an index, the exact name, or a
/// case-insensitive part of a name. Throws Error(what, "<none> (PortAudio sees
/// N devices, none with input channels)<hint>") when there is no device, and
/// Error(what, "no input device matches 'X' (have: ...)") when none matches.
PaDeviceIndex find_device(Direction dir, const std::string& want, const char* what, const std::string& none,
                          const std::string& hint);

}  // namespace robodance::audio::pa
