/// \file beats.hpp
/// The answer of beat extraction and the one call that computes it for a file.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "robodance/units.hpp"

namespace robodance::beat {

enum class Method {
  paper,       ///< Davies & Plumbley two-state model on the complex-domain onset function (the paper, section 4)
  multifeature, ///< DSP: multi-band flux + complex-domain onsets, joint tempo/phase decoding over the whole file
  learned,      ///< a trained beat/downbeat network (TCN) decoded by a tempo-phase DBN (learned.hpp)
  committee     ///< learned, its causal tracker and multifeature; the one the others agree with most (committee.hpp)
};
/// "paper" | "multifeature" | "learned" | "committee" | "default"; throws Error
Method parse_method(const std::string& name);
/// The names parse_method() takes, "default" last.
const std::vector<std::string>& method_names();
/// Whether the causal tracker (`--realtime`, `live`) of method m is the
/// learned one (its causal network and the DBN filtered forward): for every
/// method but the paper's, whose tracker is causal already and stays the
/// paper's two-state model. Multifeature decodes the whole file and has no
/// causal tracker of its own; of the two causal ones the learned one is the
/// better on every set measured (F on the real recordings 0.807 against
/// 0.746, synthesised 0.944 against 0.873, held-out songs 0.841 against
/// 0.672, live 0.936 against 0.868: README, "Beat tracking").
constexpr bool causal_is_learned(Method m) { return m != Method::paper; }
/// The method `default` means.
constexpr Method default_method = Method::multifeature;
const char* to_string(Method m);

struct TempoPoint {
  Seconds time_s;
  Bpm bpm;
};

/// Beat times and tempo of one track.
struct Beats {
  std::vector<Seconds> times_s;      ///< beat times from the start of the file, ascending
  Bpm bpm = 0.0;                     ///< global tempo: 60 / median beat period (the paper's eq. 2)
  std::vector<TempoPoint> tempo_curve;  ///< local tempo over time
  int meter = 4;                     ///< beats per bar (3 or 4) where known
  std::vector<Seconds> downbeats_s;  ///< bar starts where known (may be empty)
  Seconds duration_s = 0.0;          ///< of the analysed audio
  bool silent = false;               ///< too few onsets to follow (silence, a steady tone): times_s is empty on purpose
  /// The committee method: the tracker whose beats these are ("learned",
  /// "learned causal", "multifeature"); empty for the other methods.
  std::string kept_tracker;
};

struct AnalyseConfig {
  Method method = default_method;
  bool realtime = false;   ///< causal tracker: the beats as the streaming object predicted them
  int sample_rate = 44100; ///< analysis rate [Hz]
  /// A method made of several trackers (the committee) may run them in
  /// threads of their own (CommitteeConfig::parallel).
  bool parallel = false;
  /// Seconds of the file decoded so far and its duration, after each block. Nullable.
  std::function<void(double read_s, double duration_s)> on_progress;
};

/// Decodes `path` in a stream and extracts its beats. Memory is bounded (the
/// onset function is kept, not the audio). Throws robodance::Error naming the file.
Beats analyse_file(const std::string& path, const AnalyseConfig& cfg = {});

}  // namespace robodance::beat
