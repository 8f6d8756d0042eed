// Playback on a PortAudio output device with a track clock (playback.hpp).
#include "robodance/audio/playback.hpp"

#include <portaudio.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <optional>
#include <thread>
#include <vector>

#include "portaudio_util.hpp"
#include "robodance/error.hpp"

namespace robodance::audio {
namespace {

constexpr const char* kWhat = "audio output";

using pa::Direction;
using pa::QuietStderr;

PaDeviceIndex find_device(const std::string& want) {
  return pa::find_device(Direction::output, want, kWhat, "no output device", ": no sound card to play the music on");
}

// The file's rate when the device takes it, else the device's own.
int stream_rate(PaDeviceIndex dev, int channels, int file_rate) {
  PaStreamParameters out{};
  out.device = dev;
  out.channelCount = channels;
  out.sampleFormat = paFloat32;
  out.suggestedLatency = Pa_GetDeviceInfo(dev)->defaultHighOutputLatency;
  QuietStderr quiet;
  if (Pa_IsFormatSupported(nullptr, &out, file_rate) == paFormatIsSupported) return file_rate;
  return int(Pa_GetDeviceInfo(dev)->defaultSampleRate);
}

}  // namespace

struct Player::Impl {
  PlaybackConfig cfg;
  std::optional<pa::Session> portaudio;  // Pa_Terminate after the stream is closed (~Impl)
  PaStream* stream = nullptr;
  std::string device;
  int channels = 1;
  int rate = 0;
  Seconds duration = 0.0;
  Seconds latency = 0.0;
  std::unique_ptr<MonoStream> source;

  // Single-producer (feeder) single-consumer (callback) ring of mono samples.
  std::vector<float> ring;
  std::atomic<std::uint64_t> written{0}, read{0};
  std::atomic<bool> feeder_done{false}, quit{false}, done{false}, started{false};
  std::thread feeder;

  // position = stream time + offset (playback.hpp, "The clock").
  std::atomic<double> offset_s{0.0};
  std::atomic<double> frozen_s{0.0};
  std::atomic<bool> frozen{false};
  std::atomic<std::int64_t> frames_played{0}, underruns{0};

  ~Impl() {
    quit = true;
    if (stream) {
      Pa_AbortStream(stream);
      Pa_CloseStream(stream);
    }
    if (feeder.joinable()) feeder.join();
  }

  void feed() {
    try {
      for (auto block = source->next(); !block.empty() && !quit; block = source->next()) {
        std::size_t k = 0;
        while (k < block.size() && !quit) {
          const std::uint64_t w = written.load(std::memory_order_relaxed);
          const std::size_t space = ring.size() - std::size_t(w - read.load(std::memory_order_acquire));
          if (space == 0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
          }
          const std::size_t n = std::min(space, block.size() - k);
          for (std::size_t i = 0; i < n; ++i) ring[std::size_t((w + i) % ring.size())] = block[k + i];
          written.store(w + n, std::memory_order_release);
          k += n;
        }
      }
    } catch (const std::exception&) {
      // A file that breaks mid-way (checked at open, so rare) ends the music there.
    }
    feeder_done = true;
  }

  int callback(float* out, unsigned long frames, const PaStreamCallbackTimeInfo* t) {
    const std::int64_t first = frames_played.load(std::memory_order_relaxed);
    // The time the first frame of this buffer is heard; some hosts report no DAC time.
    const double dac = t->outputBufferDacTime > 0.0 ? t->outputBufferDacTime : t->currentTime + latency;
    offset_s.store(double(first) / rate - dac, std::memory_order_relaxed);

    const bool last = feeder_done.load(std::memory_order_acquire);  // read before the ring: nothing comes after
    const std::uint64_t r = read.load(std::memory_order_relaxed);
    const std::size_t avail = std::size_t(written.load(std::memory_order_acquire) - r);
    const std::size_t take = std::min<std::size_t>(avail, frames);
    for (std::size_t i = 0; i < take; ++i) {
      const float x = ring[std::size_t((r + i) % ring.size())];
      for (int c = 0; c < channels; ++c) *out++ = x;
    }
    std::fill(out, out + (frames - take) * std::size_t(channels), 0.0f);
    read.store(r + take, std::memory_order_release);
    frames_played.store(first + std::int64_t(take), std::memory_order_relaxed);
    if (take < frames && !last) underruns.fetch_add(1, std::memory_order_relaxed);
    return (last && take == avail) ? paComplete : paContinue;
  }

