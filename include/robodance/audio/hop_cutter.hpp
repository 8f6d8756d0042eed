/// \file hop_cutter.hpp
/// Cuts a stream of blocks of any length (a decoder's, a sound card's) into
/// the fixed hops an analysis takes, as aubio's source hands out hop_size
/// samples at a time. Every streaming tracker needs this, and each used to
/// carry its own copy of the loop.
///
/// \code
///   audio::HopCutter cut(441);
///   for (auto block = stream.next(); !block.empty(); block = stream.next())
///     cut.push(block, [&](std::span<const float> hop) { spectrogram.push(hop); });
///   // cut.pending(): the samples short of a hop at the end
/// \endcode
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace robodance::audio {

class HopCutter {
 public:
  /// Throws Error("hop cutter: ...") for a hop of 0 samples.
  explicit HopCutter(std::size_t hop);

  std::size_t hop() const { return buf_.size(); }

  /// Calls on_hop(std::span<const float>) with each hop completed by
  /// `samples`, in order, exactly hop() samples each, and keeps the rest for
  /// the next push. Hops lying whole in `samples` are passed in place, not
  /// copied (the span is valid during the call only). If on_hop throws, the
  /// samples after that hop are dropped, not kept.
  template <class OnHop>
  void push(std::span<const float> samples, OnHop&& on_hop) {
    const std::size_t hop = buf_.size();
    if (fill_ > 0) {
      const std::size_t n = std::min(hop - fill_, samples.size());
      std::copy_n(samples.data(), n, buf_.data() + fill_);
      fill_ += n;
      fed_ += std::int64_t(n);
      samples = samples.subspan(n);
      if (fill_ < hop) return;
      fill_ = 0;
      on_hop(std::span<const float>(buf_));
    }
    for (; samples.size() >= hop; samples = samples.subspan(hop)) {
      fed_ += std::int64_t(hop);
      on_hop(samples.first(hop));
    }
    std::copy_n(samples.data(), samples.size(), buf_.data());
    fill_ = samples.size();
    fed_ += std::int64_t(fill_);
  }

  /// The samples short of a hop, waiting for the next push.
  std::span<const float> pending() const { return {buf_.data(), fill_}; }
  /// Every sample pushed so far; during on_hop, those up to the end of its hop.
  std::int64_t samples_pushed() const { return fed_; }
  /// The pending samples padded with zeros to a whole hop, which is then no
  /// longer pending; empty when nothing is pending.
  std::span<const float> take_zero_padded();

 private:
  std::vector<float> buf_;
  std::size_t fill_ = 0;
  std::int64_t fed_ = 0;
};

}  // namespace robodance::audio
