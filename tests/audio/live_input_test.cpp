// Tests for src/audio/live_*.cpp: the live sources (push ring, pipes carrying
// WAV or raw PCM, a file at speed) and the conversion they share.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <thread>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/audio/synth.hpp"
#include "robodance/error.hpp"
#include "sndfile_fixture.hpp"
#include "support/test_support.hpp"

namespace robodance::audio {
namespace {

using test::interleave;
using test::sine;

std::vector<float> drain(LiveSource& src) {
  std::vector<float> all;
  for (auto b = src.next(); !b.empty(); b = src.next()) all.insert(all.end(), b.begin(), b.end());
  EXPECT_TRUE(src.next().empty()) << "the end is sticky";
  return all;
}

// Frequency of a sine from its zero crossings (rising), in Hz.
double crossing_frequency(const std::vector<float>& x, int rate) {
  std::vector<double> ups;
  for (std::size_t i = 1; i < x.size(); ++i)
    if (x[i - 1] < 0.0f && x[i] >= 0.0f) ups.push_back(double(i - 1) + x[i - 1] / (x[i - 1] - x[i]));
  if (ups.size() < 2) return 0.0;
  return double(ups.size() - 1) * rate / (ups.back() - ups.front());
}

// Little-endian byte writers for hand-made WAV streams.
void put16(std::string& s, unsigned v) {
  s += char(v & 0xff);
  s += char((v >> 8) & 0xff);
}
void put32(std::string& s, std::uint32_t v) {
  put16(s, v & 0xffff);
  put16(s, v >> 16);
}

// A WAV header as a streaming writer emits it; data_size 0xFFFFFFFF = unknown.
std::string wav_header(int rate, int channels, int bits, unsigned tag, std::uint32_t data_size,
                       bool extensible = false, const char* riff = "RIFF") {
  std::string fmt;
  put16(fmt, extensible ? 0xFFFE : tag);
  put16(fmt, unsigned(channels));
  put32(fmt, std::uint32_t(rate));
  put32(fmt, std::uint32_t(rate * channels * bits / 8));
  put16(fmt, unsigned(channels * bits / 8));
  put16(fmt, unsigned(bits));
  if (extensible) {
    put16(fmt, 22);
    put16(fmt, unsigned(bits));
    put32(fmt, channels == 2 ? 3u : 4u);
    put16(fmt, tag);  // the subformat GUID starts with the format tag
    fmt += std::string("\x00\x00\x00\x00\x10\x00\x80\x00\x00\xAA\x00\x38\x9B\x71", 14);
  }
  std::string s = riff;
  put32(s, 0xFFFFFFFFu);
  s += "WAVE";
  s += "LIST";  // a chunk to skip before the format, as ffmpeg writes one
  put32(s, 4);
  s += "INFO";
  s += "fmt ";
  put32(s, std::uint32_t(fmt.size()));
  s += fmt;
  s += "data";
  put32(s, data_size);
  return s;
}

std::string pcm16(const std::vector<float>& x) {
  std::string s;
  for (float v : x) put16(s, unsigned(std::int16_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f))) & 0xffff);
  return s;
}
std::string f32(const std::vector<float>& x) {
  std::string s(x.size() * 4, '\0');
  std::memcpy(s.data(), x.data(), s.size());  // the test host is little-endian, as every Debian target here
  return s;
}
std::string pcm24(const std::vector<float>& x) {
  std::string s;
  for (float v : x) {
    const auto i = std::uint32_t(std::int32_t(std::lround(double(v) * 8388607.0)));
    s += char(i & 0xff);
    s += char((i >> 8) & 0xff);
    s += char((i >> 16) & 0xff);
  }
  return s;
}

// A pipe fed from a thread in pieces of `piece` bytes, `pause_ms` apart.
class FedPipe {
 public:
  explicit FedPipe(std::string bytes, std::size_t piece = 4096, int pause_ms = 0, bool keep_open = false)
      : bytes_(std::move(bytes)) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
    read_fd_ = fds[0];
    const int w = fds[1];
    thread_ = std::thread([this, w, piece, pause_ms, keep_open] {
      for (std::size_t at = 0; at < bytes_.size(); at += piece) {
        const std::size_t n = std::min(piece, bytes_.size() - at);
        for (std::size_t done = 0; done < n;) {
          const ssize_t k = ::write(w, bytes_.data() + at + done, n - done);
          if (k <= 0) {
            ::close(w);
            return;
          }
          done += std::size_t(k);
        }
        if (pause_ms) std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
      }
      if (keep_open) std::this_thread::sleep_for(std::chrono::milliseconds(600));
      ::close(w);
    });
  }
  ~FedPipe() {
    ::close(read_fd_);  // a writer still blocked gets EPIPE and stops
    thread_.join();
  }
  int fd() const { return read_fd_; }

 private:
  std::string bytes_;
  int read_fd_ = -1;
  std::thread thread_;
};

