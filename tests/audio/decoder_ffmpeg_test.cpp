// The Decoder reads what libsndfile cannot through FFmpeg (av_decoder.hpp):
// an M4A is music like a WAV, from a file or a pipe, and what is not audio
// keeps libsndfile's message. AvDecoder's own cases are av_decoder_test.cpp.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "audio/sndfile_fixture.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/util/warning.hpp"
#include "support/test_support.hpp"

namespace robodance {
namespace {

constexpr int kRate = 44100;

std::string q(const std::string& s) { return "'" + s + "'"; }

// The warnings said while it lives; the sink before it is put back however
// the test leaves (an ASSERT returns early).
struct Warnings {
  std::vector<std::string> said;
  util::WarningSink previous = util::set_warning_sink([this](std::string_view w) { said.emplace_back(w); });
  ~Warnings() { util::set_warning_sink(previous); }
};



// 3 s of stereo music-like signal: a sine left, a click track right.
std::string write_source(const test::TempDir& d) {
  const std::string wav = d.file("source.wav");
  audio::write_wav(wav, test::interleave({test::sine(440.0, 0.5, 3.0, kRate), test::click_track(120.0, 3.0, kRate, 0.25)}),
                   kRate, 2, true);
  return wav;
}

TEST(DecoderFfmpeg, AnAlacM4aReadsAsTheWavItWasMadeFrom) {
  REQUIRE_FFMPEG();
  test::TempDir d;
  const std::string wav = write_source(d), m4a = d.file("song.m4a");
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a alac", m4a), "");
  audio::Info info;
  const auto got = test::decode_all(m4a, &info);
  EXPECT_EQ(got, test::decode_all(wav));  // lossless: bit for bit
  EXPECT_EQ(info.format, "m4a");
  EXPECT_EQ(info.encoding, "alac");
  EXPECT_EQ(info.sample_rate, kRate);
  EXPECT_EQ(info.channels, 2);
  EXPECT_EQ(info.frames, 3 * kRate);
  EXPECT_EQ(info.path, m4a);
  // and the analysis stream takes it like any file
  EXPECT_EQ(audio::load_mono(m4a, kRate), audio::load_mono(wav, kRate));
}

// ffmpeg writes an M4A's index (moov) after the audio: a reader must seek to
// it, which the spool makes possible on a pipe.
TEST(DecoderFfmpeg, AnM4aOnAPipeReadsAsTheFile) {
  REQUIRE_FFMPEG();
  test::TempDir d;
  const std::string wav = write_source(d), m4a = d.file("song.m4a"), fifo = d.file("music.fifo");
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac -b:a 128k", m4a), "");
  const std::string bytes = test::read_bytes(m4a);
  ASSERT_GT(bytes.find("moov"), bytes.find("mdat"));  // the index at the end
  const auto want = test::decode_all(m4a);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  test::FifoWriter writer(fifo, bytes);
  audio::Info info;
  std::vector<float> got;
  const std::string error = test::error_of([&] { got = test::decode_all(fifo, &info); });
  EXPECT_EQ(error, "");
  EXPECT_EQ(got, want);
  EXPECT_EQ(info.format, "m4a");
  EXPECT_EQ(info.encoding, "aac");
}

TEST(DecoderFfmpeg, AVideosAudioIsTheMusicAndAVideoWithoutAudioSaysSo) {
  REQUIRE_FFMPEG();
  test::TempDir d;
  const std::string wav = write_source(d), with = d.file("clip.mp4"), without = d.file("silent.mp4");
  const auto r = test::run_command("ffmpeg -loglevel error -nostdin -y -f lavfi -i testsrc=duration=3:size=160x120 -i " +
                                   q(wav) + " -shortest -c:v mpeg4 -c:a aac " + q(with));
  ASSERT_EQ(r.status, 0) << r.err;
  audio::Info info;
  const auto got = test::decode_all(with, &info);
  EXPECT_EQ(info.channels, 2);
  EXPECT_NEAR(double(got.size()) / 2 / kRate, 3.0, 0.05);
  ASSERT_EQ(test::run_command("ffmpeg -loglevel error -nostdin -y -f lavfi -i testsrc=duration=1:size=160x120 -c:v mpeg4 " +
                              q(without)).status, 0);
  EXPECT_EQ(test::error_of([&] { audio::Decoder dec(without); }), without + ": no audio stream");
}

// What neither reads keeps the message it had: FFmpeg is asked only when its
// probe recognises a container it may read.
TEST(DecoderFfmpeg, WhatIsNotAudioKeepsLibsndfilesMessage) {
  test::TempDir d;
  const std::string text = d.file("notes.m4a"), noise = d.file("noise.webm");
  test::write_bytes(text, "these are not the songs you are looking for\n");
  test::write_bytes(noise, test::random_bytes(100000, 11));
  for (const std::string& f : {text, noise})
    EXPECT_EQ(test::error_of([&] { audio::Decoder dec(f); }),
              f + ": not an audio file libsndfile can read (Format not recognised.)");
}

TEST(DecoderFfmpeg, AnM4aCutInHalfSaysSoAndReadsWhatIsThere) {
  REQUIRE_FFMPEG();
  test::TempDir d;
  const std::string wav = write_source(d), m4a = d.file("song.m4a"), cut = d.file("cut.m4a");
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a aac -movflags +faststart", m4a), "");
  const std::string bytes = test::read_bytes(m4a);
  test::write_bytes(cut, bytes.substr(0, bytes.size() / 2));
  Warnings w;
  std::vector<float> got;
  const std::string error = test::error_of([&] { got = test::decode_all(cut); });
  const auto& warnings = w.said;
  EXPECT_EQ(error, "");
  EXPECT_GT(got.size(), std::size_t(kRate));  // about half of the 3 s
  EXPECT_LT(got.size(), std::size_t(3 * kRate * 2));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].rfind(cut + ": ", 0), 0u) << warnings[0];
  EXPECT_TRUE(warnings[0].find("truncated") != std::string::npos || warnings[0].find("damaged") != std::string::npos)
      << warnings[0];
}

