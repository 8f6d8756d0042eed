// Tests for audio/mpeg_frames.cpp and the decoder's use of it: an MP3
// damaged in the middle keeps its timeline, so the beats after the damage
// keep their times.
#include <sndfile.h>

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "audio/sndfile_fixture.hpp"
#include "mpeg_frames.hpp"
#include "robodance/util/warning.hpp"
#include "support/test_support.hpp"

namespace robodance::audio {
namespace {
using test::TempDir;

constexpr int kRate = 44100;
constexpr double kSeconds = 12.0;
constexpr double kClickEvery = 0.5;

bool can_write_mp3() {
  return test::sf_can_write(SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III, kRate, 1);
}

// A 2 kHz burst of 10 ms every half second, from 0.25 s: an onset is the
// first sample above a fifth of the burst's height.
std::vector<float> clicks() {
  std::vector<float> x(std::size_t(kSeconds * kRate), 0.0f);
  for (double t = 0.25; t < kSeconds; t += kClickEvery)
    for (int i = 0; i < kRate / 100; ++i)
      x[std::size_t(t * kRate) + std::size_t(i)] = float(0.8 * std::sin(2 * M_PI * 2000.0 * i / kRate));
  return x;
}

// The onset near each click time, in samples; -1 where none is.
std::vector<long> onsets(const std::vector<float>& x) {
  std::vector<long> out;
  for (double t = 0.25; t < kSeconds; t += kClickEvery) {
    long found = -1;
    const long from = std::max(0L, long((t - 0.2) * kRate)), to = std::min(long(x.size()), long((t + 0.2) * kRate));
    for (long i = from; i < to; ++i)
      if (std::abs(x[std::size_t(i)]) > 0.16f) {
        found = i;
        break;
      }
    out.push_back(found);
  }
  return out;
}

// The clicks as libsndfile (LAME) writes an MP3, with its Xing/Info and LAME tags.
std::string clicks_mp3(const TempDir& dir, int bitrate_mode) {
  const std::string path = dir.file("clean.mp3");
  SF_INFO info{};
  info.samplerate = kRate;
  info.channels = 1;
  info.format = SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!f) throw std::runtime_error(path + ": " + sf_strerror(nullptr));
  sf_command(f, SFC_SET_BITRATE_MODE, &bitrate_mode, sizeof bitrate_mode);
  const auto x = clicks();
  sf_writef_float(f, x.data(), sf_count_t(x.size()));
  sf_close(f);
  return test::read_bytes(path);
}

std::optional<detail::MpegMap> map_of(const std::string& bytes) {
  const detail::ReadAt read_at = [&](std::uint64_t offset, std::span<std::uint8_t> out) {
    if (offset >= bytes.size()) return std::size_t(0);
    const std::size_t n = std::min(out.size(), std::size_t(bytes.size() - offset));
    std::copy_n(bytes.data() + offset, n, out.data());
    return n;
  };
  return detail::mpeg_map(read_at, bytes.size());
}

std::int64_t frames_in(const detail::MpegMap& map) {
  std::int64_t n = 0;
  for (const auto& r : map.runs) n += r.frames;
  return n;
}

struct Decoded {
  std::vector<float> samples;
  std::vector<std::string> warnings;
};

Decoded decode_watched(const std::string& path) {
  Decoded d;
  const auto previous = util::set_warning_sink([&](std::string_view m) { d.warnings.emplace_back(m); });
  d.samples = test::decode_all(path);
  util::set_warning_sink(previous);
  return d;
}

class MpegDamage : public ::testing::TestWithParam<int> {};

// The clean file: one run, every frame the tag counts, the LAME tag's delay.
TEST_P(MpegDamage, ACleanMp3IsOneRunOfTheTaggedFrames) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  const std::string mp3 = clicks_mp3(dir, GetParam());
  const auto map = map_of(mp3);
  ASSERT_TRUE(map);
  ASSERT_EQ(map->runs.size(), 1u);
  EXPECT_EQ(map->samples_per_frame, 1152);
  EXPECT_EQ(map->sample_rate, kRate);
  EXPECT_GT(map->start_trim, 529);  // the encoder's delay and the decoder's
  // as many frames as the decoder's samples need, with the trims
  const auto samples = test::decode_all(dir.file("clean.mp3"));
  const std::int64_t frames = frames_in(*map);
  EXPECT_GE(frames * 1152, std::int64_t(samples.size()) + map->start_trim);
  EXPECT_LT(frames * 1152 - 1152, std::int64_t(samples.size()) + map->start_trim);
}

