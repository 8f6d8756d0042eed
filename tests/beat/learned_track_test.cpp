// Tests of the learned method end to end with the shipped networks
// (src/beat/learned/track.cpp, online.cpp and the compiled-in weights):
// synthesised drums and clicks with known beats, two rendered MIDI clips the
// networks never trained on (tests/fixtures/), determinism, the causal
// tracker announcing beats before they sound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

std::vector<double> read_beats(const std::string& path) {
  std::ifstream f(path);
  std::vector<double> v;
  for (double t; f >> t;) v.push_back(t);
  return v;
}

std::string fixture(const std::string& name) { return std::string(ROBODANCE_SOURCE_DIR) + "/tests/fixtures/" + name; }

Beats track_fixture(const std::string& name, const BeatNetwork& net) {
  audio::MonoStream stream(fixture(name + ".ogg"));
  return track_learned(stream, net);
}

TEST(LearnedModel, TheShippedNetworksLoadAndSayWhatTheyAre) {
  const auto net = BeatNetwork::load_default();
  EXPECT_FALSE(net->causal());
  EXPECT_EQ(net->bands(), LogSpectrogram(net->features()).bands());
  EXPECT_GT(net->parameters(), 10000u);
  EXPECT_LT(net->parameters(), 500000u);  // "a few hundred thousand parameters at most"
  EXPECT_NE(net->description().find("trained"), std::string::npos) << net->description();
  const auto causal = BeatNetwork::load_default_causal();
  EXPECT_TRUE(causal->causal());
}

class LearnedDrums : public ::testing::TestWithParam<double> {};

TEST_P(LearnedDrums, BeatsAndTempoOfASynthesisedDrumPattern) {
  const double bpm = GetParam();
  const auto net = BeatNetwork::load_default();
  const Beats b = track_learned(test::drum_pattern(bpm, 20.0), *net);
  EXPECT_NEAR(b.bpm, bpm, 0.03 * bpm);
  EXPECT_GE(test::beat_f_measure(test::beat_grid(bpm, 20.0), b.times_s), 0.9);
  EXPECT_EQ(b.meter, 4);
}
INSTANTIATE_TEST_SUITE_P(Tempi, LearnedDrums, ::testing::Values(80.0, 100.0, 120.0, 140.0));

TEST(LearnedModel, RenderedMidiClipsItNeverTrainedOn) {
  const auto net = BeatNetwork::load_default();
  // A real drummer (funk, 108 BPM): the annotated beats.
  const auto drums = read_beats(fixture("groove_funk_108.beats"));
  ASSERT_GT(drums.size(), 20u);
  EXPECT_GE(test::beat_f_measure(drums, track_fixture("groove_funk_108", *net).times_s), 0.9);
  // A pianist at 66 BPM playing eighths: the network hears the eighths as
  // beats (every method here does: the metrical level is the known weak
  // point, README). Every annotated beat is found, at that level or double.
  const auto piano = read_beats(fixture("pop909_880_piano.beats"));
  const Beats b = track_fixture("pop909_880_piano", *net);
  EXPECT_GE(double(test::count_near(piano, b.times_s)) / double(piano.size()), 0.9);
  const double ref_bpm = 60.0 * double(piano.size() - 1) / (piano.back() - piano.front());
  EXPECT_TRUE(std::abs(b.bpm - ref_bpm) < 0.04 * ref_bpm || std::abs(b.bpm - 2 * ref_bpm) < 0.08 * ref_bpm) << b.bpm;
}

TEST(LearnedModel, DownbeatsOfRenderedMidiClips) {
  const auto net = BeatNetwork::load_default();
  // The drummer's bars (the MIDI's own, 4/4): every one, and nothing else.
  const Beats drums = track_fixture("groove_funk_108", *net);
  EXPECT_EQ(drums.meter, 4);
  EXPECT_GE(test::beat_f_measure(read_beats(fixture("groove_funk_108.downbeats")), drums.downbeats_s), 0.9);
  // The pianist's bars, heard at double tempo as its beats are (above): every
  // bar start is a downbeat, with the half-bars between them.
  const auto bars = read_beats(fixture("pop909_880_piano.downbeats"));
  ASSERT_GE(bars.size(), 4u);
  const Beats piano = track_fixture("pop909_880_piano", *net);
  EXPECT_EQ(test::count_near(bars, piano.downbeats_s), bars.size());
  EXPECT_LE(piano.downbeats_s.size(), 2 * bars.size() + 2);
}