// ---- MonoConverter ----------------------------------------------------------

TEST(MonoConverter, MixesChannelsToTheirMean) {
  MonoConverter c("test", 44100, 2, 44100, 4);
  const std::vector<float> in{1.0f, 0.0f, 0.5f, -0.5f, -1.0f, -0.5f};
  const auto out = c.push(in);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_FLOAT_EQ(out[0], 0.5f);
  EXPECT_FLOAT_EQ(out[1], 0.0f);
  EXPECT_FLOAT_EQ(out[2], -0.75f);
  EXPECT_TRUE(c.flush().empty()) << "no resampler, nothing held";
}

TEST(MonoConverter, ResamplesKeepingFrequencyAndLength) {
  const int in_rate = 48000;
  const auto x = sine(1000.0, 0.5, 2.0, in_rate);
  MonoConverter c("test", in_rate, 1, 44100, 512);
  std::vector<float> y;
  for (std::size_t i = 0; i < x.size(); i += 512) {
    const auto out = c.push(std::span<const float>(x).subspan(i, std::min<std::size_t>(512, x.size() - i)));
    y.insert(y.end(), out.begin(), out.end());
  }
  for (auto out = c.flush(); !out.empty(); out = c.flush()) y.insert(y.end(), out.begin(), out.end());
  EXPECT_NEAR(double(y.size()), 2.0 * 44100, 2.0);
  EXPECT_NEAR(crossing_frequency(y, 44100), 1000.0, 0.5);
  float peak = 0.0f;
  for (std::size_t i = 4410; i + 4410 < y.size(); ++i) peak = std::max(peak, std::abs(y[i]));
  EXPECT_NEAR(peak, 0.5f, 0.01f);
}

TEST(MonoConverter, RejectsNaNNamingTheTime) {
  MonoConverter c("mic", 44100, 1, 44100, 44100);
  std::vector<float> x(44100, 0.0f);
  (void)c.push(x);  // one second of silence first
  x[22050] = std::nanf("");
  try {
    (void)c.push(x);
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "mic: NaN or infinite samples at 1.500 s");
  }
}

// ---- PushSource: the device path ------------------------------------------

TEST(PushSource, DeliversWhatAThreadPushesInOrder) {
  const SynthTrack track = synth_track({.bpm = 120, .duration_s = 3});
  PushSource src({"producer", "push", 44100, 1, "float"});
  std::thread producer([&] {
    std::mt19937 rng(3);
    std::size_t at = 0;
    while (at < track.samples.size()) {  // ragged pieces, as callbacks of any size
      const std::size_t n = std::min<std::size_t>(1 + rng() % 1500, track.samples.size() - at);
      ASSERT_TRUE(src.push_wait(std::span<const float>(track.samples).subspan(at, n)));
      at += n;
    }
    src.close();
  });
  const auto got = drain(src);
  producer.join();
  ASSERT_EQ(got.size(), track.samples.size());
  EXPECT_EQ(got, track.samples);
  EXPECT_EQ(src.stats().frames_out, std::int64_t(track.samples.size()));
  EXPECT_EQ(src.stats().overruns, 0);
  EXPECT_NEAR(src.time_s(), 3.0, 1e-9);
}

TEST(PushSource, OverrunIsReplacedBySilenceAndReported) {
  LiveConfig cfg;
  cfg.block_frames = 100;
  cfg.buffer_s = 0.01;  // 4.41 -> 5 slots of 100 frames at 44.1 kHz
  PushSource src({"mic", "push", 44100, 1, "float"}, cfg);
  std::vector<std::string> warnings;
  src.set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
  std::vector<float> block(100);
  int pushed = 0;
  while (src.push(block)) {  // nobody consumes: fills the ring
    std::fill(block.begin(), block.end(), float(++pushed));
  }
  const int kept = pushed;  // the last push was dropped
  EXPECT_FALSE(src.push(block));
  EXPECT_FALSE(src.push(block));  // 3 blocks dropped in all
  auto first = src.next();        // frees a slot
  ASSERT_EQ(first.size(), 100u);
  std::vector<float> after(100, 99.0f);
  EXPECT_TRUE(src.push(after));
  src.close();
  std::vector<float> rest = drain(src);
  EXPECT_EQ(rest.size(), std::size_t((kept - 1) * 100 + 300 + 100)) << "the 3 lost blocks come back as silence";
  // The silence sits just before the block pushed after the drop.
  for (std::size_t i = rest.size() - 400; i < rest.size() - 100; ++i) ASSERT_EQ(rest[i], 0.0f) << i;
  EXPECT_EQ(rest.back(), 99.0f);
  EXPECT_EQ(src.stats().overruns, 3);
  EXPECT_EQ(src.stats().frames_lost, 300);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "mic: overrun: 7 ms of audio lost (the program fell behind the input)");
}

