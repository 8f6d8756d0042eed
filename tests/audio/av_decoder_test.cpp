// Tests for src/audio/av_decoder.cpp: a known signal written as WAV, turned
// into M4A/WebM/WMA/... by the ffmpeg command, decodes back to the same
// samples (lossless) or the same length and timing (lossy); what is not an
// allowed audio file gives a one-line error naming the file. Skipped when the
// ffmpeg command is absent.
#include "av_decoder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "audio/sndfile_fixture.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::audio::detail {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

using test::ffmpeg;

std::string quoted(const std::string& path) { return "'" + path + "'"; }

std::vector<float> read_all(AvDecoder& d, std::size_t block_frames) {
  std::vector<float> all, block(block_frames * std::size_t(d.channels()));
  for (std::size_t n; (n = d.read(block)) > 0;)
    all.insert(all.end(), block.begin(), block.begin() + std::ptrdiff_t(n * std::size_t(d.channels())));
  return all;
}

std::vector<float> read_all(const std::string& path, std::size_t block_frames = 4096) {
  AvDecoder d(path, path);
  return read_all(d, block_frames);
}

using test::read_bytes;
using test::write_bytes;

// 1.5 s of stereo: a 440 Hz sine on the left, clicks every 0.5 s (from 0.25 s) on the right.
constexpr int kRate = 44100;
constexpr double kSeconds = 1.5;
std::vector<float> stereo_signal(int rate = kRate) {
  return test::interleave({test::sine(440.0, 0.5, kSeconds, rate), test::click_track(120.0, kSeconds, rate, 0.25)});
}

// Where each click of a click track begins, in frames: the first sample
// within 20 ms of `expected` that reaches half the loudest there (a codec's
// pre-echo stays far below that).
std::vector<long> click_onsets(const std::vector<float>& interleaved, int channels, int channel,
                               const std::vector<double>& expected_s, int rate) {
  const long frames = long(interleaved.size()) / channels;
  auto at = [&](long n) { return std::abs(interleaved[std::size_t(n * channels + channel)]); };
  std::vector<long> found;
  for (double t : expected_s) {
    const long lo = std::max(0L, std::lround((t - 0.02) * rate)), hi = std::min(frames, std::lround((t + 0.02) * rate));
    float peak = 0.0f;
    for (long n = lo; n < hi; ++n) peak = std::max(peak, at(n));
    long first = -1;
    for (long n = lo; n < hi && first < 0; ++n)
      if (peak > 0.05f && at(n) >= 0.5f * peak) first = n;
    found.push_back(first);
  }
  return found;
}

TEST(AvDecoder, AlacInM4aIsLossless) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a");
  write_wav(wav, stereo_signal(), kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a alac", m4a), "");
  // The 16-bit values the WAV holds, as libsndfile reads them (x / 32768).
  Decoder reference(wav);
  std::vector<float> expected;
  reference.read(expected, 1 << 20);

  AvDecoder d(m4a, "song.m4a");
  EXPECT_EQ(d.sample_rate(), kRate);
  EXPECT_EQ(d.channels(), 2);
  EXPECT_EQ(d.format(), "m4a");
  EXPECT_EQ(d.encoding(), "alac");
  EXPECT_EQ(d.frames(), std::int64_t(expected.size() / 2));
  const auto got = read_all(d, 1000);
  ASSERT_EQ(got.size(), expected.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < got.size(); ++i)
    differ += std::lround(got[i] * 32768.0) != std::lround(expected[i] * 32768.0);
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(d.damaged_packets(), 0);
}

// stereo_signal() as FFmpeg's AAC encoder writes it in an M4A at `m4a`.
std::string aac_m4a(const TempDir& dir, const std::string& m4a) {
  const std::string wav = dir.file("in.wav");
  write_wav(wav, stereo_signal(), kRate, 2, true);
  return test::ffmpeg_convert(wav, "-c:a aac -b:a 192k", m4a);
}

