// Tests for src/audio/decoder.cpp: every format libsndfile writes reads back
// with the right header facts and samples; every bad input gives a one-line
// error that names the file.
#include "robodance/audio/decoder.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>

#include "audio/sndfile_fixture.hpp"
#include "robodance/error.hpp"
#include "robodance/util/warning.hpp"
#include "support/test_support.hpp"

namespace robodance::audio {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

struct LosslessCase {
  const char* name;
  int format;
  const char* container;
  const char* encoding;
  double max_error;  // of the round trip (float32: none)
};

// libsndfile writes floats to 16-bit as x * 0x7FFF and reads back / 0x8000
// (the usual convention for each direction), so a 16-bit round trip is off by
// up to half a step of rounding plus |x| / 32768 of scale: 1.5 steps at |x| = 1.
constexpr double kPcm16RoundTrip = 1.5 / 32768;

class DecoderLossless : public ::testing::TestWithParam<LosslessCase> {};

// 0.25 s of a 440 Hz sine on the left and a 1 kHz one on the right: the
// decoder must keep the channels apart and every sample within one step.
TEST_P(DecoderLossless, ReadsBackWhatWasWritten) {
  const LosslessCase& c = GetParam();
  constexpr int kRate = 48000;
  TempDir dir;
  const std::string path = dir.file(std::string(c.name) + (c.format & SF_FORMAT_FLAC ? ".flac" : ".wav"));
  const auto written = test::interleave({test::sine(440.0, 0.5, 0.25, kRate), test::sine(1000.0, -0.7, 0.25, kRate)});
  test::sf_write_file(path, written, kRate, 2, c.format);

  Decoder d(path);
  EXPECT_EQ(d.info().path, path);
  EXPECT_EQ(d.info().sample_rate, kRate);
  EXPECT_EQ(d.info().channels, 2);
  EXPECT_EQ(d.info().frames, std::int64_t(written.size() / 2));
  EXPECT_NEAR(d.info().duration_s(), 0.25, 1e-9);
  EXPECT_EQ(d.info().format, c.container);
  EXPECT_EQ(d.info().encoding, c.encoding);

  std::vector<float> block, all;
  while (d.read(block, 1000) > 0) all.insert(all.end(), block.begin(), block.end());
  ASSERT_EQ(all.size(), written.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < all.size(); ++i) worst = std::max(worst, double(std::abs(all[i] - written[i])));
  EXPECT_LE(worst, c.max_error);
}

INSTANTIATE_TEST_SUITE_P(
    Formats, DecoderLossless,
    ::testing::Values(LosslessCase{"wav_u8", SF_FORMAT_WAV | SF_FORMAT_PCM_U8, "wav", "pcm_u8", 1.0 / 128},
                      LosslessCase{"wav_16", SF_FORMAT_WAV | SF_FORMAT_PCM_16, "wav", "pcm16", kPcm16RoundTrip},
                      LosslessCase{"wav_24", SF_FORMAT_WAV | SF_FORMAT_PCM_24, "wav", "pcm24", 1.0 / 8388608},
                      // float has 24 bits of mantissa: 32-bit PCM reads back to float precision
                      LosslessCase{"wav_32", SF_FORMAT_WAV | SF_FORMAT_PCM_32, "wav", "pcm32", 1e-7},
                      LosslessCase{"wav_float", SF_FORMAT_WAV | SF_FORMAT_FLOAT, "wav", "float", 0.0},
                      LosslessCase{"flac_16", SF_FORMAT_FLAC | SF_FORMAT_PCM_16, "flac", "pcm16", kPcm16RoundTrip},
                      LosslessCase{"flac_24", SF_FORMAT_FLAC | SF_FORMAT_PCM_24, "flac", "pcm24", 1.0 / 8388608}),
    [](const auto& p) { return std::string(p.param.name); });

struct LossyCase {
  const char* name;
  int format;
  int rate;
  const char* ext;
  const char* container;
  const char* encoding;
};

class DecoderLossy : public ::testing::TestWithParam<LossyCase> {};

// Header facts only; the signal through a lossy codec is checked in
// mono_stream_test.cpp, where it is measured (frequency, amplitude).
TEST_P(DecoderLossy, ReportsFormatAndLength) {
  const LossyCase& c = GetParam();
  if (!test::sf_can_write(c.format, c.rate, 2)) GTEST_SKIP() << "this libsndfile cannot write " << c.name;
  TempDir dir;
  const std::string path = dir.file(std::string("clip.") + c.ext);
  const auto written = test::interleave({test::sine(440.0, 0.5, 1.0, c.rate), test::sine(440.0, 0.5, 1.0, c.rate)});
  test::sf_write_file(path, written, c.rate, 2, c.format);

  Decoder d(path);
  EXPECT_EQ(d.info().sample_rate, c.rate);
  EXPECT_EQ(d.info().channels, 2);
  EXPECT_EQ(d.info().format, c.container);
  EXPECT_EQ(d.info().encoding, c.encoding);
  EXPECT_NEAR(d.info().duration_s(), 1.0, 0.01);  // 10 ms: gapless decoding (LAME tag, Opus pre-skip)
  std::size_t frames = 0;
  std::vector<float> block;
  while (std::size_t n = d.read(block, 4096)) frames += n;
  EXPECT_NEAR(double(frames) / c.rate, 1.0, 0.01);
}

INSTANTIATE_TEST_SUITE_P(
    Formats, DecoderLossy,
    ::testing::Values(LossyCase{"vorbis", SF_FORMAT_OGG | SF_FORMAT_VORBIS, 44100, "ogg", "ogg", "vorbis"},
                      LossyCase{"opus", SF_FORMAT_OGG | SF_FORMAT_OPUS, 48000, "opus", "ogg", "opus"},
                      LossyCase{"mp3", SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III, 44100, "mp3", "mp3", "mp3"}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(Decoder, BlockSizeDoesNotChangeTheSamples) {
  TempDir dir;
  const std::string path = dir.file("three.wav");
  const auto x = test::interleave(
      {test::sine(300.0, 0.3, 0.1, 22050), test::sine(500.0, 0.3, 0.1, 22050), test::sine(700.0, 0.3, 0.1, 22050)});
  write_wav(path, x, 22050, 3, /*pcm16=*/false);

  Decoder whole(path);
  std::vector<float> all;
  ASSERT_EQ(whole.read(all, 1'000'000), x.size() / 3);
  EXPECT_EQ(whole.read(all, 1'000'000), 0u);
  EXPECT_TRUE(all.empty());

  Decoder pieces(path);
  std::vector<float> buf(7 * 3 + 2);  // 7 frames and a bit: the bit must stay unused
  std::vector<float> joined;
  while (std::size_t n = pieces.read(std::span<float>(buf))) {
    ASSERT_LE(n, 7u);
    joined.insert(joined.end(), buf.begin(), buf.begin() + std::ptrdiff_t(n * 3));
  }
  EXPECT_EQ(pieces.read(std::span<float>(buf)), 0u);  // and stays at the end
  EXPECT_EQ(joined, x);
}

TEST(Decoder, MovesKeepTheOpenFile) {
  TempDir dir;
  const std::string path = dir.file("m.wav");
  write_wav(path, test::sine(440.0, 0.5, 0.01, 44100), 44100, 1, false);
  Decoder a(path);
  Decoder b(std::move(a));
  std::vector<float> buf;
  EXPECT_EQ(b.read(buf, 10000), 441u);
  EXPECT_EQ(b.info().frames, 441);
}

TEST(Decoder, SupportedExtensionsNameTheMusicFormats) {
  const auto ext = supported_extensions();
  for (const char* e : {"wav", "flac", "ogg", "opus", "mp3", "aiff"})
    EXPECT_NE(std::find(ext.begin(), ext.end(), e), ext.end()) << e;
  EXPECT_TRUE(std::is_sorted(ext.begin(), ext.end()));
}

// ---- bad inputs: "PATH: problem", one line ----

std::string error_of(const std::string& path) {
  try {
    Decoder d(path);
    std::vector<float> buf;
    while (d.read(buf, 4096) > 0) {
    }
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_error(const std::string& path, const std::string& problem_prefix) {
  const std::string msg = error_of(path);
  EXPECT_EQ(msg.rfind(path + ": " + problem_prefix, 0), 0u) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

TEST(DecoderErrors, MissingFile) {
  TempDir dir;
  expect_error(dir.file("nothing.wav"), "no such file");
}

TEST(DecoderErrors, Directory) {
  TempDir dir;
  expect_error(dir.path().string(), "is a directory");
}

TEST(DecoderErrors, ZeroLengthFile) {
  TempDir dir;
  test::write_bytes(dir.file("empty.wav"), "");
  expect_error(dir.file("empty.wav"), "empty file");
}

TEST(DecoderErrors, TextRenamedWav) {
  TempDir dir;
  test::write_bytes(dir.file("notes.wav"), "These are my notes, not a song.\nSecond line.\n");
  expect_error(dir.file("notes.wav"), "not an audio file libsndfile can read (");
  EXPECT_NE(error_of(dir.file("notes.wav")).find("Format not recognised"), std::string::npos);
}

TEST(DecoderErrors, RandomBytes) {
  TempDir dir;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const std::string path = dir.file("noise" + std::to_string(seed) + ".mp3");
    test::write_bytes(path, test::random_bytes(50000, seed));
    expect_error(path, "not an audio file libsndfile can read (");
  }
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Whatever libmpg123 says while libsndfile probes a file that is not MP3
// ("Note: Illegal Audio-MPEG-Header ...") stays off the terminal, and the
// reason given is not libsndfile's "File does not exist".
TEST(DecoderErrors, AFakeMp3IsOneLineOfOursAndNoLibraryChatter) {
  TempDir dir;
  const std::string path = dir.file("song.mp3");
  test::write_bytes(path, "hello, this is text and not an mp3 at all\n");
  const std::string err_file = dir.file("stderr.txt");
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ::dup2(fd, 2);
  const std::string message = error_of(path);
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  ::close(fd);
  EXPECT_EQ(read_all(err_file), "");
  EXPECT_EQ(message.rfind(path + ": not an audio file libsndfile can read (", 0), 0u) << message;
  EXPECT_EQ(message.find("does not exist"), std::string::npos) << message;
}

// A WAV cut short (its header promises 2 s, the file holds 0.5 s): a warning
// naming the file and both lengths, and the audio that is there is read.
TEST(DecoderErrors, ATruncatedWavSaysSoAndReadsWhatIsThere) {
  TempDir dir;
  const std::string full = dir.file("full.wav"), cut = dir.file("cut.wav");
  write_wav(full, test::sine(440.0, 0.5, 2.0, 8000), 8000, 1);
  const std::string bytes = read_all(full);
  test::write_bytes(cut, bytes.substr(0, 44 + 2 * 4000));  // 16-bit mono: 0.5 s of samples
  std::vector<std::string> warnings;
  const auto previous = util::set_warning_sink([&](std::string_view w) { warnings.emplace_back(w); });
  std::size_t frames = 0;
  {
    Decoder d(cut);
    std::vector<float> buf;
    for (std::size_t n; (n = d.read(buf, 1024)) > 0;) frames += n;
  }
  util::set_warning_sink(previous);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find(cut + ": truncated: the header promises 2.0 s of audio, the file holds 0.5 s"),
            std::string::npos) << warnings[0];
  EXPECT_EQ(frames, 4000u);
  // Nothing but the header: an error, not an empty analysis.
  test::write_bytes(cut, bytes.substr(0, 44));
  expect_error(cut, "truncated: the header promises audio, the file holds none");
}

TEST(DecoderErrors, HeaderWithoutFrames) {
  TempDir dir;
  write_wav(dir.file("silent.wav"), {}, 44100, 2);
  expect_error(dir.file("silent.wav"), "no audio frames");
}

TEST(DecoderErrors, SampleRateOutOfRange) {
  TempDir dir;
  write_wav(dir.file("four_hz.wav"), test::sine(1.0, 0.5, 10.0, 4), 4, 1);
  expect_error(dir.file("four_hz.wav"), "sample rate 4 Hz is outside 8..192 kHz");
  write_wav(dir.file("fast.wav"), std::vector<float>(1000, 0.1f), 384000, 1);
  expect_error(dir.file("fast.wav"), "sample rate 384000 Hz is outside 8..192 kHz");
}

// A WAV whose data chunk was cut short (an interrupted download): libsndfile
// trusts the file length, so the frames that are there read, and no more.
TEST(DecoderErrors, TruncatedWavReadsWhatIsThere) {
  TempDir dir;
  const std::string path = dir.file("cut.wav");
  write_wav(path, test::sine(440.0, 0.5, 1.0, 44100), 44100, 1);
  const auto full = fs::file_size(path);
  fs::resize_file(path, full / 2 + 1);  // odd: the last 16-bit sample is cut in half too
  std::size_t frames = 0;
  try {
    Decoder d(path);
    std::vector<float> buf;
    while (std::size_t n = d.read(buf, 4096)) frames += n;
  } catch (const Error& e) {
    // also acceptable, if it names the file
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
    return;
  }
  EXPECT_NEAR(double(frames), 22050.0, 50.0);
}

// A RIFF/WAVE file from its chunks, each an id and a body; `size_of` gives a
// chunk a declared size other than its body's (the fault under test).
struct Chunk {
  std::string id, body;
  std::optional<std::uint32_t> size_of = std::nullopt;
};
std::string le32(std::uint32_t v) { return {char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; }
std::string chunks(const std::vector<Chunk>& cs) {
  std::string out;
  for (const Chunk& c : cs) {
    out += c.id + le32(c.size_of.value_or(std::uint32_t(c.body.size()))) + c.body;
    if (c.body.size() % 2) out += '\0';
  }
  return out;
}
std::string riff_wave(const std::vector<Chunk>& cs) {
  const std::string body = "WAVE" + chunks(cs);
  return "RIFF" + le32(std::uint32_t(body.size())) + body;
}
// fmt: PCM, mono, 8 kHz, 16-bit; data: `frames` samples of a ramp.
const std::string kFmt = std::string("\x01\x00\x01\x00", 4) + le32(8000) + le32(16000) + std::string("\x02\x00\x10\x00", 4);
std::string pcm16(int frames) {
  std::string d;
  for (int k = 0; k < frames; ++k) d += {char(k * 37), char((k * 37) >> 8)};
  return d;
}

// libsndfile's sf_open loops for ever on a LIST entry whose size is near
// 2^32 (its issue #1118; the fuzzer's file is in fuzz/regressions): refused
// before it gets there, with the chunk named.
TEST(DecoderErrors, ALIstEntryPastTheEndOfTheFileIsRefusedBeforeLibsndfileLoopsOnIt) {
  TempDir dir;
  const std::string path = dir.file("loops.wav");
  test::write_bytes(path, riff_wave({{"fmt ", kFmt},
                                     {"LIST", "INFO" + chunks({{"ISFT", "robodance", 0xffffffffu}})},
                                     {"data", pcm16(800)}}));
  expect_error(path,
               "malformed WAV: the LIST chunk at byte 36 has a 'ISFT' entry of 4294967295 bytes at byte 48, past the "
               "end of the file (");
  // An entry the size of the file from there on is still one too many bytes.
  const std::uint32_t left = std::uint32_t(12 + 24 + 8 + 4 + 8 + 10 + 8 + 1600 - 56);
  test::write_bytes(path, riff_wave({{"fmt ", kFmt},
                                     {"LIST", "INFO" + chunks({{"ISFT", "robodance", left + 1}})},
                                     {"data", pcm16(800)}}));
  expect_error(path, "malformed WAV: the LIST chunk at byte 36 has a 'ISFT' entry of");
}

// What real files have passes the check: tags before or after the audio, an
// entry whose size is wrong but inside the file (libsndfile copes), a LIST
// that claims more than the file holds, and a cut data chunk.
TEST(Decoder, TagsAndOddButPossibleListsStillRead) {
  TempDir dir;
  const std::string info = "INFO" + chunks({{"INAM", "a song"}, {"IART", "a band"}});
  const std::vector<std::string> files = {
      riff_wave({{"fmt ", kFmt}, {"LIST", info}, {"data", pcm16(800)}}),
      riff_wave({{"fmt ", kFmt}, {"data", pcm16(800)}, {"LIST", info}}),
      riff_wave({{"fmt ", kFmt}, {"LIST", "INFO" + chunks({{"INAM", "a song", 40}})}, {"data", pcm16(800)}}),
      riff_wave({{"fmt ", kFmt}, {"data", pcm16(800)}, {"LIST", info, 5000}}),
  };
  for (std::size_t k = 0; k < files.size(); ++k) {
    const std::string path = dir.file("tags" + std::to_string(k) + ".wav");
    test::write_bytes(path, files[k]);
    Decoder d(path);
    std::vector<float> buf;
    std::size_t frames = 0;
    while (std::size_t n = d.read(buf, 4096)) frames += n;
    EXPECT_EQ(frames, 800u) << "file " << k;
  }
}

TEST(DecoderErrors, UnreadableFile) {
  TempDir dir;
  const std::string path = dir.file("locked.wav");
  write_wav(path, test::sine(440.0, 0.5, 0.01, 44100), 44100, 1);
  fs::permissions(path, fs::perms::none);
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
    GTEST_SKIP() << "running with permission to read anything (root?)";
  }
  expect_error(path, "cannot open (Permission denied)");
}

}  // namespace
}  // namespace robodance::audio