TEST(LearnedModel, SameInputSameBeatsBitForBit) {
  const auto net = BeatNetwork::load_default();
  const auto x = test::drum_pattern(113.0, 12.0);
  const Beats a = track_learned(x, *net), b = track_learned(x, *net);
  ASSERT_EQ(a.times_s.size(), b.times_s.size());
  for (std::size_t i = 0; i < a.times_s.size(); ++i) EXPECT_EQ(a.times_s[i], b.times_s[i]);
  EXPECT_EQ(a.bpm, b.bpm);
  EXPECT_EQ(a.downbeats_s, b.downbeats_s);
}

TEST(LearnedModel, SilenceHasNoBeats) {
  const auto net = BeatNetwork::load_default();
  const Beats b = track_learned(std::vector<float>(44100 * 5, 0.0f), *net);
  EXPECT_TRUE(b.silent);
  EXPECT_TRUE(b.times_s.empty());
}

TEST(LearnedTracker, AnnouncesTheBeatsOfADrumPatternBeforeTheySound) {
  const auto net = BeatNetwork::load_default_causal();
  for (double bpm : {90.0, 128.0}) {
    LearnedTracker tracker(net);
    const auto x = test::drum_pattern(bpm, 20.0);
    const std::size_t hop = std::size_t(tracker.hop());
    std::vector<double> times;
    for (std::size_t i = 0; i + hop <= x.size(); i += hop) {
      for (const TrackedBeat& b : tracker.push_audio(std::span<const float>(x).subspan(i, hop))) {
        const double heard_s = double(i + hop) / tracker.sample_rate();
        EXPECT_GT(b.time_s, heard_s) << "announced after it sounded";
        times.push_back(b.time_s);
      }
    }
    // The first 2 s are the warm-up: score from 3 s on.
    std::vector<double> ref, est;
    for (double t : test::beat_grid(bpm, 20.0))
      if (t > 3.0) ref.push_back(t);
    for (double t : times)
      if (t > 3.0) est.push_back(t);
    EXPECT_GE(test::beat_f_measure(ref, est), 0.9) << bpm << " BPM";
    EXPECT_NEAR(tracker.bpm(), bpm, 0.04 * bpm);
  }
}

TEST(LearnedTracker, AFrameOfItsStftGivesWhatTheHopGives) {
  const auto net = BeatNetwork::load_default_causal();
  LearnedTracker by_hop(net), by_frame(net);
  Stft stft(by_frame.stft());
  const auto x = test::drum_pattern(118.0, 12.0);
  const std::size_t hop = std::size_t(by_hop.hop());
  std::size_t beats = 0;
  for (std::size_t i = 0; i + hop <= x.size(); i += hop) {
    const auto h = std::span<const float>(x).subspan(i, hop);
    const auto a = by_hop.push_audio(h);
    const std::vector<TrackedBeat> want(a.begin(), a.end());
    const auto b = by_frame.push_spectrum(stft.push(h));
    ASSERT_EQ(b.size(), want.size()) << i;
    for (std::size_t k = 0; k < b.size(); ++k) {
      EXPECT_EQ(b[k].time_s, want[k].time_s);
      EXPECT_EQ(b[k].bpm, want[k].bpm);
    }
    EXPECT_EQ(by_frame.last_beat_activation(), by_hop.last_beat_activation());
    beats += b.size();
  }
  EXPECT_GT(beats, 15u);
  EXPECT_EQ(by_frame.frames(), by_hop.frames());
}

