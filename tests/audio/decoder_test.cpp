// Tests for src/audio/decoder.cpp: every format libsndfile writes reads back
// with the right header facts and samples; every bad input gives a one-line
// error that names the file.
#include "robodance/audio/decoder.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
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
  for (const char* e : {"wav", "flac", "ogg", "opus", "mp3", "aiff", "m4a", "webm", "wma"})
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
  EXPECT_EQ(test::read_bytes(err_file), "");
  EXPECT_EQ(message.rfind(path + ": not an audio file libsndfile can read (", 0), 0u) << message;
  EXPECT_EQ(message.find("does not exist"), std::string::npos) << message;
}

// A WAV cut short (its header promises 2 s, the file holds 0.5 s): a warning
// naming the file and both lengths, and the audio that is there is read.
TEST(DecoderErrors, ATruncatedWavSaysSoAndReadsWhatIsThere) {
  TempDir dir;
  const std::string full = dir.file("full.wav"), cut = dir.file("cut.wav");
  write_wav(full, test::sine(440.0, 0.5, 2.0, 8000), 8000, 1);
  const std::string bytes = test::read_bytes(full);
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
  // Under a tenth of it: refused, as a cut FLAC or MP3 is.
  test::write_bytes(cut, bytes.substr(0, 44 + 2 * 800));
  expect_error(cut, "truncated: only 0.1 s of the 2.0 s of audio the header promises can be read");
}

// The same for AIFF, whose sound data chunk says its size as a WAV's does.
TEST(DecoderErrors, AnAiffWithUnderATenthOfItsAudioIsRefused) {
  TempDir dir;
  const std::string full = dir.file("full.aiff"), cut = dir.file("cut.aiff");
  const auto x = test::sine(440.0, 0.5, 2.0, 8000);
  test::sf_write_file(full, x, 8000, 1, SF_FORMAT_AIFF | SF_FORMAT_PCM_16);
  const std::string bytes = test::read_bytes(full);
  test::write_bytes(cut, bytes.substr(0, bytes.size() - 2 * 15200));  // 0.1 s of the 2 s left
  expect_error(cut, "truncated: only 0.1 s of the 2.0 s of audio the header promises can be read");
}

