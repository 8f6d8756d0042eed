#include "robodance/beat/block_tracker.hpp"

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {

std::vector<Beats> track_blocks(audio::MonoStream& stream, std::span<BlockTracker* const> trackers) {
  for (const BlockTracker* t : trackers)
    if (t->sample_rate() != stream.sample_rate())
      throw Error(stream.info().path, "stream at " + std::to_string(stream.sample_rate()) + " Hz, a tracker needs " +
                                          std::to_string(t->sample_rate()) + " Hz");
  for (auto block = stream.next(); !block.empty(); block = stream.next())
    for (BlockTracker* t : trackers) t->push(block);
  std::vector<Beats> out;
  out.reserve(trackers.size());
  for (BlockTracker* t : trackers) out.push_back(t->finish());
  return out;
}

Beats track_blocks(audio::MonoStream& stream, BlockTracker& tracker) {
  BlockTracker* const one[] = {&tracker};
  return std::move(track_blocks(stream, one)[0]);
}

}  // namespace robodance::beat
