// track_multifeature on an audio stream: the samples flow through the onset
// detector block by block and are never kept.
#include "robodance/audio/decoder.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {

Beats track_multifeature(audio::MonoStream& stream, const MultifeatureConfig& cfg) {
  if (stream.sample_rate() != cfg.sample_rate)
    throw Error(stream.info().path, "stream rate " + std::to_string(stream.sample_rate()) +
                                        " Hz differs from the tracker's " + std::to_string(cfg.sample_rate) + " Hz");
  MultifeatureOnset onset(cfg);
  onset.reserve(std::size_t(stream.info().duration_s() * cfg.frame_rate_hz()) + 16);
  std::size_t samples = 0;
  for (auto block = stream.next(); !block.empty(); block = stream.next()) {
    onset.push_samples(block);
    samples += block.size();
  }
  return track_multifeature(onset.features(), double(samples) / cfg.sample_rate, cfg);
}

}  // namespace robodance::beat
