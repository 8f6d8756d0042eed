// A PortAudio capture device feeding a PushSource from its callback.
#include <fcntl.h>
#include <portaudio.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"

namespace robodance::audio {
namespace {

constexpr const char* kWhat = "audio input";

// ALSA prints its probing of absent cards to stderr while PortAudio starts;
// the user gets our one-line error instead.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

// Pa_Initialize / Pa_Terminate (PortAudio counts them).
class PortAudioSession {
 public:
  PortAudioSession() {
    QuietStderr quiet;
    if (const PaError e = Pa_Initialize(); e != paNoError)
      throw Error(kWhat, std::string("cannot start PortAudio (") + Pa_GetErrorText(e) + ")");
  }
  ~PortAudioSession() {
    if (!abandoned_) Pa_Terminate();
  }
  /// Pa_Terminate() closes the open streams first, which hangs on a stream
  /// whose JACK server died (see ~DeviceSource); PortAudio is then left
  /// initialised for the rest of the process.
  void abandon() { abandoned_ = true; }
  PortAudioSession(const PortAudioSession&) = delete;
  PortAudioSession& operator=(const PortAudioSession&) = delete;

 private:
  bool abandoned_ = false;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

std::string describe(PaDeviceIndex i) {
  const PaDeviceInfo* d = Pa_GetDeviceInfo(i);
  char buf[320];
  std::snprintf(buf, sizeof buf, "%d: %s (%d channels, %.0f Hz)", int(i), d->name, d->maxInputChannels,
                d->defaultSampleRate);
  return buf;
}

std::vector<PaDeviceIndex> input_devices() {
  std::vector<PaDeviceIndex> out;
  const PaDeviceIndex n = Pa_GetDeviceCount();
  for (PaDeviceIndex i = 0; i < n; ++i)
    if (const PaDeviceInfo* d = Pa_GetDeviceInfo(i); d && d->maxInputChannels > 0) out.push_back(i);
  return out;
}

std::string available() {
  std::string s;
  for (PaDeviceIndex i : input_devices()) s += (s.empty() ? "" : "; ") + describe(i);
  return s.empty() ? std::string("none") : s;
}

PaDeviceIndex find_device(const std::string& want) {
  const auto inputs = input_devices();
  if (want.empty()) {
    const PaDeviceIndex d = Pa_GetDefaultInputDevice();
    if (d == paNoDevice || inputs.empty())
      throw Error(kWhat, "no capture device (PortAudio sees " + std::to_string(std::max(0, int(Pa_GetDeviceCount()))) +
                             " devices, none with input channels); pipe audio in with --input - or play a file with "
                             "--input FILE");
    return d;
  }
  if (!want.empty() && std::all_of(want.begin(), want.end(), [](unsigned char c) { return std::isdigit(c); })) {
    const int i = std::stoi(want);
    if (std::find(inputs.begin(), inputs.end(), PaDeviceIndex(i)) != inputs.end()) return PaDeviceIndex(i);
  }
  for (PaDeviceIndex i : inputs)
    if (Pa_GetDeviceInfo(i)->name == want) return i;
  for (PaDeviceIndex i : inputs)
    if (lower(Pa_GetDeviceInfo(i)->name).find(lower(want)) != std::string::npos) return i;
  throw Error(kWhat, "no input device matches '" + want + "' (have: " + available() + ")");
}

class DeviceSource final : public PushSource {
 public:
  DeviceSource(std::unique_ptr<PortAudioSession> pa, PaDeviceIndex dev, int rate, int channels, const LiveConfig& cfg)
      : PushSource({std::string("device '") + Pa_GetDeviceInfo(dev)->name + "'", "device", rate, channels, "float"}, cfg),
        pa_(std::move(pa)) {
    PaStreamParameters in{};
    in.device = dev;
    in.channelCount = channels;
    in.sampleFormat = paFloat32;
    in.suggestedLatency = Pa_GetDeviceInfo(dev)->defaultLowInputLatency;
    if (const PaError e = Pa_OpenStream(&stream_, &in, nullptr, rate, unsigned(cfg_.block_frames), paNoFlag,
                                        &DeviceSource::callback, this);
        e != paNoError)
      throw Error(format_.name, std::string("cannot open the device (") + Pa_GetErrorText(e) + ")");
    Pa_SetStreamFinishedCallback(stream_, &DeviceSource::finished);
    if (const PaError e = Pa_StartStream(stream_); e != paNoError) {
      Pa_CloseStream(stream_);
      throw Error(format_.name, std::string("cannot start capturing (") + Pa_GetErrorText(e) + ")");
    }
  }
  ~DeviceSource() override {
    cancel();
    if (host_gone()) {
      // PortAudio's JACK host (v19.6) stops a stream by waiting, up to 10
      // minutes, for the server's process thread to acknowledge; a dead
      // server never does, and Pa_CloseStream / Pa_Terminate stop open
      // streams first. The stream (and PortAudio) are left as they are: the
      // callback cannot run again, and this only happens on the way out
      // after the device was lost.
      pa_->abandon();
      return;
    }
    Pa_AbortStream(stream_);
    Pa_CloseStream(stream_);
  }