  static int on_audio(const void*, void* out, unsigned long frames, const PaStreamCallbackTimeInfo* t,
                      PaStreamCallbackFlags, void* self) {
    return static_cast<Impl*>(self)->callback(static_cast<float*>(out), frames, t);
  }
  static void on_finished(void* self) { static_cast<Impl*>(self)->done = true; }
};

Player::Player(const std::string& path, const PlaybackConfig& cfg) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = cfg;
  if (!(cfg.ring_s > 0.0) || cfg.frames_per_callback == 0 || !(cfg.latency_s >= 0.0))
    throw Error(kWhat, "invalid configuration (needs ring_s > 0, frames_per_callback >= 1, latency_s >= 0)");
  {
    const Decoder probe(path);  // the file's errors before the device's
    m.duration = probe.info().duration_s();
  }
  m.portaudio.emplace(kWhat);
  const PaDeviceIndex dev = find_device(cfg.device);
  const PaDeviceInfo* info = Pa_GetDeviceInfo(dev);
  m.device = info->name;
  m.channels = std::min(info->maxOutputChannels, 2);

  StreamConfig sc;
  {
    const Decoder probe(path);
    sc.sample_rate = stream_rate(dev, m.channels, probe.info().sample_rate);
  }
  sc.block_frames = 4096;
  m.source = std::make_unique<MonoStream>(path, sc);
  m.rate = m.source->sample_rate();
  m.ring.assign(std::max<std::size_t>(std::size_t(cfg.ring_s * m.rate), 4 * cfg.frames_per_callback), 0.0f);

  PaStreamParameters out{};
  out.device = dev;
  out.channelCount = m.channels;
  out.sampleFormat = paFloat32;
  out.suggestedLatency = cfg.latency_s > 0.0 ? cfg.latency_s : info->defaultHighOutputLatency;
  PaError e;
  {
    QuietStderr quiet;
    e = Pa_OpenStream(&m.stream, nullptr, &out, m.rate, cfg.frames_per_callback, paNoFlag, &Impl::on_audio, &m);
  }
  if (e != paNoError) {
    m.stream = nullptr;
    throw Error(kWhat, "cannot open '" + m.device + "' at " + std::to_string(m.rate) + " Hz (" + Pa_GetErrorText(e) +
                           ")");
  }
  Pa_SetStreamFinishedCallback(m.stream, &Impl::on_finished);
  if (const PaStreamInfo* si = Pa_GetStreamInfo(m.stream)) m.latency = si->outputLatency;
}

Player::~Player() = default;

void Player::start() {
  Impl& m = *impl_;
  if (m.started.exchange(true)) throw Error(kWhat, "start() called twice");
  m.feeder = std::thread([&m] { m.feed(); });
  // Prime the ring so the first callbacks find music, not an underrun.
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (!m.feeder_done && m.written.load() < std::min<std::uint64_t>(m.ring.size(), 4 * m.cfg.frames_per_callback) &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  m.offset_s = -(Pa_GetStreamTime(m.stream) + m.latency);  // until the first callback says better
  if (const PaError e = Pa_StartStream(m.stream); e != paNoError)
    throw Error(kWhat, "cannot start playing on '" + m.device + "' (" + Pa_GetErrorText(e) + ")");
}

void Player::stop() {
  Impl& m = *impl_;
  if (!m.started || m.frozen) return;
  m.frozen_s = position_s();
  m.frozen = true;
  m.quit = true;
  Pa_AbortStream(m.stream);
  m.done = true;
}

Seconds Player::position_s() const {
  const Impl& m = *impl_;
  if (!m.started) return 0.0;
  if (m.frozen) return m.frozen_s;
  return Pa_GetStreamTime(m.stream) + m.offset_s.load(std::memory_order_relaxed);
}

bool Player::finished() const { return impl_->done; }
Seconds Player::duration_s() const { return impl_->duration; }
int Player::sample_rate() const { return impl_->rate; }
Seconds Player::output_latency_s() const { return impl_->latency; }
const std::string& Player::device_name() const { return impl_->device; }

PlaybackStats Player::stats() const { return {impl_->frames_played.load(), impl_->underruns.load()}; }

}  // namespace robodance::audio
