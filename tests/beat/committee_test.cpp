// Tests of the committee method (src/beat/committee/): the agreement measure
// on hand-made beat lists with known F-measures, the vote, and the method
// end to end on a synthesised drum pattern with known beats.
#include "robodance/beat/committee.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

// Beats every `period` from 5 s (the skipped start) to `end`, plus `shift`.
std::vector<Seconds> grid(double period, double end = 35.0, double shift = 0.0) {
  std::vector<Seconds> v;
  for (double t = 5.0; t < end; t += period) v.push_back(t + shift);
  return v;
}

TEST(BeatAgreement, KnownFMeasures) {
  const auto a = grid(0.5);  // 60 beats
  EXPECT_DOUBLE_EQ(beat_agreement(a, a), 1.0);
  // Within the +-70 ms window every beat matches; beyond it none does.
  EXPECT_DOUBLE_EQ(beat_agreement(a, grid(0.5, 35.0, 0.06)), 1.0);
  EXPECT_DOUBLE_EQ(beat_agreement(a, grid(0.5, 35.0, 0.08)), 0.0);
  // The off-beat: no beat matches.
  EXPECT_DOUBLE_EQ(beat_agreement(a, grid(0.5, 35.0, 0.25)), 0.0);
  // Double tempo: all 60 of a match 60 of the 120: F = 2 * 60 / 180.
  EXPECT_DOUBLE_EQ(beat_agreement(a, grid(0.25)), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(beat_agreement(grid(0.25), a), 2.0 / 3.0);
  // A third of the tempo: every third beat of a: 20 matched of 60 + 20.
  EXPECT_DOUBLE_EQ(beat_agreement(a, grid(1.5)), 2.0 * 20 / 80);
}

TEST(BeatAgreement, AtTheMillisecondAsTheBeatFilesPrintThem) {
  // mir_eval's window includes its edge: 5.000 and 5.070 match.
  EXPECT_DOUBLE_EQ(beat_agreement(std::vector<Seconds>{5.0, 6.0}, std::vector<Seconds>{5.07, 6.07}), 1.0);
  EXPECT_DOUBLE_EQ(beat_agreement(std::vector<Seconds>{5.0, 6.0}, std::vector<Seconds>{5.071, 6.071}), 0.0);
  // A beat computed a hair before 5 s is printed, and scored, at 5.000.
  EXPECT_DOUBLE_EQ(beat_agreement(std::vector<Seconds>{4.9999999, 6.0}, std::vector<Seconds>{5.0, 6.0}), 1.0);
  EXPECT_DOUBLE_EQ(beat_agreement(std::vector<Seconds>{4.9994, 6.0}, std::vector<Seconds>{5.0, 6.0}), 2.0 / 3.0);
}

TEST(BeatAgreement, TheFirstFiveSecondsAndEmptyListsDoNotCount) {
  const auto a = grid(0.5);
  std::vector<Seconds> early{0.5, 1.0, 1.5, 2.0};
  std::vector<Seconds> b = early;
  b.insert(b.end(), a.begin(), a.end());
  EXPECT_DOUBLE_EQ(beat_agreement(a, b), 1.0) << "beats before 5 s are skipped, as mir_eval trims them";
  EXPECT_DOUBLE_EQ(beat_agreement(a, {}), 0.0);
  EXPECT_DOUBLE_EQ(beat_agreement(early, early), 0.0) << "nothing left after the skip";
  AgreementConfig all;
  all.skip_s = 0.0;
  EXPECT_DOUBLE_EQ(beat_agreement(early, early, all), 1.0);
}

TEST(BeatAgreement, BadSettingsAreNamed) {
  AgreementConfig c;
  c.window_s = 0.0;
  EXPECT_EQ(test::error_of([&] { beat_agreement(grid(0.5), grid(0.5), c); }),
            "beat committee: window_s must be in (0, 1] s, got 0");
}

TEST(MostAgreed, TheMajorityWinsAndTiesGoToTheFirst) {
  const auto beat = grid(0.5), early = grid(0.5, 35.0, 0.01), twice = grid(0.25), off = grid(0.5, 35.0, 0.25);
  // Two trackers on the beat out-vote one at double tempo, wherever it is listed.
  EXPECT_EQ(most_agreed({twice, beat, early}), 1u);
  EXPECT_EQ(most_agreed({beat, twice, early}), 0u);
  // One on the beat, one on the off-beat, one at double tempo (which agrees
  // 2/3 with each): the double-tempo one is the compromise.
  EXPECT_EQ(most_agreed({beat, off, twice}), 2u);
  // Beat and off-beat alone agree on nothing: the first is kept.
  EXPECT_EQ(most_agreed({off, beat}), 0u);
  EXPECT_EQ(most_agreed({beat}), 0u);
  EXPECT_EQ(most_agreed({{}, {}, {}}), 0u);
  EXPECT_THROW(most_agreed({}), std::invalid_argument);
}

TEST(Committee, KeepsAMembersBeatsWhole) {
  // A steady drum pattern every member tracks: the kept beats are the named
  // member's own, unchanged, and they are the known beats.
  test::TempDir dir;
  const std::string wav = dir.file("drums.wav");
  // The first beat at 0.53 s: no beat sits on the 5 s skip.
  audio::write_wav(wav, test::drum_pattern(120.0, 30.0, 44100, 0.53), 44100, 1);
  const CommitteeResult r = track_committee(wav);
  ASSERT_EQ(r.members.size(), 3u);
  ASSERT_EQ(r.names, (std::vector<std::string>{"learned", "learned causal", "multifeature"}));
  ASSERT_LT(r.chosen, 3u);
  const auto truth = test::beat_grid(120.0, 30.0, 0.53);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_GE(test::beat_f_measure(truth, r.members[i].times_s), 0.9) << r.names[i];
  EXPECT_EQ(r.chosen, 0u) << "all agree: the first member (learned) is kept";

  AnalyseConfig cfg;
  cfg.method = Method::committee;
  const Beats b = analyse_file(wav, cfg);
  EXPECT_EQ(b.kept_tracker, r.names[r.chosen]);
  EXPECT_EQ(b.times_s, r.members[r.chosen].times_s) << "the same file, the same beats, bit for bit";
  EXPECT_EQ(b.bpm, r.members[r.chosen].bpm);
  EXPECT_EQ(b.downbeats_s, r.kept.downbeats_s);
  EXPECT_EQ(b.downbeats_s, r.members[0].downbeats_s) << "learned kept: its own bars";
  ASSERT_GE(b.downbeats_s.size(), 10u);
  EXPECT_EQ(test::count_near(b.downbeats_s, test::beat_grid(30.0, 30.0, 0.53), 0.07), b.downbeats_s.size())
      << "every downbeat on a bar of the drum pattern (4 beats)";
}

TEST(Committee, InParallelTheSameMembersBeatsBitForBit) {
  test::TempDir dir;
  const std::string wav = dir.file("drums.wav");
  audio::write_wav(wav, test::drum_pattern(97.0, 25.0, 44100, 0.31), 44100, 1);
  CommitteeConfig par;
  par.parallel = true;
  const CommitteeResult a = track_committee(wav), b = track_committee(wav, par);
  ASSERT_EQ(a.members.size(), b.members.size());
  for (std::size_t i = 0; i < a.members.size(); ++i) {
    EXPECT_EQ(a.members[i].times_s, b.members[i].times_s) << a.names[i];
    EXPECT_EQ(a.members[i].bpm, b.members[i].bpm) << a.names[i];
    EXPECT_EQ(a.members[i].downbeats_s, b.members[i].downbeats_s) << a.names[i];
  }
  EXPECT_EQ(a.chosen, b.chosen);
  EXPECT_EQ(a.kept.times_s, b.kept.times_s);
  EXPECT_EQ(a.kept.downbeats_s, b.kept.downbeats_s);
  EXPECT_GE(test::beat_f_measure(test::beat_grid(97.0, 25.0, 0.31), b.kept.times_s), 0.9);
}

TEST(Committee, KeepsTheMemberTheOthersAgreeWithMost) {
  // A rendered MIDI clip (tests/fixtures/pop909_880_piano): the kept member
  // is the one whose mean agreement with the other two is highest.
  const std::string ogg = std::string(ROBODANCE_SOURCE_DIR) + "/tests/fixtures/pop909_880_piano.ogg";
  const CommitteeResult r = track_committee(ogg);
  // The members are the three methods, in order, each as it runs alone.
  const std::vector<float> x = audio::load_mono(ogg);
  ASSERT_EQ(r.members.size(), 3u);
  EXPECT_EQ(r.members[0].times_s, track_learned(x, *BeatNetwork::load_default()).times_s);
  EXPECT_EQ(r.members[1].times_s, track_learned_causal(x, BeatNetwork::load_default_causal()).times_s);
  EXPECT_EQ(r.members[2].times_s, track_multifeature(x).times_s);
  std::vector<std::vector<Seconds>> times;
  for (const Beats& m : r.members) times.push_back(m.times_s);
  EXPECT_EQ(r.chosen, most_agreed(times));
  std::vector<double> mean(3, 0.0);
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j)
      if (i != j) mean[i] += beat_agreement(times[i], times[j]) / 2.0;
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LE(mean[i], mean[r.chosen]) << r.names[i];
  // Whichever member is kept, its bars are the offline network's at its beats.
  EXPECT_EQ(r.kept.times_s, r.members[r.chosen].times_s);
  EXPECT_EQ(r.kept.kept_tracker, r.names[r.chosen]);
  if (r.members[r.chosen].times_s.size() >= 8) {
    EXPECT_FALSE(r.kept.downbeats_s.empty());
  }
  for (double t : r.kept.downbeats_s)
    EXPECT_NE(std::find(r.kept.times_s.begin(), r.kept.times_s.end(), t), r.kept.times_s.end()) << t;
}

TEST(Methods, CommitteeIsNamedAndItsCausalTrackerIsTheLearnedOne) {
  EXPECT_EQ(parse_method("committee"), Method::committee);
  EXPECT_STREQ(to_string(Method::committee), "committee");
  EXPECT_TRUE(causal_is_learned(Method::committee));
  EXPECT_TRUE(causal_is_learned(Method::learned));
  EXPECT_FALSE(causal_is_learned(Method::paper));
  EXPECT_TRUE(causal_is_learned(Method::multifeature));  // it has no causal tracker of its own
  EXPECT_TRUE(causal_is_learned(default_method));
  for (const std::string& n : method_names()) EXPECT_NO_THROW(parse_method(n)) << n;
  EXPECT_EQ(method_names().back(), "default");
  EXPECT_EQ(test::error_of([] { parse_method("vote"); }),
            "--method: unknown beat method 'vote' (paper, multifeature, learned, committee, default)");
}

}  // namespace
}  // namespace robodance::beat
