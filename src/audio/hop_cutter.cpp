#include "robodance/audio/hop_cutter.hpp"

#include "robodance/error.hpp"

namespace robodance::audio {

HopCutter::HopCutter(std::size_t hop) : buf_(hop, 0.0f) {
  if (hop == 0) throw Error("hop cutter", "a hop must be at least 1 sample, got 0");
}

std::span<const float> HopCutter::take_zero_padded() {
  if (fill_ == 0) return {};
  std::fill(buf_.begin() + long(fill_), buf_.end(), 0.0f);
  fill_ = 0;
  return buf_;
}

}  // namespace robodance::audio
