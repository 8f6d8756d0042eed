#include "robodance/beat/block_tracker.hpp"

#include <algorithm>
#include <stdexcept>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {

void BlockTracker::push_spectrum(std::span<const std::complex<float>>) {
  throw std::logic_error("block tracker: push_spectrum() on a tracker without spectrum()");
}

std::vector<Beats> track_blocks(audio::MonoStream& stream, std::span<BlockTracker* const> trackers) {
  for (const BlockTracker* t : trackers)
    if (t->sample_rate() != stream.sample_rate())
      throw Error(stream.info().path, "stream at " + std::to_string(stream.sample_rate()) + " Hz, a tracker needs " +
                                          std::to_string(t->sample_rate()) + " Hz");
  // A header's length is only believed up to an hour: a wrong one must not
  // reserve gigabytes.
  if (const Seconds d = stream.info().duration_s(); d > 0.0)
    for (BlockTracker* t : trackers) t->expect(std::min(d, 3600.0));
  const auto shared = trackers.size() > 1 ? trackers.front()->spectrum() : std::nullopt;
  const bool share = shared && std::all_of(trackers.begin(), trackers.end(), [&](const BlockTracker* t) {
                       const auto c = t->spectrum();
                       return c && c->sample_rate == shared->sample_rate && c->frame == shared->frame &&
                              c->hop == shared->hop;
                     });
  if (share) {
    Stft stft(*shared);
    const std::size_t hop = std::size_t(shared->hop);
    std::vector<float> pending;
    pending.reserve(hop);
    for (auto block = stream.next(); !block.empty(); block = stream.next()) {
      std::span<const float> rest = block;
      while (!rest.empty()) {
        const std::size_t n = std::min(hop - pending.size(), rest.size());
        pending.insert(pending.end(), rest.begin(), rest.begin() + long(n));
        rest = rest.subspan(n);
        if (pending.size() < hop) break;
        const auto frame = stft.push(pending);
        for (BlockTracker* t : trackers) t->push_spectrum(frame);
        pending.clear();
      }
    }
    for (BlockTracker* t : trackers) t->push(pending);  // short of a hop: counted, not framed
  } else {
    for (auto block = stream.next(); !block.empty(); block = stream.next())
      for (BlockTracker* t : trackers) t->push(block);
  }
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
