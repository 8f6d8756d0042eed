// track_multifeature on an audio stream: the samples flow through the onset
// detector block by block and are never kept.
#include "robodance/audio/decoder.hpp"
#include "robodance/beat/block_tracker.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {

Beats track_multifeature(audio::MonoStream& stream, const MultifeatureConfig& cfg) {
  if (stream.sample_rate() != cfg.sample_rate)
    throw Error(stream.info().path, "stream rate " + std::to_string(stream.sample_rate()) +
                                        " Hz differs from the tracker's " + std::to_string(cfg.sample_rate) + " Hz");
  return track_blocks(stream, *multifeature_block_tracker(cfg));
}

namespace {
class MultifeatureBlocks final : public BlockTracker {
 public:
  explicit MultifeatureBlocks(const MultifeatureConfig& cfg) : cfg_(cfg), onset_(cfg) {}
  int sample_rate() const override { return cfg_.sample_rate; }
  void push(std::span<const float> samples) override {
    onset_.push_samples(samples);
    samples_ += samples.size();
  }
  void expect(Seconds duration_s) override { onset_.reserve(std::size_t(duration_s * cfg_.frame_rate_hz()) + 16); }
  std::optional<StftConfig> spectrum() const override { return cfg_.stft(); }
  void push_spectrum(std::span<const std::complex<float>> frame) override {
    onset_.push_spectrum(frame);
    samples_ += std::size_t(cfg_.hop);
  }
  Beats finish() override { return track_multifeature(onset_.features(), double(samples_) / cfg_.sample_rate, cfg_); }

 private:
  MultifeatureConfig cfg_;
  MultifeatureOnset onset_;
  std::size_t samples_ = 0;
};
}  // namespace

std::unique_ptr<BlockTracker> multifeature_block_tracker(const MultifeatureConfig& cfg) {
  return std::make_unique<MultifeatureBlocks>(cfg);
}

}  // namespace robodance::beat