// An encoder drops or pads up to a packet at the end (WMA at 8 kHz: 512
// frames, 64 ms, beyond a WAV's 50 ms tolerance): not a cut file.
TEST(DecoderFfmpeg, AnEncodersLastPacketIsNotATruncation) {
  REQUIRE_FFMPEG();
  test::TempDir d;
  const std::string wav = d.file("tone.wav"), wma = d.file("tone.wma"), webm = d.file("song.webm"),
                    cut = d.file("cut.webm");
  audio::write_wav(wav, test::sine(440.0, 0.5, 0.5, 8000), 8000, 1, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a wmav2 -b:a 32k", wma), "");
  Warnings w;
  const auto& warnings = w.said;
  audio::Info info;
  const auto got = test::decode_all(wma, &info);
  EXPECT_LT(got.size(), std::size_t(info.frames));  // it is short: the case this is about
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  // while a WebM cut to 40 % is said to be short
  ASSERT_EQ(test::ffmpeg_convert(write_source(d), "-c:a libopus", webm), "");
  const std::string bytes = test::read_bytes(webm);
  test::write_bytes(cut, bytes.substr(0, bytes.size() * 2 / 5));
  const auto part = test::decode_all(cut);
  EXPECT_LT(part.size(), std::size_t(2 * 48000 * 2));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].rfind(cut + ": truncated: the file promises 3.0 s of audio, ", 0), 0u) << warnings[0];
}

// Garbage over 30 % of a WebM's bytes: the demuxer resumes seconds later, and
// the hole comes out as silence, so the clicks after it keep their times.
TEST(DecoderFfmpeg, AHoleInAWebmIsSilenceAndWhatFollowsKeepsItsTime) {
  REQUIRE_FFMPEG();
  test::TempDir d;
  const std::string wav = d.file("clicks.wav"), webm = d.file("clicks.webm"), holed = d.file("holed.webm");
  const auto clicks = test::click_track(120.0, 20.0, 48000, 0.0);
  audio::write_wav(wav, clicks, 48000, 1, true);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a libopus -b:a 64k", webm), "");
  std::string bytes = test::read_bytes(webm);
  const std::string garbage = test::random_bytes(bytes.size() * 3 / 10, 5);
  bytes.replace(bytes.size() / 10, garbage.size(), garbage);
  test::write_bytes(holed, bytes);
  Warnings w;
  audio::Info info;
  const auto got = test::decode_all(holed, &info);
  ASSERT_EQ(info.channels, 1);
  EXPECT_NEAR(double(got.size()) / 48000, 20.0, 0.5);
  ASSERT_EQ(w.said.size(), 1u);
  EXPECT_EQ(w.said[0].rfind(holed + ": damaged: the decoder skipped unreadable data (", 0), 0u) << w.said[0];
  // The clicks of the last 4 s (every 0.5 s) begin where they were put.
  int found = 0;
  for (double t = 16.0; t < 19.9; t += 0.5) {
    const long at = std::lround(t * 48000);
    long first = -1;
    for (long n = at - 960; n < at + 960 && first < 0; ++n)  // +-20 ms
      if (n >= 0 && std::size_t(n) < got.size() && std::abs(got[std::size_t(n)]) > 0.2f) first = n;
    if (first >= 0 && std::abs(first - at) <= 96) ++found;  // within 2 ms (the codec's pre-echo is far quieter)
  }
  EXPECT_EQ(found, 8);
}

}  // namespace
}  // namespace robodance