// A WAV written as a stream (arecord, ffmpeg to a pipe) cannot go back to
// fill in its data size and leaves 0xFFFFFFFF there: not a promise, so a
// short recording is read whole, not refused as cut.
TEST(DecoderErrors, AStreamedWavWithAPlaceholderSizeIsReadWhole) {
  TempDir dir;
  const std::string path = dir.file("streamed.wav");
  write_wav(path, test::sine(440.0, 0.5, 0.5, 8000), 8000, 1);
  std::string bytes = test::read_bytes(path);
  const std::size_t data = bytes.find("data");
  ASSERT_NE(data, std::string::npos);
  bytes.replace(data + 4, 4, std::string(4, '\xff'));
  bytes.replace(4, 4, std::string(4, '\xff'));
  test::write_bytes(path, bytes);
  const auto samples = test::decode_all(path);
  EXPECT_EQ(samples.size(), 4000u);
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

// ---- damaged and cut files, samples out of range ----

constexpr int kRate = 44100;

// 440 Hz beeps, one every 0.5 s: every frame of a codec carries audio.
std::vector<float> beeps(double seconds) {
  std::vector<float> x = test::sine(440.0, 0.5, seconds, kRate);
  for (std::size_t n = 0; n < x.size(); ++n) x[n] *= float(std::exp(-20.0 * std::fmod(double(n) / kRate, 0.5)));
  return x;
}

// What reading a whole file gave: the frames, the warnings, the error, and
// whatever reached stderr meanwhile (libmpg123 writes there).
struct Watched {
  std::size_t frames = 0;
  std::vector<std::string> warnings;
  std::string error, stderr_text;
};
Watched read_watched(const std::string& path) {
  Watched w;
  const std::string err_file = path + ".stderr";
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ::dup2(fd, 2);
  const auto previous = util::set_warning_sink([&](std::string_view m) { w.warnings.emplace_back(m); });
  try {
    Decoder d(path);
    std::vector<float> buf;
    while (std::size_t n = d.read(buf, 4096)) w.frames += n;
  } catch (const Error& e) {
    w.error = e.what();
  }
  util::set_warning_sink(previous);
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  ::close(fd);
  w.stderr_text = test::read_bytes(err_file);
  return w;
}

bool can_write_mp3() { return test::sf_can_write(SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III, kRate, 1); }

// 3 s of beeps as libsndfile (LAME) writes an MP3: a Xing/Info tag in the
// first frame gives the exact length.
std::string mp3_bytes(const TempDir& dir, int bitrate_mode = SF_BITRATE_MODE_VARIABLE) {
  return test::write_mp3(dir.file("clean.mp3"), beeps(3.0), kRate, bitrate_mode);
}

// The tag renamed: libmpg123 then guesses the length from the file's size
// and the first frame's bitrate.
std::string without_length_tag(std::string mp3) {
  std::size_t at = mp3.find("Xing");
  if (at == std::string::npos) at = mp3.find("Info");
  if (at != std::string::npos) mp3[at + 3] = 'x';
  return mp3;
}

// 400 bytes of 0xff at a fifth and at half of an MP3: libmpg123 resyncs to a
// false frame header there and, at libsndfile's bidding, ends the stream
// (libsndfile alone reads 0.4 s and 1.4 s of the 3 s). The frames after the
// damage are decoded at their place (mpeg_damage_test.cpp), all but a few
// frames read; one warning names the file,
// and libmpg123's "[src/libmpg123/...] error:" lines stay off the terminal.
TEST(DecoderDamage, ACorruptMp3IsReadPastTheDamageWithOneWarningAndNoLibraryChatter) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  const std::string clean = mp3_bytes(dir);
  for (const double where : {0.2, 0.5}) {
    const std::string path = dir.file("damaged" + std::to_string(int(where * 10)) + ".mp3");
    std::string bad = clean;
    bad.replace(std::size_t(double(bad.size()) * where), 400, std::string(400, '\xff'));
    test::write_bytes(path, bad);
    const Watched w = read_watched(path);
    EXPECT_EQ(w.error, "");
    EXPECT_EQ(w.stderr_text, "");
    ASSERT_EQ(w.warnings.size(), 1u) << where;
    EXPECT_EQ(w.warnings[0].rfind(path + ": damaged: unreadable data from ", 0), 0u) << w.warnings[0];
    EXPECT_NE(w.warnings[0].find(" s of the 3.0 s of audio the header promises is missing or silence; analysing the rest"),
              std::string::npos) << w.warnings[0];
    EXPECT_GT(double(w.frames) / kRate, 2.8) << where;
  }
}

// Damage throughout (300 bytes zeroed in every 500 past the tag, a hole at
// nearly every frame): what decodes is a patchwork of scraps, refused rather
// than analysed.
TEST(DecoderDamage, AnMp3DamagedThroughoutIsRefused) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  std::string bad = mp3_bytes(dir);
  for (std::size_t k = 1024; k + 300 < bad.size(); k += 500) bad.replace(k, 300, std::string(300, '\0'));
  const std::string path = dir.file("ruined.mp3");
  test::write_bytes(path, bad);
  const Watched w = read_watched(path);
  EXPECT_EQ(w.error.rfind(path + ": damaged: ", 0), 0u) << w.error;
  EXPECT_NE(w.error.find(" s of the 3.0 s of audio the header promises cannot be decoded; too little is left to analyse"),
            std::string::npos) << w.error;
  EXPECT_EQ(w.stderr_text, "");
}

// Bytes flipped throughout (every 53rd) leave most frame headers whole:
// libmpg123 decodes the frames, and the timeline holds their length.
TEST(DecoderDamage, AnMp3WithBytesFlippedThroughoutKeepsItsLength) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  std::string bad = mp3_bytes(dir);
  for (std::size_t k = 1024; k < bad.size(); k += 53) bad[k] = char(~bad[k]);
  const std::string path = dir.file("flipped.mp3");
  test::write_bytes(path, bad);
  const Watched w = read_watched(path);
  EXPECT_EQ(w.error, "");
  ASSERT_EQ(w.warnings.size(), 1u);
  EXPECT_EQ(w.warnings[0].rfind(path + ": damaged: ", 0), 0u) << w.warnings[0];
  EXPECT_EQ(w.frames, std::size_t(3 * kRate));
  EXPECT_EQ(w.stderr_text, "");
}

