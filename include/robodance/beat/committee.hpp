/// \file committee.hpp
/// The committee method: several beat trackers run on the same file and the
/// one whose beats agree most with the others' is kept ("mean mutual
/// agreement": Holzapfel, Davies, Zapata, Oliveira & Gouyon, "Selective
/// sampling for beat tracking evaluation", IEEE TASLP 2012; Zapata, Davies
/// & Gómez, "Multi-feature beat tracking", IEEE/ACM TASLP 2014). Trackers
/// that fail differently rarely fail alike: where one slips to another
/// metrical level or to the off-beat, the others out-vote it.
#pragma once
#include <span>
#include <string>
#include <vector>

#include "robodance/beat/beats.hpp"

namespace robodance::beat {

/// How two trackers' beats are compared: the F-measure of beat evaluation
/// (as mir_eval.beat.f_measure), with its window and its skipped start.
struct AgreementConfig {
  Seconds window_s = 0.07;  ///< a beat matches one of the other's within +-this
  /// Beats before this are left out of the comparison, as mir_eval trims
  /// them: every tracker is still settling there.
  Seconds skip_s = 5.0;
  void validate() const;  ///< throws Error("beat committee: <field> must be ..., got X")
};

/// The F-measure of `a` against `b` (symmetric): 2 * matched / (|a| + |b|),
/// each beat matched at most once, after skipping the first skip_s. 0 when
/// either is empty after the skip. Both ascending. Times are compared at the
/// millisecond, as the beat files print them and as the committee was
/// chosen from them (window and skip too: whole milliseconds).
double beat_agreement(std::span<const Seconds> a, std::span<const Seconds> b, const AgreementConfig& cfg = {});

/// The candidate with the highest mean agreement with all the others (the
/// first of equals, so the caller lists its most trusted tracker first).
/// 0 for one candidate; throws std::invalid_argument for none.
std::size_t most_agreed(const std::vector<std::vector<Seconds>>& candidates, const AgreementConfig& cfg = {});

/// What the committee sits on. The members, in the order of trust that
/// breaks ties: the learned method offline, its causal tracker run over the
/// file, multifeature. Chosen on the held-out MIDI songs of even index and
/// the synthesised corpus among committees of 3 and 4 (with the paper's
/// tracker) and two agreement measures (README, "Committee").
struct CommitteeConfig {
  AgreementConfig agreement;
  int sample_rate = 44100;  ///< multifeature's analysis rate [Hz]
  /// Each member in a thread of its own (track_blocks): the same beats in
  /// about half the time on two cores; off where files already run in
  /// parallel.
  bool parallel = false;
};

/// The members' beats for `path`, the index of the one the committee keeps
/// and its beats with the network's bars. The file is decoded once and streamed into all three (bounded memory).
struct CommitteeResult {
  std::vector<std::string> names;  ///< "learned", "learned causal", "multifeature"
  std::vector<Beats> members;      ///< as each method gives them alone
  std::size_t chosen = 0;
  /// The kept member's beats, with the bars the offline network's downbeat
  /// activation gives them (add_bars) whichever member is kept: the causal
  /// tracker has no bars of its own, and so every committee answer's bars
  /// are the network's.
  Beats kept;
};
CommitteeResult track_committee(const std::string& path, const CommitteeConfig& cfg = {},
                                const std::function<void(double, double)>& on_progress = {});

}  // namespace robodance::beat