TEST(PushSource, SilentProducerTimesOut) {
  LiveConfig cfg;
  cfg.timeout_s = 0.2;
  PushSource src({"mic", "push", 44100, 1, "float"}, cfg);
  try {
    (void)src.next();
    FAIL() << "no timeout";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "mic: input stopped: no audio for 0.2 s");
  }
}

// A producer that is gone for good (a device whose stream died) is reported
// at the next poll, after what it delivered, not after timeout_s.
class GoneAfterPush : public PushSource {
 public:
  using PushSource::PushSource;
  std::atomic<bool> gone{false};

 protected:
  bool producer_gone() const override { return gone.load(); }
  std::string stalled_reason() const override { return gone.load() ? "gone" : "silent"; }
};

TEST(PushSource, AProducerGoneIsReportedAtOnceAfterItsAudio) {
  LiveConfig cfg;
  cfg.timeout_s = 60.0;
  GoneAfterPush src({"mic", "push", 44100, 1, "float"}, cfg);
  std::vector<float> block(300, 0.25f);
  ASSERT_TRUE(src.push(block));
  src.gone = true;
  EXPECT_EQ(src.next().size(), 300u) << "the audio before the loss is delivered";
  const auto t0 = std::chrono::steady_clock::now();
  try {
    (void)src.next();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "mic: gone");
  }
  // One 100 ms poll; 60 s would mean the loss was only seen as a timeout.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

TEST(PushSource, FailureArrivesAfterTheAudio) {
  PushSource src({"mic", "push", 44100, 1, "float"});
  std::vector<float> block(300, 0.25f);
  ASSERT_TRUE(src.push(block));
  src.fail("the device was unplugged");
  auto b = src.next();
  EXPECT_EQ(b.size(), 300u);
  EXPECT_THROW(
      {
        try {
          (void)src.next();
        } catch (const Error& e) {
          EXPECT_STREQ(e.what(), "mic: the device was unplugged");
          throw;
        }
      },
      Error);
}

TEST(PushSource, ResamplesAStereoProducer) {
  const auto l = sine(440.0, 0.4, 1.0, 48000), r = sine(440.0, 0.4, 1.0, 48000);
  const auto x = interleave({l, r});
  PushSource src({"mic", "push", 48000, 2, "float"});
  std::thread producer([&] {
    src.push_wait(x);
    src.close();
  });
  const auto y = drain(src);
  producer.join();
  EXPECT_NEAR(double(y.size()), 44100.0, 2.0);
  EXPECT_NEAR(crossing_frequency(y, 44100), 440.0, 0.5);
}

// ---- Pipes: WAV and raw ---------------------------------------------------

struct WavCase {
  const char* name;
  int bits;
  unsigned tag;
  bool extensible;
  std::uint32_t size_field;  // 0xFFFFFFFF and 0: unknown; 1: the exact size
  const char* riff;
};

class PipeWav : public ::testing::TestWithParam<WavCase> {};

TEST_P(PipeWav, ReadsTheSamplesWhateverTheHeaderSays) {
  const WavCase c = GetParam();
  const auto x = sine(300.0, 0.5, 0.5, 44100);
  const auto stereo = interleave({x, x});
  const std::string body = c.bits == 16 ? pcm16(stereo) : c.bits == 24 ? pcm24(stereo) : f32(stereo);
  const std::uint32_t size = c.size_field == 1 ? std::uint32_t(body.size()) : c.size_field;
  std::string bytes = wav_header(44100, 2, c.bits, c.tag, size, c.extensible, c.riff) + body;
  if (c.size_field == 1) bytes += std::string("LIST\x04\x00\x00\x00junk", 12);  // after the data: not audio
  FedPipe pipe(bytes, 1001);  // odd pieces split frames
  auto src = open_pipe(pipe.fd(), "stdin", std::nullopt);
  EXPECT_EQ(src->format().kind, "wav");
  EXPECT_EQ(src->format().channels, 2);
  EXPECT_EQ(src->format().sample_rate, 44100);
  const auto y = drain(*src);
  ASSERT_EQ(y.size(), x.size());
  const float tol = c.bits == 16 ? 1.0f / 32767 : 1e-6f;
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_NEAR(y[i], x[i], tol) << i;
}

