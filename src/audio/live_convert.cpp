// MonoConverter: the mixing and resampling for blocks that arrive one at a
// time from a live source, and for MonoStream's decoded blocks from a file.
#include <samplerate.h>

#include <algorithm>
#include <cmath>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::audio {
namespace {
SRC_STATE* state(void* p) { return static_cast<SRC_STATE*>(p); }
}  // namespace

MonoConverter::MonoConverter(std::string name, int in_rate, int channels, int out_rate, std::size_t max_frames)
    : name_(std::move(name)), in_rate_(in_rate), channels_(channels), max_frames_(max_frames) {
  if (in_rate < kMinSampleRate || in_rate > kMaxSampleRate)
    throw Error(name_, "sample rate " + std::to_string(in_rate) + " Hz is outside 8..192 kHz");
  if (out_rate < kMinSampleRate || out_rate > kMaxSampleRate)
    throw Error(name_, "analysis sample rate " + std::to_string(out_rate) + " Hz is outside 8..192 kHz");
  if (channels < 1) throw Error(name_, "no channels");
  if (max_frames < 1) util::field_error(name_, "block size", ">= 1 frame", max_frames);
  mono_.resize(max_frames);
  if (in_rate == out_rate) return;
  ratio_ = double(out_rate) / in_rate;
  // One call emits at most ceil(input * ratio) frames plus rounding; the
  // flush at the end emits the filter's delay (a few hundred frames), taken
  // in several calls when it does not fit.
  out_.resize(static_cast<std::size_t>(std::ceil(double(max_frames) * ratio_)) + 64);
  int err = 0;
  src_ = src_new(SRC_SINC_MEDIUM_QUALITY, 1, &err);
  if (!src_) throw Error(name_, std::string("cannot start the resampler (") + src_strerror(err) + ")");
}

MonoConverter::~MonoConverter() {
  if (src_) src_delete(state(src_));
}

std::span<const float> MonoConverter::push(std::span<const float> interleaved) {
  const std::size_t ch = std::size_t(channels_);
  if (interleaved.size() % ch != 0) throw Error(name_, "a block ends inside a frame");
  const std::size_t n = interleaved.size() / ch;
  if (n > max_frames_) throw Error(name_, "a block of " + std::to_string(n) + " frames exceeds the converter's size");
  const float scale = 1.0f / static_cast<float>(ch);
  for (std::size_t f = 0; f < n; ++f) {
    const float* frame = interleaved.data() + f * ch;
    float sum = 0.0f;
    for (std::size_t c = 0; c < ch; ++c) {
      if (!std::isfinite(frame[c])) {
        throw Error(name_, "NaN or infinite samples at " +
                               util::fixed(double(frames_in_ + std::int64_t(f)) / in_rate_) + " s");
      }
      if (std::abs(frame[c]) > kMaxSampleMagnitude) out_of_range(interleaved, f);
      sum += frame[c];
    }
    mono_[f] = sum * scale;
  }
  frames_in_ += std::int64_t(n);
  return resample(n, false);
}

void MonoConverter::out_of_range(std::span<const float> interleaved, std::size_t frame) const {
  float peak = 0.0f;
  for (const float x : interleaved.subspan(frame * std::size_t(channels_)))
    if (std::isfinite(x)) peak = std::max(peak, std::abs(x));
  throw Error(name_, "sample values out of range at " + util::fixed(double(frames_in_ + std::int64_t(frame)) / in_rate_) +
                         " s (up to " + util::significant(peak) + "; audio is within +-1)");
}

std::span<const float> MonoConverter::push_silence(std::size_t frames) {
  if (frames > max_frames_) throw Error(name_, "a block of silence exceeds the converter's size");
  std::fill(mono_.begin(), mono_.begin() + std::ptrdiff_t(frames), 0.0f);
  frames_in_ += std::int64_t(frames);
  return resample(frames, false);
}

std::span<const float> MonoConverter::flush() {
  if (!src_ || flushed_) return {};
  auto out = resample(0, true);
  if (out.empty()) flushed_ = true;
  return out;
}

std::span<const float> MonoConverter::resample(std::size_t frames, bool end) {
  if (!src_) return {mono_.data(), frames};
  std::size_t used = 0, produced = 0;
  // The sinc converter takes all the input when the output has room; the loop
  // only guards against a call that takes part of it.
  do {
    SRC_DATA d{};
    d.data_in = mono_.data() + used;
    d.input_frames = static_cast<long>(frames - used);
    d.data_out = out_.data() + produced;
    d.output_frames = static_cast<long>(out_.size() - produced);
    d.src_ratio = ratio_;
    d.end_of_input = end ? 1 : 0;
    if (const int err = src_process(state(src_), &d); err != 0)
      throw Error(name_, std::string("resampler failed (") + src_strerror(err) + ")");
    used += static_cast<std::size_t>(d.input_frames_used);
    produced += static_cast<std::size_t>(d.output_frames_gen);
    if (d.input_frames_used == 0 && d.output_frames_gen == 0) break;
  } while (used < frames && produced < out_.size());
  return {out_.data(), produced};
}

}  // namespace robodance::audio
