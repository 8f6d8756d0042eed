// LiveSource::next(): every source's frames through the one conversion path,
// with lost audio put back as silence so stream time keeps wall time.
#include <cstdio>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"
#include "robodance/util/warning.hpp"

namespace robodance::audio {

void LiveConfig::validate() const {
  constexpr util::Checks check{"live input"};
  if (sample_rate < kMinSampleRate || sample_rate > kMaxSampleRate)
    check.fail("sample_rate", "8000..192000", sample_rate);
  if (block_frames < 16 || block_frames > 65536) check.fail("block_frames", "16..65536", block_frames);
  if (!(timeout_s > 0.0) || timeout_s > 3600.0) check.fail("timeout_s", "in (0, 3600]", timeout_s);
  if (!(buffer_s > 0.0) || buffer_s > 600.0) check.fail("buffer_s", "in (0, 600]", buffer_s);
}

RawEncoding parse_raw_encoding(const std::string& name) {
  if (name == "s16le") return RawEncoding::s16le;
  if (name == "f32le") return RawEncoding::f32le;
  throw Error("raw PCM", "unknown encoding '" + name + "' (s16le or f32le)");
}

const char* to_string(RawEncoding e) { return e == RawEncoding::s16le ? "s16le" : "f32le"; }

LiveSource::LiveSource(LiveFormat format, LiveConfig cfg) : format_(std::move(format)), cfg_(cfg) {
  cfg_.validate();
  if (format_.channels < 1 || format_.channels > 64)
    throw Error(format_.name, std::to_string(format_.channels) + " channels (1..64 supported)");
  converter_ = std::make_unique<MonoConverter>(format_.name, format_.sample_rate, format_.channels, cfg_.sample_rate,
                                               cfg_.block_frames);
  block_.resize(cfg_.block_frames * std::size_t(format_.channels));
}

LiveSource::~LiveSource() = default;

void LiveSource::warn(const std::string& message) const {
  if (on_warning_)
    on_warning_(message);
  else
    util::warn(message);
}

LiveStats LiveSource::stats() const {
  LiveStats s;
  s.frames_in = converter_->frames_in() - frames_lost_;
  s.frames_out = frames_out_;
  s.frames_lost = frames_lost_;
  s.overruns = overruns_reported_;
  add_stats(s);
  return s;
}

std::span<const float> LiveSource::next() {
  while (!ended_) {
    std::span<const float> out;
    if (silence_left_ > 0) {
      const auto n = std::size_t(std::min<std::int64_t>(silence_left_, std::int64_t(cfg_.block_frames)));
      silence_left_ -= std::int64_t(n);
      out = converter_->push_silence(n);
    } else if (block_frames_ > 0) {
      out = converter_->push({block_.data(), block_frames_ * std::size_t(format_.channels)});
      block_frames_ = 0;
    } else {
      std::int64_t lost = 0;
      const std::size_t n = read_source(block_, lost);
      LiveStats s;
      add_stats(s);
      if (s.overruns > overruns_reported_ || lost > 0) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "overrun: %.0f ms of audio lost (the program fell behind the input)",
                      1000.0 * double(lost) / format_.sample_rate);
        overruns_reported_ = s.overruns;
        if (lost > 0) warn(format_.name + ": " + msg);
      }
      if (s.device_overflows > device_overflows_reported_) {
        device_overflows_reported_ = s.device_overflows;
        warn(format_.name + ": the device reported an input overflow (the system dropped audio)");
      }
      if (lost > 0) {
        frames_lost_ += lost;
        silence_left_ = lost;
        block_frames_ = n;
        continue;
      }
      if (n == 0) {
        out = converter_->flush();
        if (out.empty()) ended_ = true;
      } else {
        out = converter_->push({block_.data(), n * std::size_t(format_.channels)});
      }
    }
    if (!out.empty()) {
      frames_out_ += std::int64_t(out.size());
      return out;
    }
  }
  return {};
}

}  // namespace robodance::audio
