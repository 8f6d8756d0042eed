// Tests of src/beat/block_tracker.cpp and the methods' block trackers: one
// decode fed to several trackers gives each the beats its whole-clip
// function finds on the same samples.
#include "robodance/beat/block_tracker.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/beat/paper.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

TEST(BlockTracker, OneDecodeGivesEachTrackerItsOwnBeats) {
  test::TempDir dir;
  const std::string wav = dir.file("drums.wav");
  audio::write_wav(wav, test::drum_pattern(96.0, 20.0), 44100, 1);
  const auto net = BeatNetwork::load_default();
  const auto causal = BeatNetwork::load_default_causal();
  const auto a = learned_block_tracker(net, LearnedConfig{});
  const auto b = learned_causal_block_tracker(causal, LearnedTrackerConfig{});
  const auto c = multifeature_block_tracker(MultifeatureConfig{});
  const auto d = paper_block_tracker(PaperConfig{});
  audio::MonoStream together(wav);
  BlockTracker* const all[] = {a.get(), b.get(), c.get(), d.get()};
  const std::vector<Beats> got = track_blocks(together, all);
  ASSERT_EQ(got.size(), 4u);

  // Each method's whole-clip function, which does not go through a block
  // tracker: the same beats, bit for bit.
  const std::vector<float> x = audio::load_mono(wav);
  const Beats alone[] = {track_learned(x, *net), track_learned_causal(x, causal), track_multifeature(x),
                         track_paper(x)};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(got[i].times_s, alone[i].times_s) << i;
    EXPECT_EQ(got[i].bpm, alone[i].bpm) << i;
    EXPECT_EQ(got[i].downbeats_s, alone[i].downbeats_s) << i;
    EXPECT_GE(test::beat_f_measure(test::beat_grid(96.0, 20.0), got[i].times_s), 0.9) << i;
  }
}

// Another tracker seen through: counts what it is fed.
class Counting final : public BlockTracker {
 public:
  explicit Counting(BlockTracker& inner) : inner_(inner) {}
  int sample_rate() const override { return inner_.sample_rate(); }
  void push(std::span<const float> samples) override {
    samples_pushed += samples.size();
    inner_.push(samples);
  }
  Beats finish() override { return inner_.finish(); }
  void expect(Seconds d) override { inner_.expect(d); }
  std::optional<StftConfig> spectrum() const override { return inner_.spectrum(); }
  void push_spectrum(std::span<const std::complex<float>> frame) override {
    ++frames;
    inner_.push_spectrum(frame);
  }
  std::size_t frames = 0, samples_pushed = 0;

 private:
  BlockTracker& inner_;
};

TEST(BlockTracker, TrackersOfOneStftShareItAndGetTheirOwnBeatsBitForBitAlsoInParallel) {
  test::TempDir dir;
  const std::string wav = dir.file("drums.wav");
  // 20 s and 123 samples: the last samples do not fill a hop.
  std::vector<float> x = test::drum_pattern(104.0, 20.0);
  x.resize(x.size() + 123, 0.0f);
  audio::write_wav(wav, x, 44100, 1);
  const auto net = BeatNetwork::load_default();
  const auto causal = BeatNetwork::load_default_causal();
  auto make = [&] {
    std::vector<std::unique_ptr<BlockTracker>> t;
    t.push_back(learned_block_tracker(net, LearnedConfig{}));
    t.push_back(learned_causal_block_tracker(causal, LearnedTrackerConfig{}));
    t.push_back(multifeature_block_tracker(MultifeatureConfig{}));
    return t;
  };
  const auto apart = make();
  std::vector<Beats> own;
  for (std::size_t i = 0; i < 3; ++i) {
    audio::MonoStream alone(wav);
    own.push_back(track_blocks(alone, *apart[i]));  // one tracker: its own STFT, fed samples
  }
  for (bool parallel : {false, true}) {
    const auto shared = make();
    for (const auto& t : shared) {
      ASSERT_TRUE(t->spectrum().has_value());
      EXPECT_EQ(t->spectrum()->frame, 2048);
      EXPECT_EQ(t->spectrum()->hop, 441);
    }
    audio::MonoStream together(wav);
    Counting seen(*shared[1]);
    BlockTracker* const all[] = {shared[0].get(), &seen, shared[2].get()};
    const std::vector<Beats> got = track_blocks(together, all, parallel);
    // It was the shared STFT: frames in, and only the short tail as samples.
    EXPECT_EQ(seen.frames, x.size() / 441);
    EXPECT_EQ(seen.samples_pushed, x.size() % 441);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(got[i].times_s, own[i].times_s) << i << parallel;
      EXPECT_EQ(got[i].bpm, own[i].bpm) << i << parallel;
      EXPECT_EQ(got[i].downbeats_s, own[i].downbeats_s) << i << parallel;
      EXPECT_EQ(got[i].duration_s, own[i].duration_s) << i << parallel;
      EXPECT_DOUBLE_EQ(got[i].duration_s, double(x.size()) / 44100.0) << i;
      EXPECT_GE(test::beat_f_measure(test::beat_grid(104.0, 20.0), got[i].times_s), 0.9) << i;
    }
  }
}

