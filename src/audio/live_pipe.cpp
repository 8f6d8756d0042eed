// A pipe read as it arrives: a WAV stream whose header is parsed here (a pipe
// cannot be seeked, and streaming writers leave the data size unknown), or
// raw PCM. Every read waits at most the timeout, so a stalled writer ends the
// stream with a message instead of hanging the program.
#include <poll.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::audio {
namespace {

enum class Sample { u8, s16, s24, s32, f32, f64 };

int sample_bytes(Sample s) {
  switch (s) {
    case Sample::u8: return 1;
    case Sample::s16: return 2;
    case Sample::s24: return 3;
    case Sample::s32: return 4;
    case Sample::f32: return 4;
    case Sample::f64: return 8;
  }
  return 1;
}

const char* encoding_name(Sample s, bool raw) {
  switch (s) {
    case Sample::u8: return "pcm_u8";
    case Sample::s16: return raw ? "s16le" : "pcm16";
    case Sample::s24: return "pcm24";
    case Sample::s32: return "pcm32";
    case Sample::f32: return raw ? "f32le" : "float";
    case Sample::f64: return "double";
  }
  return "other";
}

std::uint32_t le32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}
std::uint16_t le16(const unsigned char* p) { return std::uint16_t(p[0] | p[1] << 8); }
std::uint64_t le64(const unsigned char* p) { return std::uint64_t(le32(p)) | std::uint64_t(le32(p + 4)) << 32; }

float to_float(const unsigned char* p, Sample s) {
  switch (s) {
    case Sample::u8: return (float(p[0]) - 128.0f) / 128.0f;
    case Sample::s16: return float(std::int16_t(le16(p))) / 32768.0f;
    case Sample::s24: {
      const std::int32_t v = std::int32_t(std::uint32_t(p[0]) << 8 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 24);
      return float(v >> 8) / 8388608.0f;
    }
    case Sample::s32: return float(double(std::int32_t(le32(p))) / 2147483648.0);
    case Sample::f32: return std::bit_cast<float>(le32(p));
    case Sample::f64: return float(std::bit_cast<double>(le64(p)));
  }
  return 0.0f;
}

// What a printable start of a stream looks like in a message: 'RIFX', 'ID3\x04'.
std::string shown(const unsigned char* p, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    if (p[i] >= 0x20 && p[i] < 0x7f) {
      s += char(p[i]);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", p[i]);
      s += hex;
    }
  }
  return s;
}

struct StreamFormat {
  int sample_rate = 0;
  int channels = 0;
  Sample sample = Sample::s16;
  std::optional<std::uint64_t> data_bytes;  ///< empty: until the end of the pipe
};

// The reads of one fd, each waiting at most the timeout.
class FdReader {
 public:
  FdReader(int fd, std::string name, Seconds timeout_s) : fd_(fd), name_(std::move(name)), timeout_s_(timeout_s) {}

  // Up to n bytes, as soon as some are there; 0 at the end of the stream.
  std::size_t some(unsigned char* buf, std::size_t n) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s_);
    for (;;) {
      const auto left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      pollfd p{fd_, POLLIN, 0};
      const int ready = left > 0.0 ? ::poll(&p, 1, int(left * 1000.0) + 1) : 0;
      if (ready < 0 && errno == EINTR) continue;
      if (ready < 0) throw Error(name_, std::string("cannot wait for input (") + std::strerror(errno) + ")");
      if (ready == 0) {
        char msg[96];
        std::snprintf(msg, sizeof msg, "input stopped: no audio for %.1f s", timeout_s_);
        throw Error(name_, msg);
      }
      const ssize_t got = ::read(fd_, buf, n);
      if (got < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (got < 0) throw Error(name_, std::string("read error (") + std::strerror(errno) + ")");
      return std::size_t(got);
    }
  }
  // Exactly n bytes, or fewer at the end of the stream.
  std::size_t exact(unsigned char* buf, std::size_t n) {
    std::size_t have = 0;
    while (have < n) {
      const std::size_t got = some(buf + have, n - have);
      if (got == 0) break;
      have += got;
    }
    return have;
  }
  const std::string& name() const { return name_; }

 private:
  int fd_;
  std::string name_;
  Seconds timeout_s_;
};

[[noreturn]] void header_ended(const FdReader& in, std::uint64_t at) {
  throw Error(in.name(), "WAV header ended early (stream closed after " + std::to_string(at) + " bytes)");
}