INSTANTIATE_TEST_SUITE_P(Headers, PipeWav,
                         ::testing::Values(WavCase{"ffmpeg_unknown_size", 16, 1, false, 0xFFFFFFFFu, "RIFF"},
                                           WavCase{"zero_size", 16, 1, false, 0, "RIFF"},
                                           WavCase{"exact_size_then_chunk", 16, 1, false, 1, "RIFF"},
                                           WavCase{"float", 32, 3, false, 0xFFFFFFFFu, "RIFF"},
                                           WavCase{"pcm24_extensible", 24, 1, true, 0xFFFFFFFFu, "RIFF"},
                                           WavCase{"rf64_unknown", 16, 1, false, 0xFFFFFFFFu, "RF64"}),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(Pipe, RawS16AndF32AtAnyRate) {
  const auto x = sine(500.0, 0.5, 1.0, 22050);
  const auto stereo = interleave({x, x});
  for (RawEncoding enc : {RawEncoding::s16le, RawEncoding::f32le}) {
    FedPipe pipe(enc == RawEncoding::s16le ? pcm16(stereo) : f32(stereo), 777);
    auto src = open_pipe(pipe.fd(), "stdin", RawFormat{enc, 22050, 2});
    EXPECT_EQ(src->format().kind, "raw");
    EXPECT_EQ(src->format().encoding, to_string(enc));
    const auto y = drain(*src);
    EXPECT_NEAR(double(y.size()), 44100.0, 2.0) << to_string(enc);
    EXPECT_NEAR(crossing_frequency(y, 44100), 500.0, 0.5) << to_string(enc);
  }
}

TEST(Pipe, ProcessesAudioAsItArrives) {
  // 10 pieces of 50 ms, 30 ms apart: the first block is out before the writer is done.
  const auto x = sine(200.0, 0.5, 0.5, 44100);
  FedPipe pipe(wav_header(44100, 1, 16, 1, 0xFFFFFFFFu) + pcm16(x), 4410, 30);
  const auto t0 = std::chrono::steady_clock::now();
  auto src = open_pipe(pipe.fd(), "stdin", std::nullopt);
  const auto first = src->next();
  const double first_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(first.empty());
  EXPECT_LT(first_s, 0.25) << "the first block waited for the whole stream";
  std::size_t total = first.size();
  for (auto b = src->next(); !b.empty(); b = src->next()) total += b.size();
  EXPECT_EQ(total, x.size());
}

std::string pipe_error(const std::string& bytes, const std::optional<RawFormat>& raw = std::nullopt,
                       double timeout_s = 5.0, bool keep_open = false) {
  FedPipe pipe(bytes, 4096, 0, keep_open);
  LiveConfig cfg;
  cfg.timeout_s = timeout_s;
  try {
    auto src = open_pipe(pipe.fd(), "stdin", raw, cfg);
    drain(*src);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Pipe, WrongFormatsSayWhatIsWrong) {
  EXPECT_EQ(pipe_error("ID3\x04 and then an mp3"),
            "stdin: not a WAV stream (starts with 'ID3\\x04'); for raw PCM give --raw s16le|f32le --rate N --channels N");
  EXPECT_EQ(pipe_error(""), "stdin: empty stream (no WAV header)");
  EXPECT_EQ(pipe_error(wav_header(44100, 2, 16, 1, 0xFFFFFFFFu).substr(0, 30)),
            "stdin: WAV header ended early (stream closed after 30 bytes)");
  EXPECT_EQ(pipe_error(wav_header(44100, 2, 16, 0x55, 0xFFFFFFFFu)),
            "stdin: unsupported WAV encoding (format tag 0x0055, 16 bits); send PCM or float, e.g. ffmpeg -i IN -f wav "
            "-acodec pcm_s16le -");
  EXPECT_EQ(pipe_error(wav_header(4000, 1, 16, 1, 0xFFFFFFFFu)), "stdin: sample rate 4000 Hz is outside 8..192 kHz");
  EXPECT_EQ(pipe_error("", RawFormat{RawEncoding::s16le, 44100, 0}), "stdin: raw PCM channels must be 1..64, got 0");
  EXPECT_EQ(pipe_error(f32({0.0f, std::nanf("")}), RawFormat{RawEncoding::f32le, 44100, 1}),
            "stdin: NaN or infinite samples at 0.000 s");
}

// As a WAV file with no frames is refused by name: a session on no audio is a
// broken pipe upstream, not a finished dance.
TEST(Pipe, AStreamWithNoFramesIsAnError) {
  EXPECT_EQ(pipe_error(wav_header(44100, 1, 16, 1, 0)), "stdin: no audio frames (the stream ended after its WAV header)");
  EXPECT_EQ(pipe_error(wav_header(44100, 1, 16, 1, 0xFFFFFFFFu)),
            "stdin: no audio frames (the stream ended after its WAV header)");
  EXPECT_EQ(pipe_error("", RawFormat{RawEncoding::s16le, 44100, 1}),
            "stdin: no audio frames (the stream ended before its first whole frame)");
  EXPECT_EQ(pipe_error("\x01", RawFormat{RawEncoding::s16le, 44100, 2}),
            "stdin: no audio frames (the stream ended before its first whole frame)");
  EXPECT_EQ(pipe_error(pcm16({0.25f}), RawFormat{RawEncoding::s16le, 44100, 1}), "(no error)");
}

TEST(Pipe, StalledWriterTimesOut) {
  const std::string header = wav_header(44100, 1, 16, 1, 0xFFFFFFFFu);
  EXPECT_EQ(pipe_error(header + pcm16(std::vector<float>(1000, 0.1f)), std::nullopt, 0.2, true),
            "stdin: input stopped: no audio for 0.2 s");
}

TEST(Pipe, HalfAFrameAtTheEndIsDroppedWithAWarning) {
  const std::string bytes = wav_header(44100, 2, 16, 1, 0xFFFFFFFFu) + pcm16({0.5f, 0.5f, 0.25f, 0.25f}) + "\x01";
  FedPipe pipe(bytes);
  auto src = open_pipe(pipe.fd(), "stdin", std::nullopt);
  std::vector<std::string> warnings;
  src->set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
  EXPECT_EQ(drain(*src).size(), 2u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "stdin: the stream ended inside a frame (1 bytes dropped)");
}

// ---- A file at speed --------------------------------------------------------

TEST(FileAtSpeed, AsFastAsPossibleGivesTheFileExactly) {
  test::TempDir dir;
  const auto x = sine(330.0, 0.5, 1.5, 44100);
  write_wav(dir.file("a.wav"), x, 44100, 1, false);
  auto src = open_file_at_speed(dir.file("a.wav"), 0.0);
  EXPECT_EQ(src->format().kind, "file");
  EXPECT_EQ(drain(*src), x);
}

TEST(FileAtSpeed, PlaysNoFasterThanAskedFor) {
  test::TempDir dir;
  write_wav(dir.file("a.wav"), sine(330.0, 0.5, 1.0, 44100), 44100, 1);
  const auto t0 = std::chrono::steady_clock::now();
  auto src = open_file_at_speed(dir.file("a.wav"), 10.0);  // 1 s of audio at 10x: >= 0.1 s
  const auto y = drain(*src);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(y.size(), 44100u);
  EXPECT_GE(took_s, 0.095);
}

TEST(FileAtSpeed, BadFileAndSpeedAreRefused) {
  EXPECT_THROW(open_file_at_speed("/nonexistent/x.wav", 1.0), Error);
  test::TempDir dir;
  write_wav(dir.file("a.wav"), sine(330.0, 0.5, 0.1, 44100), 44100, 1);
  EXPECT_THROW(open_file_at_speed(dir.file("a.wav"), -1.0), Error);
}

// ---- Devices -----------------------------------------------------------------

TEST(Device, AMissingDeviceIsAClearError) {
  // This machine may or may not have a sound card: either way the message
  // names the input layer and the problem (no capture device at all, or no match).
  try {
    auto src = open_device("no-such-device-robodance-test");
    FAIL() << "opened a device that does not exist";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("audio input: ", 0), 0u) << m;
    EXPECT_TRUE(m.find("no input device matches 'no-such-device-robodance-test'") != std::string::npos ||
                m.find("cannot start PortAudio") != std::string::npos)
        << m;
  }
}

TEST(LiveConfig, ValidatesItsFields) {
  LiveConfig c;
  c.timeout_s = 0;
  EXPECT_THROW(c.validate(), Error);
  c = {};
  c.block_frames = 1;
  EXPECT_THROW(c.validate(), Error);
  EXPECT_EQ(parse_raw_encoding("f32le"), RawEncoding::f32le);
  EXPECT_THROW(parse_raw_encoding("mp3"), Error);
}

}  // namespace
}  // namespace robodance::audio