// Bytes written over in the middle (zeros, or noise that holds false frame
// syncs): the decoder's timeline keeps the stretch as silence, so every
// click after it is where it was in the clean file, and the length is whole.
TEST_P(MpegDamage, ClicksAfterAHoleKeepTheirTimes) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  const std::string clean = clicks_mp3(dir, GetParam());
  const auto truth = onsets(test::decode_all(dir.file("clean.mp3")));
  const std::size_t clean_frames = test::decode_all(dir.file("clean.mp3")).size();
  for (const bool noise : {false, true}) {
    std::string bad = clean;
    const std::size_t at = bad.size() / 2, n = bad.size() / 12;  // 1 s of the 12
    bad.replace(at, n, noise ? test::random_bytes(n, 7) : std::string(n, '\0'));
    const std::string path = dir.file(noise ? "noise.mp3" : "zeros.mp3");
    test::write_bytes(path, bad);

    const auto map = map_of(bad);
    ASSERT_TRUE(map);
    EXPECT_EQ(map->runs.size(), 2u) << path;
    const auto d = decode_watched(path);
    EXPECT_EQ(d.samples.size(), clean_frames) << path;
    ASSERT_EQ(d.warnings.size(), 1u) << path;
    EXPECT_NE(d.warnings[0].find(": damaged: unreadable data from "), std::string::npos) << d.warnings[0];
    const auto got = onsets(d.samples);
    int after = 0, missing = 0;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const double t = 0.25 + kClickEvery * double(k);
      if (t < kSeconds * 0.5 - 0.1) {
        EXPECT_NEAR(got[k], truth[k], 0.002 * kRate) << path << ": click at " << t << " s, before the damage";
      } else if (t > kSeconds * 0.5 + 1.6) {  // past the hole (a frame's reservoir either side)
        ++after;
        EXPECT_NEAR(got[k], truth[k], 0.002 * kRate) << path << ": click at " << t << " s, after the damage";
      } else {
        missing += got[k] < 0;
      }
    }
    EXPECT_GE(after, 8);
    EXPECT_GE(missing, 1) << path << ": the damaged second has no clicks";
  }
}

// Bytes lost (not written over) cannot be told from a file cut at its end:
// both are shorter than the tag says. The frames the tag counts beyond
// those found are put at the end, not in the hole, and the warning says
// how much is missing.
TEST_P(MpegDamage, BytesLostInTheMiddleAreCountedAtTheEnd) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  std::string bad = clicks_mp3(dir, GetParam());
  bad.erase(bad.size() / 2, bad.size() / 12);
  const auto map = map_of(bad);
  ASSERT_TRUE(map);
  ASSERT_EQ(map->runs.size(), 2u);
  // the hole is the few bytes of the frame cut through: at most a frame or two
  EXPECT_LE(map->runs[1].first_frame - (map->runs[0].first_frame + map->runs[0].frames), 2);
}

// A tag is the file's word, not proof: one claiming 2^31 frames does not
// put them in a hole of a few hundred bytes (found by fuzzing: hours of
// silence to decode).
TEST_P(MpegDamage, AHoleHoldsNoMoreFramesThanItsBytesCould) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  std::string bad = clicks_mp3(dir, GetParam());
  std::size_t tag = bad.find("Info");
  if (tag == std::string::npos) tag = bad.find("Xing");
  ASSERT_NE(tag, std::string::npos);
  ASSERT_TRUE(bad[tag + 7] & 1) << "no frame count";
  bad.replace(tag + 8, 4, std::string("\x7f\xff\xff\xff", 4));
  const std::size_t hole = 600;
  bad.replace(bad.size() / 2, hole, std::string(hole, '\0'));
  const auto map = map_of(bad);
  ASSERT_TRUE(map);
  ASSERT_EQ(map->runs.size(), 2u);
  const std::int64_t missing = map->runs[1].first_frame - (map->runs[0].first_frame + map->runs[0].frames);
  EXPECT_GE(missing, 1);
  // The hole runs from the last whole frame to the next (up to 1044 bytes
  // each at 320 kbit/s), and no frame at 44.1 kHz is under 104 bytes.
  EXPECT_LE(missing, std::int64_t((hole + 2 * 1044) / 104 + 1));
}

// A cut file has no hole: one run, shorter than its tag.
TEST_P(MpegDamage, ACutMp3IsOneRun) {
  if (!can_write_mp3()) GTEST_SKIP() << "this libsndfile cannot write MP3";
  TempDir dir;
  const std::string clean = clicks_mp3(dir, GetParam());
  const auto whole = map_of(clean);
  const auto cut = map_of(clean.substr(0, clean.size() / 2));
  ASSERT_TRUE(whole && cut);
  EXPECT_EQ(cut->runs.size(), 1u);
  EXPECT_LT(frames_in(*cut), frames_in(*whole) * 6 / 10);
}

INSTANTIATE_TEST_SUITE_P(Bitrates, MpegDamage,
                         ::testing::Values(SF_BITRATE_MODE_CONSTANT, SF_BITRATE_MODE_VARIABLE),
                         [](const auto& p) { return p.param == SF_BITRATE_MODE_CONSTANT ? "cbr" : "vbr"; });

// What is not MPEG audio has no map.
TEST(MpegMap, TextAndNoiseHaveNone) {
  EXPECT_FALSE(map_of("just some text, not an MP3 at all\n"));
  EXPECT_FALSE(map_of(test::random_bytes(1 << 16, 3)));
  EXPECT_FALSE(map_of(""));
}

}  // namespace
}  // namespace robodance::audio
