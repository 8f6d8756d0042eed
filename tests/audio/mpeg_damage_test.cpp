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
#include "robodance/audio/decoder.hpp"
#include "robodance/audio/synth.hpp"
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
std::vector<long> onsets(const std::vector<float>& x, int rate = kRate) {
  std::vector<long> out;
  for (double t = 0.25; t < kSeconds; t += kClickEvery) {
    long found = -1;
    const long from = std::max(0L, long((t - 0.2) * rate)), to = std::min(long(x.size()), long((t + 0.2) * rate));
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
  return test::write_mp3(dir.file("clean.mp3"), clicks(), kRate, bitrate_mode);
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

// Read `block` frames at a time: a frame's worth puts a read's end on every
// frame boundary, where a run may end.
Decoded decode_watched(const std::string& path, std::size_t block = 4096) {
  Decoded d;
  const auto previous = util::set_warning_sink([&](std::string_view m) { d.warnings.emplace_back(m); });
  Decoder dec(path);
  std::vector<float> got;
  while (dec.read(got, block) > 0) d.samples.insert(d.samples.end(), got.begin(), got.end());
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

// MP3s as other encoders and settings make them (ffmpeg's LAME): a file
// without a Xing tag, MPEG-2.5 at 8 kHz, tags damaged or wrong, damage right
// after the tag, a hole that starts where a read of the decoder ends.
struct Encoded {
  std::string clean_path, bytes;
  int rate = kRate;
};

Encoded encode(const TempDir& dir, const std::string& name, const std::string& options, int rate = kRate) {
  const std::string wav = dir.file(name + ".wav"), mp3 = dir.file(name + ".mp3");
  test::sf_write_file(wav, clicks(), kRate, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const std::string said = test::ffmpeg_convert(wav, options, mp3);
  if (!said.empty()) throw std::runtime_error(said);
  return {mp3, test::read_bytes(mp3), rate};
}

// The byte offset of audio frame k (0: the first after any tag frame).
std::size_t frame_at(const std::string& bytes, std::int64_t k) {
  const auto map = map_of(bytes);
  if (!map) throw std::runtime_error("no map");
  std::size_t o = std::size_t(map->runs.front().begin);
  for (; k > 0; --k) o += std::size_t(detail::mpeg_frame_bytes(reinterpret_cast<const std::uint8_t*>(bytes.data() + o)));
  return o;
}

std::size_t info_at(const std::string& bytes) {
  std::size_t at = bytes.find("Info");
  if (at == std::string::npos) at = bytes.find("Xing");
  if (at == std::string::npos) throw std::runtime_error("no Info tag");
  return at;
}

// Every click after `after_s` where the clean file has it, and the length
// the clean file has (when `same_length`). The frames just after a hole
// lose the bits they borrow from the frames before (Layer III's reservoir,
// up to 511 bytes: 0.25 s at 16 kbit/s), so `after_s` leaves those out.
void expect_clicks_kept(const TempDir& dir, const Encoded& e, const std::string& bad, const std::string& name,
                        double after_s, bool same_length = true, std::size_t block = 4096) {
  const std::string path = dir.file(name + ".mp3");
  test::write_bytes(path, bad);
  const auto clean = test::decode_all(e.clean_path);
  const auto d = decode_watched(path, block);
  if (same_length) {
    EXPECT_EQ(d.samples.size(), clean.size()) << name;
  }
  const auto truth = onsets(clean, e.rate), got = onsets(d.samples, e.rate);
  int compared = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const double t = 0.25 + kClickEvery * double(k);
    if (t < after_s || truth[k] < 0) continue;
    ++compared;
    EXPECT_NEAR(got[k], truth[k], 0.002 * e.rate) << name << ": click at " << t << " s";
  }
  EXPECT_GE(compared, 4) << name;
}

// After a hole the decoder gives the clean file's samples again, at the
// same places, from a few frames on (the bit reservoir).
void expect_samples_kept_after(const std::string& clean_path, const std::string& bad_path, std::int64_t from_sample,
                               std::size_t block, const std::string& name) {
  const auto clean = test::decode_all(clean_path);
  const auto bad = decode_watched(bad_path, block).samples;
  ASSERT_EQ(bad.size(), clean.size()) << name;
  double worst = 0;
  for (std::size_t i = std::size_t(from_sample); i < clean.size(); ++i)
    worst = std::max(worst, double(std::abs(bad[i] - clean[i])));
  EXPECT_LT(worst, 1e-4) << name << ": the samples after the hole are not the clean file's";
}

TEST(MpegDamage, AHoleWhereADecoderReadEndsKeepsTheTimeline) {
  REQUIRE_FFMPEG();
  TempDir dir;
  // Music, and no Xing tag: no start trim, so a run's end is a multiple of
  // 1152 samples, where a read of 1152 frames, or of 8192 at frame 576,
  // ends; libmpg123 goes on past the hole in the same read.
  const auto music = synth_track({.bpm = 120, .duration_s = 30, .seed = 1});
  const std::string wav = dir.file("music.wav"), clean = dir.file("music.mp3");
  test::sf_write_file(wav, music.samples, music.sample_rate, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-b:a 128k -write_xing 0", clean), "");
  const std::string bytes = test::read_bytes(clean);
  ASSERT_EQ(map_of(bytes)->start_trim, 0);
  for (const std::int64_t frame : {576, 577, 512}) {
    std::string bad = bytes;
    bad.replace(frame_at(bad, frame), 3000, std::string(3000, '\0'));
    const std::string path = dir.file("hole_at_" + std::to_string(frame) + ".mp3");
    test::write_bytes(path, bad);
    for (const std::size_t block : {std::size_t(1152), std::size_t(8192)})
      expect_samples_kept_after(clean, path, (frame + 12) * 1152, block,
                                path + " read by " + std::to_string(block));
  }
}

TEST(MpegDamage, TheStartTrimIsLibmpg123s) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const Encoded e = encode(dir, "low", "-ar 8000 -b:a 16k", 8000);
  EXPECT_EQ(map_of(e.bytes)->samples_per_frame, 576);
  // An Info tag without a LAME extension: libmpg123 trims its own 529.
  {
    Encoded plain = e;
    const std::size_t lame = info_at(plain.bytes) + 8 + 4 + 4 + 100 + 4;
    plain.bytes.replace(lame, 36, std::string(36, '\0'));
    plain.clean_path = dir.file("low_nolame_clean.mp3");
    test::write_bytes(plain.clean_path, plain.bytes);
    EXPECT_EQ(map_of(plain.bytes)->start_trim, 529);
    std::string bad = plain.bytes;
    bad.replace(bad.size() / 2, bad.size() / 20, std::string(bad.size() / 20, '\0'));
    expect_clicks_kept(dir, plain, bad, "low_nolame", 7.0);
  }
  // A Xing tag that does not count the frames, with a LAME extension:
  // libmpg123 trims nothing.
  {
    Encoded uncounted = e;
    std::string& b = uncounted.bytes;
    const std::size_t i = info_at(b);
    b[i + 7] = char(b[i + 7] & ~1);
    b.erase(i + 8, 4);
    b.insert(i + 8 + 4 + 100 + 4 + 36, std::string(4, '\0'));  // the frame keeps its length
    uncounted.clean_path = dir.file("low_nocount_clean.mp3");
    test::write_bytes(uncounted.clean_path, b);
    EXPECT_EQ(map_of(b)->start_trim, 0);
    std::string bad = b;
    bad.replace(bad.size() / 2, bad.size() / 20, std::string(bad.size() / 20, '\0'));
    expect_clicks_kept(dir, uncounted, bad, "low_nocount", 7.0, false);
  }
}

// A tag that counts more frames than the bytes could hold, or fewer than
// were found: the holes go by their bytes. (libsndfile ends the file where
// the count says, hole or not: the same file undamaged is the reference.)
TEST(MpegDamage, AWrongFrameCountDoesNotMoveTheTimeline) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const Encoded e = encode(dir, "cbr", "-b:a 128k");
  const std::int64_t frames = frames_in(*map_of(e.bytes));
  for (const std::int64_t count : {frames * 5 / 4, frames * 9 / 10}) {
    Encoded wrong = e;
    const std::size_t i = info_at(wrong.bytes);
    for (int k = 0; k < 4; ++k) wrong.bytes[i + 8 + std::size_t(k)] = char(std::uint32_t(count) >> (24 - 8 * k));
    wrong.clean_path = dir.file("count_" + std::to_string(count) + "_clean.mp3");
    test::write_bytes(wrong.clean_path, wrong.bytes);
    std::string bad = wrong.bytes;
    bad.replace(bad.size() / 2, bad.size() / 20, std::string(bad.size() / 20, '\0'));
    expect_clicks_kept(dir, wrong, bad, "count_" + std::to_string(count), 6.8);
  }
}

// Twenty frame headers zeroed, one frame each, between the clicks (every
// 19.14 frames, from frame 9.57): 4 % lost, analysed whole.
TEST(MpegDamage, ScatteredOneFrameHolesAreReadPast) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const Encoded e = encode(dir, "cbr", "-b:a 128k");
  std::string bad = e.bytes;
  const double frames_per_click = kClickEvery * kRate / 1152.0;
  for (int k = 0; k < 20; ++k) {
    const std::size_t at = frame_at(e.bytes, std::llround(frames_per_click * (k + 1)));
    bad.replace(at, 4, std::string(4, '\0'));
  }
  expect_clicks_kept(dir, e, bad, "scattered", 0.0);
}

// Damage right after the tag frame: the tag still gives the start trim.
TEST(MpegDamage, DamageRightAfterTheTagKeepsTheTimeline) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const Encoded e = encode(dir, "cbr", "-b:a 128k");
  std::string bad = e.bytes;
  const std::size_t after_tag = frame_at(bad, 0);
  bad.replace(after_tag + 100, 2400, std::string(2400, '\0'));
  expect_clicks_kept(dir, e, bad, "after_tag", 0.5);
}

// Layer II: libmpg123 reads no length tag there, so no map (the decoder's
// old resync reads past its damage).
TEST(MpegMap, LayerIIHasNone) {
  REQUIRE_FFMPEG();
  TempDir dir;
  const std::string wav = dir.file("in.wav"), mp2 = dir.file("out.mp2");
  test::sf_write_file(wav, clicks(), kRate, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  ASSERT_EQ(test::ffmpeg_convert(wav, "-c:a mp2 -b:a 128k", mp2), "");
  EXPECT_FALSE(map_of(test::read_bytes(mp2)));
}

// What is not MPEG audio has no map.
TEST(MpegMap, TextAndNoiseHaveNone) {
  EXPECT_FALSE(map_of("just some text, not an MP3 at all\n"));
  EXPECT_FALSE(map_of(test::random_bytes(1 << 16, 3)));
  EXPECT_FALSE(map_of(""));
}

}  // namespace
}  // namespace robodance::audio