// An MP3 cut short keeps its tag's length: the same warning as a cut WAV.
TEST(DecoderDamage, ACutMp3WithALengthTagSaysSo) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  const std::string path = dir.file("cut.mp3");
  const std::string clean = mp3_bytes(dir);
  test::write_bytes(path, clean.substr(0, clean.size() / 2));
  const Watched w = read_watched(path);
  EXPECT_EQ(w.error, "");
  ASSERT_EQ(w.warnings.size(), 1u);
  EXPECT_EQ(w.warnings[0].rfind(path + ": truncated: the header promises 3.0 s of audio, the file holds 1.", 0), 0u)
      << w.warnings[0];
  EXPECT_NEAR(double(w.frames) / kRate, 1.5, 0.3);
}

// What cannot be told. Without a length tag, libmpg123 guesses the length
// from the file's size: a constant-bitrate MP3 cut in half guesses half and
// reads as a shorter song, with no warning. A variable-bitrate one whose
// first frame is denser than the rest guesses too little, and libsndfile
// reads no further than the guess: that is said, as the file may hold more.
TEST(DecoderDamage, WithoutALengthTagACutMp3CannotBeToldButAShortGuessIsSaid) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  const std::string cbr = without_length_tag(mp3_bytes(dir, SF_BITRATE_MODE_CONSTANT));
  const std::string cut = dir.file("cut_cbr.mp3");
  test::write_bytes(cut, cbr.substr(0, cbr.size() / 2));
  const Watched c = read_watched(cut);
  EXPECT_EQ(c.error, "");
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.at(0);
  EXPECT_NEAR(double(c.frames) / kRate, 1.5, 0.1);

  const std::string vbr = dir.file("vbr.mp3");
  test::write_bytes(vbr, without_length_tag(mp3_bytes(dir)));
  const Watched v = read_watched(vbr);
  EXPECT_EQ(v.error, "");
  ASSERT_EQ(v.warnings.size(), 1u);
  EXPECT_EQ(v.warnings[0].rfind(vbr + ": no exact length (no Xing/Info tag): libsndfile stops at its guess of ", 0), 0u)
      << v.warnings[0];
  EXPECT_LT(double(v.frames) / kRate, 2.5);
}

// 3 s of beeps as FLAC, and where its audio frames start.
std::string flac_bytes(const TempDir& dir, std::size_t* audio_at) {
  const std::string path = dir.file("clean.flac");
  test::sf_write_file(path, beeps(3.0), kRate, 1, SF_FORMAT_FLAC | SF_FORMAT_PCM_16);
  const std::string b = test::read_bytes(path);
  // "fLaC", then metadata blocks: a flag byte (0x80: the last) and a 24-bit size
  std::size_t at = 4;
  for (bool last = false; !last && at + 4 <= b.size();) {
    last = (std::uint8_t(b[at]) & 0x80) != 0;
    at += 4 + (std::size_t(std::uint8_t(b[at + 1])) << 16 | std::size_t(std::uint8_t(b[at + 2])) << 8 |
               std::size_t(std::uint8_t(b[at + 3])));
  }
  *audio_at = at;
  return b;
}

// A FLAC that is nothing but its header: the WAV's error, not "digital
// silence". Cut in half: the audio that is there, and a warning.
TEST(DecoderDamage, ACutFlacIsTheSameErrorOrWarningAsACutWav) {
  TempDir dir;
  std::size_t audio_at = 0;
  const std::string clean = flac_bytes(dir, &audio_at);
  const std::string header = dir.file("header.flac");
  test::write_bytes(header, clean.substr(0, audio_at));
  expect_error(header, "truncated: the header promises audio, the file holds none");
  // Cut inside the first frame, libFLAC says it lost sync: cut or damaged, no telling which.
  test::write_bytes(header, clean.substr(0, audio_at + 10));
  expect_error(header, "truncated or damaged: the header promises audio, none of it decodes");

  const std::string half = dir.file("half.flac");
  test::write_bytes(half, clean.substr(0, clean.size() / 2));
  const Watched w = read_watched(half);
  EXPECT_EQ(w.error, "");
  ASSERT_EQ(w.warnings.size(), 1u);
  EXPECT_EQ(w.warnings[0].rfind(half + ": truncated or damaged from 1.", 0), 0u) << w.warnings[0];
  EXPECT_NE(w.warnings[0].find("of the 3.0 s of audio the header promises decodes; analysing that"), std::string::npos)
      << w.warnings[0];
  EXPECT_NEAR(double(w.frames) / kRate, 1.5, 0.2);
}

