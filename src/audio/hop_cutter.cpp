#include "robodance/audio/hop_cutter.hpp"

#include <stdexcept>

namespace robodance::audio {

HopCutter::HopCutter(std::size_t hop) : buf_(hop, 0.0f) {
  if (hop == 0) throw std::invalid_argument("HopCutter: a hop of 0 samples");
}

std::span<const float> HopCutter::take_zero_padded() {
  if (fill_ == 0) return {};
  std::fill(buf_.begin() + long(fill_), buf_.end(), 0.0f);
  fill_ = 0;
  return buf_;
}

}  // namespace robodance::audio