// The encoder's 1024 (or 2112) priming samples are trimmed by the container's
// edit list, and the padding of its last frame by the stated length: as many
// frames come out as went in, and the clicks come out where they went in.
TEST(AvDecoder, AacInM4aKeepsLengthAndTiming) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string m4a = dir.file("out.m4a");
  const auto written = stereo_signal();
  ASSERT_EQ(aac_m4a(dir, m4a), "");

  AvDecoder d(m4a, "song.m4a");
  EXPECT_EQ(d.sample_rate(), kRate);
  EXPECT_EQ(d.channels(), 2);
  EXPECT_EQ(d.format(), "m4a");
  EXPECT_EQ(d.encoding(), "aac");
  const auto got = read_all(d, 4096);
  const long original = long(written.size() / 2), decoded = long(got.size() / 2);
  EXPECT_EQ(decoded, original);
  EXPECT_EQ(d.frames(), original);
  EXPECT_EQ(d.damaged_packets(), 0);

  const auto beats = test::beat_grid(120.0, kSeconds, 0.25);
  const auto truth = click_onsets(written, 2, 1, beats, kRate);
  const auto onsets = click_onsets(got, 2, 1, beats, kRate);
  ASSERT_EQ(beats.size(), 3u);
  for (std::size_t k = 0; k < beats.size(); ++k) {
    ASSERT_GE(onsets[k], 0) << "click " << k << " not found";
    EXPECT_NEAR(onsets[k], truth[k], 0.002 * kRate) << "click " << k << " at " << beats[k] << " s";
  }
}

// A length the container states wrongly (its media header cut to half) is
// not taken for the encoder's padding: the audio past it still comes out.
TEST(AvDecoder, AStatedLengthShortByMoreThanAFrameCutsNothing) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string m4a = dir.file("out.m4a");
  const auto written = stereo_signal();
  ASSERT_EQ(aac_m4a(dir, m4a), "");
  std::string bytes = read_bytes(m4a);
  // mdhd: size, 'mdhd', version 0 and flags, two dates, time scale, duration.
  const std::size_t at = bytes.find("mdhd");
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes[at + 4], '\0') << "a version-1 mdhd";
  const std::size_t duration_at = at + 4 + 4 + 8 + 4;
  std::uint32_t duration = 0;
  for (int k = 0; k < 4; ++k) duration = (duration << 8) | std::uint8_t(bytes[duration_at + std::size_t(k)]);
  duration /= 2;
  for (int k = 3; k >= 0; --k, duration >>= 8) bytes[duration_at + std::size_t(k)] = char(duration & 0xFF);
  write_bytes(m4a, bytes);

  AvDecoder d(m4a, "song.m4a");
  ASSERT_LT(d.frames(), long(written.size() / 2) * 3 / 4) << "the cut header was not read";
  const long decoded = long(read_all(d, 4096).size() / 2);
  EXPECT_NEAR(decoded, long(written.size() / 2), 1024);
}

struct LossyCase {
  const char* name;
  const char* extension;
  const char* options;  // ffmpeg's codec options
  int rate, channels;
  const char* format;
  const char* encoding;
  double length_tolerance_s;
};

void PrintTo(const LossyCase& c, std::ostream* os) { *os << c.name; }

class AvDecoderLossy : public ::testing::TestWithParam<LossyCase> {};

TEST_P(AvDecoderLossy, DecodesWithTheRightRateChannelsAndLength) {
  REQUIRE_FFMPEG();
  const LossyCase& c = GetParam();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), out = dir.file(std::string("out.") + c.extension);
  const auto stereo = stereo_signal(c.rate);
  std::vector<float> written = stereo;
  if (c.channels == 1) {
    written.resize(stereo.size() / 2);
    for (std::size_t n = 0; n < written.size(); ++n) written[n] = stereo[2 * n];
  }
  write_wav(wav, written, c.rate, c.channels, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, c.options, out), "");

  AvDecoder d(out, out);
  EXPECT_EQ(d.sample_rate(), c.rate);
  EXPECT_EQ(d.channels(), c.channels);
  EXPECT_EQ(d.format(), c.format);
  EXPECT_EQ(d.encoding(), c.encoding);
  const auto got = read_all(d, 4096);
  const double original_s = double(written.size()) / c.channels / c.rate;
  EXPECT_NEAR(double(got.size()) / c.channels / c.rate, original_s, c.length_tolerance_s);
  EXPECT_EQ(d.damaged_packets(), 0);
  // The sine survives: its amplitude (0.5) is there, not noise or silence.
  double sum = 0.0;
  for (std::size_t n = got.size() / 4 / c.channels; n < 3 * got.size() / 4 / c.channels; ++n)
    sum += double(got[n * c.channels]) * got[n * c.channels];
  EXPECT_NEAR(std::sqrt(2.0 * sum / double(got.size() / 2 / c.channels)), 0.5, 0.05);
}