// A damaged frame in the middle of a FLAC: libFLAC skips it and libsndfile
// flags the read; the length stays whole, and that is said.
TEST(DecoderDamage, ADamagedFlacFrameIsSaid) {
  TempDir dir;
  std::size_t audio_at = 0;
  std::string bad = flac_bytes(dir, &audio_at);
  bad.replace(bad.size() / 3, 400, std::string(400, '\xff'));
  const std::string path = dir.file("damaged.flac");
  test::write_bytes(path, bad);
  const Watched w = read_watched(path);
  EXPECT_EQ(w.error, "");
  ASSERT_EQ(w.warnings.size(), 1u);
  EXPECT_EQ(w.warnings[0].rfind(path + ": damaged: the decoder skipped unreadable data from ", 0), 0u) << w.warnings[0];
  EXPECT_NE(w.warnings[0].find("(flac decoder lost sync), the length is intact"), std::string::npos) << w.warnings[0];
  EXPECT_EQ(w.frames, std::size_t(3 * kRate));
}

// An Ogg cut inside a page: libsndfile cannot find the last page's length
// and says "SF_COUNT_MAX frames", which callers sizing a buffer by it turned
// into std::bad_alloc. Length 0 ("not known"), the audio that is there, and
// a warning.
TEST(DecoderDamage, ACutOggSaysItsLengthIsUnknownAndReadsWhatIsThere) {
  if (!test::sf_can_write(SF_FORMAT_OGG | SF_FORMAT_VORBIS, kRate, 1)) GTEST_SKIP() << "no Vorbis encoder";
  TempDir dir;
  const std::string path = dir.file("cut.ogg");
  // long enough for pages of audio past the codebooks (a page holds seconds here)
  test::sf_write_file(path, beeps(10.0), kRate, 1, SF_FORMAT_OGG | SF_FORMAT_VORBIS);
  fs::resize_file(path, fs::file_size(path) * 6 / 10);
  EXPECT_EQ(Decoder(path).info().frames, 0);
  const Watched w = read_watched(path);
  EXPECT_EQ(w.error, "");
  ASSERT_EQ(w.warnings.size(), 1u);
  EXPECT_EQ(w.warnings[0].rfind(path + ": the file does not give its length (its end cut or damaged?); analysing the ", 0),
            0u) << w.warnings[0];
  EXPECT_GT(double(w.frames) / kRate, 2.0);
  const auto previous = util::set_warning_sink([](std::string_view) {});
  std::vector<float> mono;
  EXPECT_NO_THROW(mono = load_mono(path));
  util::set_warning_sink(previous);
  EXPECT_EQ(mono.size(), w.frames);
}

// Float samples are stored as given: 1e30 or 1e12 (no audio, and past what
// the spectra hold: a wrong tempo, or a non-finite spectrum) is refused with
// the file named, as NaN is. A hot float master, and the bound itself, pass.
TEST(DecoderErrors, SampleValuesFarOutsideTheAudioRangeAreRefused) {
  TempDir dir;
  const std::string path = dir.file("loud.wav");
  for (const auto& [amp, shown] : {std::pair{1e30, "1e+30"}, std::pair{1e12, "1e+12"}}) {
    write_wav(path, test::sine(441.0, amp, 0.1, kRate), kRate, 1, /*pcm16=*/false);  // peak at sample 25
    EXPECT_EQ(test::error_of([&] { load_mono(path); }),
              path + ": sample values out of range at 0.000 s (up to " + shown + "; audio is within +-1)");
  }
  for (const double amp : {8.0, kMaxSampleMagnitude}) {
    write_wav(path, test::sine(441.0, amp, 0.1, kRate), kRate, 1, /*pcm16=*/false);
    EXPECT_EQ(test::error_of([&] { load_mono(path); }), "") << amp;
  }
}

}  // namespace
}  // namespace robodance::audio