TEST(LearnedTracker, AnnouncesNoBeatsOnSilence) {
  // The network's biases give digital silence an activation of its own and
  // the filter is sure of some tempo on it: without the quiet rule this
  // announced 8 beats in 20 s of silence.
  const auto net = BeatNetwork::load_default_causal();
  const Beats b = track_learned_causal(std::vector<float>(44100 * 20, 0.0f), net);
  EXPECT_TRUE(b.times_s.empty()) << b.times_s.size() << " beats, the first at " << b.times_s.front();
  EXPECT_TRUE(b.silent);
}

std::vector<float> steady_tone(double seconds) {
  std::vector<float> x(std::size_t(seconds * 44100));
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(0.3 * std::sin(2 * M_PI * 440.0 * double(i) / 44100.0));
  return x;
}

// A steady tone is heard, but has no beat: offline no beats, and live no
// beat announced and no beat followed (before the onset rule `live` danced
// to a tone, confidence 0.65) -- until drums start on top of it.
TEST(LearnedTracker, ASteadyToneHasNoBeatUntilDrumsStart) {
  EXPECT_TRUE(track_learned(steady_tone(20.0), *BeatNetwork::load_default()).silent);
  const auto net = BeatNetwork::load_default_causal();
  std::vector<float> x = steady_tone(35.0);
  const auto drums = test::drum_pattern(120.0, 15.0);
  for (std::size_t i = 0; i < drums.size(); ++i) x[std::size_t(20 * 44100) + i] += drums[i];
  LearnedTracker tracker(net);
  const std::size_t hop = std::size_t(tracker.hop());
  std::vector<double> times;
  for (std::size_t i = 0; i + hop <= x.size(); i += hop) {
    for (const TrackedBeat& b : tracker.push_audio(std::span<const float>(x).subspan(i, hop))) times.push_back(b.time_s);
    if (i + hop <= std::size_t(20 * 44100)) {
      ASSERT_FALSE(tracker.following()) << "following a tone at " << double(i) / 44100.0;
    }
  }
  EXPECT_TRUE(tracker.following());
  ASSERT_FALSE(times.empty());
  EXPECT_GT(times.front(), 20.0) << "a beat announced in the tone";
  std::vector<double> ref, est;
  for (double t : test::beat_grid(120.0, 35.0, 20.0))
    if (t > 24.0) ref.push_back(t);
  for (double t : times)
    if (t > 24.0) est.push_back(t);
  EXPECT_GE(test::beat_f_measure(ref, est), 0.9);
  LearnedTrackerConfig bad;
  bad.onset_window_s = 0.0;
  EXPECT_THROW(bad.validate(), Error);
}

TEST(LearnedTracker, StopsWhenTheMusicStopsAndPicksItUpAgain) {
  const auto net = BeatNetwork::load_default_causal();
  const LearnedTrackerConfig cfg;
  // 15 s of drums, 8 s of silence, 15 s of drums (its beats from 23.5 s).
  std::vector<float> x = test::drum_pattern(120.0, 15.0);
  x.resize(std::size_t(44100 * 23), 0.0f);
  const auto again = test::drum_pattern(120.0, 15.0);
  x.insert(x.end(), again.begin(), again.end());
  const Beats b = track_learned_causal(x, net, cfg);
  // The drums' last hit is at 14.5 s and rings for well under a second.
  for (double t : b.times_s)
    EXPECT_FALSE(t > 15.0 + cfg.quiet_s + cfg.announce_ahead_s && t < 23.0) << "a beat in the silence at " << t;
  std::vector<double> second, ref;
  for (double t : b.times_s)
    if (t > 27.0) second.push_back(t);
  for (double t : test::beat_grid(120.0, 23.0 + 15.0, 23.5))
    if (t > 27.0) ref.push_back(t);
  EXPECT_GE(test::beat_f_measure(ref, second), 0.9) << "the beat is found again after the break";
}

TEST(LearnedTracker, RefusesAModelThatLooksAhead) {
  // Braces: with parentheses clang reads a declaration of a variable named BeatNetwork::load_default.
  EXPECT_THROW(LearnedTracker{BeatNetwork::load_default()}, Error);
}

}  // namespace
}  // namespace robodance::beat