StreamFormat parse_fmt(const FdReader& in, const unsigned char* f, std::uint32_t size) {
  if (size < 16) throw Error(in.name(), "WAV fmt chunk too short (" + std::to_string(size) + " bytes)");
  std::uint16_t tag = le16(f);
  StreamFormat fmt;
  fmt.channels = le16(f + 2);
  fmt.sample_rate = int(le32(f + 4));
  const int bits = le16(f + 14);
  if (tag == 0xFFFE && size >= 40) tag = le16(f + 24);  // WAVE_FORMAT_EXTENSIBLE: the subformat GUID starts with the tag
  if (tag == 1 && bits == 8) fmt.sample = Sample::u8;
  else if (tag == 1 && bits == 16) fmt.sample = Sample::s16;
  else if (tag == 1 && bits == 24) fmt.sample = Sample::s24;
  else if (tag == 1 && bits == 32) fmt.sample = Sample::s32;
  else if (tag == 3 && bits == 32) fmt.sample = Sample::f32;
  else if (tag == 3 && bits == 64) fmt.sample = Sample::f64;
  else {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "unsupported WAV encoding (format tag 0x%04x, %d bits); send PCM or float, e.g. "
                  "ffmpeg -i IN -f wav -acodec pcm_s16le -",
                  unsigned(tag), bits);
    throw Error(in.name(), msg);
  }
  if (fmt.channels < 1) throw Error(in.name(), "WAV stream has no channels");
  if (fmt.sample_rate < kMinSampleRate || fmt.sample_rate > kMaxSampleRate)
    throw Error(in.name(), "sample rate " + std::to_string(fmt.sample_rate) + " Hz is outside 8..192 kHz");
  const int block_align = le16(f + 12);
  if (block_align != fmt.channels * sample_bytes(fmt.sample))
    throw Error(in.name(), "WAV block align " + std::to_string(block_align) + " does not match " +
                               std::to_string(fmt.channels) + " channels of " + std::to_string(bits) + " bits");
  return fmt;
}

// RIFF (or RF64) header up to the start of the samples.
StreamFormat read_wav_header(FdReader& in) {
  unsigned char head[12];
  const std::size_t got = in.exact(head, 12);
  if (got == 0) throw Error(in.name(), "empty stream (no WAV header)");
  const bool riff = got >= 4 && std::memcmp(head, "RIFF", 4) == 0;
  const bool rf64 = got >= 4 && std::memcmp(head, "RF64", 4) == 0;
  if (!riff && !rf64)
    throw Error(in.name(), "not a WAV stream (starts with '" + shown(head, std::min<std::size_t>(got, 4)) +
                               "'); for raw PCM give --raw s16le|f32le --rate N --channels N");
  if (got < 12) header_ended(in, got);
  if (std::memcmp(head + 8, "WAVE", 4) != 0)
    throw Error(in.name(), "RIFF stream is not WAVE (has '" + shown(head + 8, 4) + "')");
  std::uint64_t at = 12;
  std::optional<StreamFormat> fmt;
  std::optional<std::uint64_t> ds64_data;
  std::vector<unsigned char> chunk;
  for (;;) {
    unsigned char ch[8];
    if (const std::size_t n = in.exact(ch, 8); n < 8) header_ended(in, at + n);
    at += 8;
    const std::uint32_t size = le32(ch + 4);
    if (std::memcmp(ch, "data", 4) == 0) {
      if (!fmt) throw Error(in.name(), "WAV data chunk before the fmt chunk");
      // Streaming writers cannot go back to fill in the size: ffmpeg leaves
      // 0xFFFFFFFF (RF64: the ds64 size), others 0; read to the end then.
      if (rf64 && ds64_data && *ds64_data > 0 && *ds64_data != ~std::uint64_t(0)) fmt->data_bytes = ds64_data;
      else if (size != 0 && size != 0xFFFFFFFFu && !rf64) fmt->data_bytes = size;
      return *fmt;
    }
    if (size > (1u << 24)) throw Error(in.name(), "WAV chunk '" + shown(ch, 4) + "' too large before the data");
    const std::uint32_t padded = size + (size & 1u);
    chunk.resize(padded);
    if (const std::size_t n = in.exact(chunk.data(), padded); n < padded) header_ended(in, at + n);
    at += padded;
    if (std::memcmp(ch, "fmt ", 4) == 0) fmt = parse_fmt(in, chunk.data(), size);
    else if (std::memcmp(ch, "ds64", 4) == 0 && size >= 16) ds64_data = le64(chunk.data() + 8);
  }
}