INSTANTIATE_TEST_SUITE_P(
    Formats, AvDecoderLossy,
    ::testing::Values(LossyCase{"opus_webm", "webm", "-c:a libopus -b:a 128k", 48000, 2, "webm", "opus", 0.02},
                      LossyCase{"wma", "wma", "-c:a wmav2 -b:a 128k", 44100, 2, "asf", "wmav2", 0.02},
                      LossyCase{"ac3_mono", "ac3", "-c:a ac3 -b:a 192k", 48000, 1, "ac3", "ac3", 0.02},
                      // Matroska keeps no end trim for Vorbis: the last
                      // block (up to 2048 samples) comes out whole.
                      LossyCase{"vorbis_mka", "mka", "-c:a libvorbis", 44100, 2, "matroska", "vorbis", 0.05},
                      LossyCase{"wavpack", "wv", "-c:a wavpack", 44100, 2, "wv", "wavpack", 0.0},
                      // Raw ADTS cannot say how many priming samples the
                      // encoder added (1024), nor the padding of the last frame.
                      LossyCase{"aac_adts", "aac", "-c:a aac -b:a 192k", 44100, 2, "aac", "aac", 0.05}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(AvDecoder, VideoWithoutAudioHasNoAudioStream) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string mp4 = dir.file("video.mp4");
  ASSERT_EQ(ffmpeg("-f lavfi -i testsrc=duration=1:size=160x120:rate=10 -c:v mpeg4 " + quoted(mp4)), "");
  EXPECT_EQ(test::error_of([&] { AvDecoder d(mp4, "clip.mp4"); }), "clip.mp4: no audio stream");
}

struct VideoCase {
  const char* extension;
  const char* options;
  const char* format;
  const char* encoding;
};

void PrintTo(const VideoCase& c, std::ostream* os) { *os << c.extension; }

class AvDecoderVideo : public ::testing::TestWithParam<VideoCase> {};

// The sine source's 440 Hz at amplitude 1/8 comes out of the video's audio track.
TEST_P(AvDecoderVideo, DecodesTheAudioTrack) {
  REQUIRE_FFMPEG();
  const VideoCase& c = GetParam();
  TempDir dir;
  const std::string video = dir.file(std::string("video.") + c.extension);
  ASSERT_EQ(ffmpeg("-f lavfi -i testsrc=duration=1:size=160x120:rate=10 "
                   "-f lavfi -i sine=frequency=440:sample_rate=48000:duration=1 " +
                   std::string(c.options) + " -shortest " + quoted(video)),
            "");
  AvDecoder d(video, "clip");
  EXPECT_EQ(d.sample_rate(), 48000);
  EXPECT_EQ(d.channels(), 1);
  EXPECT_EQ(d.format(), c.format);
  EXPECT_EQ(d.encoding(), c.encoding);
  const auto got = read_all(d, 4096);
  EXPECT_NEAR(double(got.size()) / 48000, 1.0, 0.1);
  const std::span<const float> middle(got.data() + got.size() / 4, got.size() / 2);
  long crossings = 0;
  double sum = 0.0;
  for (std::size_t n = 1; n < middle.size(); ++n) {
    crossings += (middle[n - 1] < 0) != (middle[n] < 0);
    sum += double(middle[n]) * middle[n];
  }
  EXPECT_NEAR(crossings / 2.0 / (double(middle.size()) / 48000), 440.0, 5.0);
  EXPECT_NEAR(std::sqrt(2.0 * sum / double(middle.size())), 0.125, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Containers, AvDecoderVideo,
                         ::testing::Values(VideoCase{"mp4", "-c:v mpeg4 -c:a aac", "m4a", "aac"},
                                           VideoCase{"mkv", "-c:v mpeg4 -c:a libvorbis", "matroska", "vorbis"},
                                           VideoCase{"avi", "-c:v mpeg4 -c:a ac3", "avi", "ac3"},
                                           VideoCase{"ts", "-c:v mpeg2video -c:a mp2", "mpegts", "mp2"},
                                           VideoCase{"flv", "-c:v flv -c:a aac", "flv", "aac"},
                                           VideoCase{"wmv", "-c:v wmv2 -c:a wmav2", "asf", "wmav2"}),
                         [](const auto& p) { return std::string(p.param.extension); });

struct BadCase {
  const char* name;
  std::function<void(const std::string& path)> make;
  const char* problem;  // what the message says after "NAME: "
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class AvDecoderRefuses : public ::testing::TestWithParam<BadCase> {};

// Named by the name given, not the path opened (a temp file's, /proc/self/fd/N).
TEST_P(AvDecoderRefuses, WithOneLineNamingTheFile) {
  const BadCase& c = GetParam();
  TempDir dir;
  const std::string path = dir.file("opened");
  c.make(path);
  const std::string message = test::error_of([&] { AvDecoder d(path, "the-name.xyz"); });
  EXPECT_EQ(message.rfind(std::string("the-name.xyz: ") + c.problem, 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_EQ(message.find(path), std::string::npos) << message;
}

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& ch : s) ch = char(rng() & 0xFF);
  return s;
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, AvDecoderRefuses,
    ::testing::Values(
        BadCase{"missing", [](const std::string&) {}, "cannot open (No such file or directory)"},
        BadCase{"empty", [](const std::string& p) { write_bytes(p, ""); }, "empty file"},
        BadCase{"text",
                [](const std::string& p) {
                  std::string text;
                  for (int i = 0; i < 2000; ++i) text += "line " + std::to_string(i) + ": not music at all\n";
                  write_bytes(p, text);
                },
                "not an audio file FFmpeg can read ("},
        BadCase{"random", [](const std::string& p) { write_bytes(p, random_bytes(1 << 16, 1)); },
                "not an audio file FFmpeg can read ("},
        BadCase{"random_small", [](const std::string& p) { write_bytes(p, random_bytes(100, 2)); },
                "not an audio file FFmpeg can read ("},
        // libsndfile's: the Decoder reads it, not FFmpeg.
        BadCase{"wav",
                [](const std::string& p) {
                  write_wav(p + ".wav", test::sine(440.0, 0.5, 0.5, 44100), 44100, 1, true);
                  fs::rename(p + ".wav", p);
                },
                "not an audio file FFmpeg can read (probed as wav, score "}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(AvDecoder, RefusesAFlacAndAnMp3AsLibsndfilesOwn) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav");
  write_wav(wav, stereo_signal(), kRate, 2, true);
  for (const char* ext : {"flac", "mp3", "aiff"}) {
    const std::string out = dir.file(std::string("out.") + ext);
    ASSERT_EQ(test::ffmpeg_convert(wav, "", out), "");
    const std::string message = test::error_of([&] { AvDecoder d(out, "x"); });
    EXPECT_EQ(message.rfind("x: not an audio file FFmpeg can read (probed as ", 0), 0u) << message;
  }
}

// What the Decoder does with stdin: spooled to an unlinked temp file, opened by its descriptor.
TEST(AvDecoder, OpensAnUnlinkedFileThroughProcSelfFd) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a");
  write_wav(wav, stereo_signal(), kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac", m4a), "");
  const auto by_path = read_all(m4a);
  const int fd = ::open(m4a.c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  fs::remove(m4a);
  {
    AvDecoder d("/proc/self/fd/" + std::to_string(fd), "stdin");
    EXPECT_EQ(d.format(), "m4a");
    EXPECT_EQ(read_all(d, 4096), by_path);
  }
  ::close(fd);
}

// Half the bytes of an M4A whose index (moov) is at the front: the audio
// that is there decodes, and the loss shows.
TEST(AvDecoder, TruncatedFaststartM4aDecodesWhatIsThere) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a"), cut = dir.file("cut.m4a");
  const auto written = stereo_signal();
  write_wav(wav, written, kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac -movflags +faststart", m4a), "");
  const std::string bytes = read_bytes(m4a);
  write_bytes(cut, bytes.substr(0, bytes.size() / 2));

  AvDecoder d(cut, "cut.m4a");
  const auto got = read_all(d, 4096);
  const std::int64_t decoded = std::int64_t(got.size() / 2);
  EXPECT_GT(decoded, std::int64_t(written.size() / 2) / 4);
  EXPECT_TRUE(d.damaged_packets() > 0 || decoded < d.frames() / 2 + 4096)
      << "decoded " << decoded << " of " << d.frames() << ", damage " << d.damaged_packets();
  EXPECT_LT(decoded, std::int64_t(written.size() / 2));
}

// Without its index (moov at the end, cut off) an M4A cannot be read at all.
TEST(AvDecoder, TruncatedM4aWithoutItsIndexIsRefused) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a"), cut = dir.file("cut.m4a");
  write_wav(wav, stereo_signal(), kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac", m4a), "");
  const std::string bytes = read_bytes(m4a);
  write_bytes(cut, bytes.substr(0, bytes.size() / 2));
  const std::string message = test::error_of([&] { AvDecoder d(cut, "cut.m4a"); });
  EXPECT_EQ(message.rfind("cut.m4a: not an audio file FFmpeg can read (", 0), 0u) << message;
}

// Garbage over a stretch of the audio data: decoding goes on past it, counts
// the damage, and keeps the length (rejected packets come out as silence).
TEST(AvDecoder, DamageInTheMiddleIsCountedAndKeepsTheLength) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a"), bad = dir.file("bad.m4a");
  const auto written = stereo_signal();
  write_wav(wav, written, kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac -b:a 192k -movflags +faststart", m4a), "");
  std::string bytes = read_bytes(m4a);
  const std::string noise = random_bytes(bytes.size() / 10, 3);
  bytes.replace(bytes.size() / 2, noise.size(), noise);
  write_bytes(bad, bytes);

  AvDecoder d(bad, "bad.m4a");
  const auto got = read_all(d, 4096);
  EXPECT_GT(d.damaged_packets(), 0);
  EXPECT_GT(d.silenced_frames(), 0);
  EXPECT_LE(d.silenced_frames(), std::int64_t(d.damaged_packets()) * 1024);  // one AAC frame per packet
  EXPECT_NEAR(double(got.size() / 2), double(written.size() / 2), 1024);
}

// All of the audio data garbage: it reads as silence, and says so.
TEST(AvDecoder, GarbageAudioDataIsAllSilencedAndCounted) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a"), bad = dir.file("bad.m4a");
  const auto written = stereo_signal();
  write_wav(wav, written, kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac -movflags +faststart", m4a), "");
  std::string bytes = read_bytes(m4a);
  const std::size_t data = bytes.find("mdat");
  ASSERT_NE(data, std::string::npos);
  bytes.replace(data + 4, bytes.size() - data - 4, random_bytes(bytes.size() - data - 4, 4));
  write_bytes(bad, bytes);

  AvDecoder d(bad, "bad.m4a");
  const auto got = read_all(d, 4096);
  EXPECT_GT(d.damaged_packets(), 50);  // of 66 packets
  EXPECT_GE(double(d.silenced_frames()), 0.8 * double(got.size() / 2));
}

// A frame bigger than the caller's span is handed out over several reads,
// in order, nothing lost.
TEST(AvDecoder, SmallAndLargeReadsGiveTheSameSamples) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), m4a = dir.file("out.m4a");
  write_wav(wav, stereo_signal(), kRate, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac", m4a), "");
  const auto one = read_all(m4a, 1), seven = read_all(m4a, 7), whole = read_all(m4a, 100000);
  ASSERT_FALSE(whole.empty());
  EXPECT_EQ(one, whole);
  EXPECT_EQ(seven, whole);
  AvDecoder d(m4a, "song.m4a");
  std::vector<float> too_small(1);  // less than one stereo frame
  EXPECT_EQ(d.read(too_small), 0u);
}

// The CLI's --jobs: decoders in parallel threads share nothing.
TEST(AvDecoder, ParallelDecodersAgree) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), webm = dir.file("out.webm");
  write_wav(wav, stereo_signal(48000), 48000, 2, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a libopus", webm), "");
  const auto serial = read_all(webm);
  std::vector<std::vector<float>> results(4);
  std::vector<std::thread> threads;
  std::vector<std::string> errors(results.size());
  for (std::size_t i = 0; i < results.size(); ++i)
    threads.emplace_back([&, i] {
      // An exception leaving a thread would end the whole test binary.
      try {
        results[i] = read_all(webm, 1000);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < results.size(); ++i) {
    EXPECT_EQ(errors[i], "");
    EXPECT_EQ(results[i], serial);
  }
}

}  // namespace
}  // namespace robodance::audio::detail
