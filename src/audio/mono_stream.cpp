#include <algorithm>
#include <cmath>
#include <string>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::audio {

// The mixing, sample checks and resampling are MonoConverter's (live_input.hpp),
// fed one decoded block at a time.
struct MonoStream::Impl {
  StreamConfig cfg;
  Decoder decoder;
  std::size_t channels;
  std::vector<float> interleaved;  // one block as decoded (block_frames x channels)
  std::unique_ptr<MonoConverter> converter;
  std::size_t max_out;             // the most next() returns at once
  std::span<const float> pending;  // converter output not returned yet
  bool finished = false;

  Impl(const std::string& path, StreamConfig c) : cfg(c), decoder(path) {
    const Info& in = decoder.info();
    if (cfg.sample_rate < kMinSampleRate || cfg.sample_rate > kMaxSampleRate)
      throw Error(path, "analysis sample rate " + std::to_string(cfg.sample_rate) + " Hz is outside 8..192 kHz");
    if (cfg.block_frames < 1) util::field_error(path, "stream block_frames", ">= 1", cfg.block_frames);
    channels = static_cast<std::size_t>(in.channels);
    interleaved.resize(cfg.block_frames * channels);
    converter = std::make_unique<MonoConverter>(in.path, in.sample_rate, in.channels, cfg.sample_rate, cfg.block_frames);
    // The sinc converter never emits more than ceil(input * ratio) frames per
    // call plus a rounding frame; the flush is handed out in pieces this size.
    max_out = in.sample_rate == cfg.sample_rate
                  ? cfg.block_frames
                  : static_cast<std::size_t>(std::ceil(double(cfg.block_frames) * cfg.sample_rate / in.sample_rate)) + 16;
  }

  std::span<const float> next() {
    while (pending.empty() && !finished) {
      const std::size_t n = decoder.read(std::span<float>(interleaved));
      if (n == 0) {
        pending = converter->flush();
        finished = pending.empty();
        break;
      }
      // the sinc filter's start-up can take a whole block and give nothing
      pending = converter->push(std::span<const float>(interleaved.data(), n * channels));
      if (cfg.on_progress) {
        const Info& in = decoder.info();
        cfg.on_progress(double(converter->frames_in()) / in.sample_rate, in.duration_s());
      }
    }
    const auto out = pending.first(std::min(pending.size(), max_out));
    pending = pending.subspan(out.size());
    return out;
  }
};

MonoStream::MonoStream(const std::string& path, StreamConfig cfg) : impl_(std::make_unique<Impl>(path, cfg)) {}
MonoStream::~MonoStream() = default;

const Info& MonoStream::info() const { return impl_->decoder.info(); }
int MonoStream::sample_rate() const { return impl_->cfg.sample_rate; }
std::span<const float> MonoStream::next() { return impl_->next(); }

std::vector<float> load_mono(const std::string& path, int sample_rate) {
  MonoStream stream(path, StreamConfig{.sample_rate = sample_rate});
  std::vector<float> all;
  // The header's length is only an estimate for MP3; it saves most regrowth.
  all.reserve(static_cast<std::size_t>(stream.info().duration_s() * sample_rate) + 1024);
  for (auto block = stream.next(); !block.empty(); block = stream.next()) all.insert(all.end(), block.begin(), block.end());
  return all;
}

}  // namespace robodance::audio