class PipeSource final : public LiveSource {
 public:
  PipeSource(FdReader reader, LiveFormat format, Sample sample, std::optional<std::uint64_t> data_bytes,
             const LiveConfig& cfg)
      : LiveSource(std::move(format), cfg), in_(std::move(reader)), sample_(sample), data_left_(data_bytes) {
    frame_bytes_ = std::size_t(format_.channels) * std::size_t(sample_bytes(sample_));
    bytes_.resize(cfg_.block_frames * frame_bytes_);
  }

 protected:
  std::size_t read_source(std::span<float> interleaved, std::int64_t& lost_before) override {
    lost_before = 0;
    if (ended_) return 0;
    std::size_t want = bytes_.size() - carry_;
    if (data_left_) want = std::size_t(std::min<std::uint64_t>(want, *data_left_ - std::min(*data_left_, carry_)));
    std::size_t got = 0;
    // Wait until at least one whole frame is there (a pipe may split a frame).
    while (carry_ + got < frame_bytes_ || got == 0) {
      if (want == got) break;
      const std::size_t n = in_.some(bytes_.data() + carry_ + got, want - got);
      if (n == 0) break;
      got += n;
    }
    const std::size_t have = carry_ + got;
    const std::size_t frames = have / frame_bytes_;
    if (frames == 0) {
      ended_ = true;
      // As a file with no frames is refused: a session of no audio is a mistake
      // upstream (a wrong pipe, a failed converter), not a finished dance.
      if (frames_read_ == 0)
        throw Error(in_.name(), format_.kind == "raw" ? "no audio frames (the stream ended before its first whole frame)"
                                                      : "no audio frames (the stream ended after its WAV header)");
      if (have > 0) warn(format_.name + ": the stream ended inside a frame (" + std::to_string(have) + " bytes dropped)");
      return 0;
    }
    frames_read_ += frames;
    const int bs = sample_bytes(sample_);
    const std::size_t values = frames * std::size_t(format_.channels);
    for (std::size_t i = 0; i < values; ++i) interleaved[i] = to_float(bytes_.data() + i * std::size_t(bs), sample_);
    if (data_left_) *data_left_ -= std::min<std::uint64_t>(*data_left_, frames * frame_bytes_);
    carry_ = have - frames * frame_bytes_;
    std::memmove(bytes_.data(), bytes_.data() + frames * frame_bytes_, carry_);
    if (data_left_ && *data_left_ == 0) ended_ = true;  // chunks after the data (LIST, id3) are not audio
    return frames;
  }

 private:
  FdReader in_;
  Sample sample_;
  std::optional<std::uint64_t> data_left_;
  std::size_t frame_bytes_ = 0;
  std::vector<unsigned char> bytes_;
  std::size_t carry_ = 0;  ///< bytes of a partial frame kept at the front of bytes_
  std::uint64_t frames_read_ = 0;
  bool ended_ = false;
};

}  // namespace

std::unique_ptr<LiveSource> open_pipe(int fd, const std::string& name, const std::optional<RawFormat>& raw,
                                      const LiveConfig& cfg) {
  cfg.validate();
  FdReader in(fd, name, cfg.timeout_s);
  LiveFormat format;
  format.name = name;
  if (raw) {
    if (raw->sample_rate < kMinSampleRate || raw->sample_rate > kMaxSampleRate)
      throw Error(name, "raw PCM sample rate " + std::to_string(raw->sample_rate) + " Hz is outside 8..192 kHz");
    if (raw->channels < 1 || raw->channels > 64)
      util::field_error(name, "raw PCM channels", "1..64", raw->channels);
    const Sample s = raw->encoding == RawEncoding::s16le ? Sample::s16 : Sample::f32;
    format.kind = "raw";
    format.sample_rate = raw->sample_rate;
    format.channels = raw->channels;
    format.encoding = encoding_name(s, true);
    return std::make_unique<PipeSource>(std::move(in), format, s, std::nullopt, cfg);
  }
  const StreamFormat f = read_wav_header(in);
  format.kind = "wav";
  format.sample_rate = f.sample_rate;
  format.channels = f.channels;
  format.encoding = encoding_name(f.sample, false);
  return std::make_unique<PipeSource>(std::move(in), format, f.sample, f.data_bytes, cfg);
}

}  // namespace robodance::audio