 protected:
  bool producer_gone() const override { return stopped_.load() || Pa_IsStreamActive(stream_) != 1; }
  std::string stalled_reason() const override {
    if (producer_gone())
      return "the device stopped delivering audio (disconnected?)";
    char msg[120];
    std::snprintf(msg, sizeof msg, "input stopped: the device delivered no audio for %.1f s (disconnected?)",
                  cfg_.timeout_s);
    return msg;
  }

 private:
  static int callback(const void* input, void*, unsigned long frames, const PaStreamCallbackTimeInfo*,
                      PaStreamCallbackFlags flags, void* self) {
    auto* s = static_cast<DeviceSource*>(self);
    if (flags & paInputOverflow) s->count_device_overflow();
    if (input) s->push({static_cast<const float*>(input), frames * std::size_t(s->format_.channels)});
    return paContinue;
  }
  static void finished(void* self) { static_cast<DeviceSource*>(self)->stopped_.store(true); }
  // Inactive yet neither stopped nor finished: the host ended the stream
  // behind PortAudio's back (a JACK server that quit or was killed marks its
  // streams inactive and nothing else). A host that ends a stream itself
  // calls the finished callback, and stopping that stream is safe.
  bool host_gone() const {
    return !stopped_.load() && Pa_IsStreamActive(stream_) == 0 && Pa_IsStreamStopped(stream_) == 0;
  }

  std::unique_ptr<PortAudioSession> pa_;
  PaStream* stream_ = nullptr;
  std::atomic<bool> stopped_{false};
};

}  // namespace

std::unique_ptr<LiveSource> open_device(const std::string& device, const LiveConfig& cfg) {
  cfg.validate();
  auto pa = std::make_unique<PortAudioSession>();
  const PaDeviceIndex dev = find_device(device);
  const PaDeviceInfo* info = Pa_GetDeviceInfo(dev);
  const int channels = std::min(2, info->maxInputChannels);  // mixed to mono anyway
  PaStreamParameters in{};
  in.device = dev;
  in.channelCount = channels;
  in.sampleFormat = paFloat32;
  in.suggestedLatency = info->defaultLowInputLatency;
  // The analysis rate when the device has it (no resampling), else its own.
  int rate = cfg.sample_rate;
  if (Pa_IsFormatSupported(&in, nullptr, rate) != paFormatIsSupported) rate = int(info->defaultSampleRate);
  return std::make_unique<DeviceSource>(std::move(pa), dev, rate, channels, cfg);
}

std::vector<std::string> list_input_devices() {
  PortAudioSession pa;
  std::vector<std::string> out;
  for (PaDeviceIndex i : input_devices()) out.push_back(describe(i));
  return out;
}

}  // namespace robodance::audio