// A tracker of the shared STFT that counts its frames and fails on cue.
class Failing final : public BlockTracker {
 public:
  explicit Failing(long fail_at) : fail_at_(fail_at) {}
  int sample_rate() const override { return 44100; }
  void push(std::span<const float> samples) override { tail += samples.size(); }
  std::optional<StftConfig> spectrum() const override { return StftConfig{44100, 2048, 441}; }
  void push_spectrum(std::span<const std::complex<float>> frame) override {
    if (frame.size() != 1025) throw std::logic_error("wrong frame");
    if (++frames == fail_at_) throw Error("failing tracker", "gave up at frame " + std::to_string(frames));
  }
  Beats finish() override {
    if (fail_at_ == 0) throw Error("failing tracker", "gave up at the end");
    Beats b;
    b.duration_s = double(frames * 441 + long(tail)) / 44100.0;
    return b;
  }
  long frames = 0;
  std::size_t tail = 0;

 private:
  long fail_at_;  ///< frame to fail at; 0: fail in finish(); -1: never
};

TEST(BlockTracker, InParallelATrackersErrorReachesTheCallerAndNothingHangs) {
  test::TempDir dir;
  const std::string wav = dir.file("a.wav");
  audio::write_wav(wav, test::click_track(120.0, 10.0), 44100, 1);  // 1000 frames and 0 samples over
  for (long fail_at : {1L, 70L, 999L, 0L, -1L}) {
    Failing a(-1), b(fail_at), c(-1);
    audio::MonoStream stream(wav);
    BlockTracker* const all[] = {&a, &b, &c};
    if (fail_at < 0) {
      const auto got = track_blocks(stream, all, true);
      for (const Beats& g : got) EXPECT_DOUBLE_EQ(g.duration_s, 10.0);
      EXPECT_EQ(a.frames, 1000);
      continue;
    }
    const std::string want = fail_at ? "failing tracker: gave up at frame " + std::to_string(fail_at)
                                     : "failing tracker: gave up at the end";
    EXPECT_EQ(test::error_of([&] { track_blocks(stream, all, true); }), want);
    EXPECT_EQ(b.frames, fail_at ? fail_at : 1000);  // the failed one took no frame after its error
    if (fail_at == 0) {
      EXPECT_EQ(a.frames, 1000);
    }
    // An early failure stops the decoding: the others saw at most the two
    // batches of 64 frames handed over before the main thread heard of it.
    if (fail_at == 1 || fail_at == 70) {
      EXPECT_LE(a.frames, 3 * 64) << fail_at;
    }
    EXPECT_EQ(a.frames, c.frames);
  }
}

TEST(BlockTracker, InParallelAnErrorOfTheDecodingSideEndsTheWorkersAndReachesTheCaller) {
  test::TempDir dir;
  const std::string wav = dir.file("a.wav");
  audio::write_wav(wav, test::click_track(120.0, 20.0), 44100, 1);
  audio::StreamConfig cfg;
  int blocks = 0;
  cfg.on_progress = [&](double, double) {
    if (++blocks == 20) throw Error("progress", "cancelled");
  };
  Failing a(-1), b(-1), c(-1);
  audio::MonoStream stream(wav, cfg);
  BlockTracker* const all[] = {&a, &b, &c};
  EXPECT_EQ(test::error_of([&] { track_blocks(stream, all, true); }), "progress: cancelled");
  EXPECT_GT(a.frames, 0);
  EXPECT_LT(a.frames, 2000);  // stopped part-way, none finished
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.tail, 0u);
}

// Records what track_blocks tells it.
class Recorder final : public BlockTracker {
 public:
  int sample_rate() const override { return 44100; }
  void push(std::span<const float> samples) override { pushed += samples.size(); }
  Beats finish() override { return {}; }
  void expect(Seconds d) override { expected = d, pushed_before_expect = pushed; }
  std::size_t pushed = 0, pushed_before_expect = 99;
  Seconds expected = -1.0;
};

TEST(BlockTracker, HearsTheFilesLengthBeforeTheSamples) {
  test::TempDir dir;
  const std::string wav = dir.file("a.wav");
  audio::write_wav(wav, test::click_track(120.0, 3.0), 44100, 1);
  Recorder r, s;
  audio::MonoStream stream(wav);
  BlockTracker* const both[] = {&r, &s};  // no spectrum(): fed samples
  track_blocks(stream, both);
  EXPECT_DOUBLE_EQ(r.expected, 3.0);
  EXPECT_EQ(r.pushed_before_expect, 0u);
  EXPECT_EQ(r.pushed, 3u * 44100u);
  EXPECT_EQ(s.pushed, 3u * 44100u);
  EXPECT_FALSE(r.spectrum().has_value());
  const std::vector<std::complex<float>> frame(1025);
  EXPECT_THROW(r.push_spectrum(frame), std::logic_error);
}

TEST(BlockTracker, ATrackerAtAnotherRateIsRefusedNamingTheFile) {
  test::TempDir dir;
  const std::string wav = dir.file("a.wav");
  audio::write_wav(wav, test::click_track(120.0, 3.0), 44100, 1);
  MultifeatureConfig at48k;
  at48k.sample_rate = 48000;
  const auto t = multifeature_block_tracker(at48k);
  audio::MonoStream stream(wav);
  BlockTracker* const one[] = {t.get()};
  EXPECT_EQ(test::error_of([&] { track_blocks(stream, one); }),
            wav + ": stream at 44100 Hz, a tracker needs 48000 Hz");
}

}  // namespace
}  // namespace robodance::beat
