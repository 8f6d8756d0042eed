// A PortAudio capture device feeding a PushSource from its callback.
#include <portaudio.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <thread>

#include "portaudio_util.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"

namespace robodance::audio {
namespace {

constexpr const char* kWhat = "audio input";

using pa::Direction;

PaDeviceIndex find_device(const std::string& want) {
  return pa::find_device(Direction::input, want, kWhat, "no capture device",
                         "; pipe audio in with --input - or play a file with --input FILE");
}

class DeviceSource final : public PushSource {
 public:
  DeviceSource(std::unique_ptr<pa::Session> pa, PaDeviceIndex dev, int rate, int channels, const LiveConfig& cfg)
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
      // after the device was lost. Only a callback already running may
      // still be under way (the host marks the stream inactive from another
      // thread than the one that calls back): it is waited for before the
      // ring it pushes into goes.
      closing_.store(true);
      while (in_callback_.load() != 0) std::this_thread::yield();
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
    // Counted in before closing_ is read (both sequentially consistent): the
    // destructor either sees this callback running and waits, or it has set
    // closing_ first and this one touches nothing.
    s->in_callback_.fetch_add(1);
    if (!s->closing_.load()) {
      if (flags & paInputOverflow) s->count_device_overflow();
      if (input) s->push({static_cast<const float*>(input), frames * std::size_t(s->format_.channels)});
    }
    s->in_callback_.fetch_sub(1);  // the last touch of *s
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

  std::unique_ptr<pa::Session> pa_;
  PaStream* stream_ = nullptr;
  std::atomic<bool> stopped_{false};
  std::atomic<bool> closing_{false};  ///< the destructor abandons the stream: callbacks push nothing more
  std::atomic<int> in_callback_{0};   ///< callbacks running now (0 or 1)
};

}  // namespace

std::unique_ptr<LiveSource> open_device(const std::string& device, const LiveConfig& cfg) {
  cfg.validate();
  auto pa = std::make_unique<pa::Session>(kWhat);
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
  pa::Session pa(kWhat);
  std::vector<std::string> out;
  for (PaDeviceIndex i : pa::devices(Direction::input)) out.push_back(pa::describe(i, Direction::input));
  return out;
}

}  // namespace robodance::audio
