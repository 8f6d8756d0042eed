/// \file davies.hpp
/// Davies & Plumbley's two-state beat tracker as a streaming object (the
/// paper, section 4; M. E. P. Davies and M. D. Plumbley, "Context-dependent
/// beat tracking of musical audio", IEEE TASLP 15(3), 2007; aubio's
/// tempo/beattracking.c implements the same model).
///
/// Every `step` onset-function samples (1.5 s) the last `window` samples (6 s)
/// are analysed (tempo.hpp):
///   1. adaptive moving-mean threshold, half-wave rectification;
///   2. unbiased autocorrelation;
///   3. shift-invariant comb filter bank: in the *general state* weighted by
///      a Rayleigh prior peaking at rayleigh_bpm; beat period = argmax;
///   4. once the general period is consistent over `consistent_frames`
///      analyses, the *context-dependent state*: a Gaussian prior around the
///      established period (so the period cannot jump), the meter (3 or 4)
///      from the ACF at multiples of the period, and a Gaussian phase prior
///      around the predicted beat. When the general period keeps disagreeing
///      (by more than 2 sigma, consistently), the old hypothesis is dropped
///      and the new period becomes the context: tempo changes are followed.
///      A new hypothesis takes its phase from step 5 without the phase
///      prior (the predicted beat is the old tempo's; measured in
///      bench/MEASUREMENTS.md). An extension for
///      abrupt steps (DaviesConfig::fast_change) also compares the window's
///      two halves, so a step is followed in about 3 s instead of 4-7 s;
///   5. beat alignment: the onset function, weighted towards recent samples,
///      cross-correlated with an impulse train at the period; the beats of the
///      next `step` samples are predicted from it and returned at once.
///
/// Two entry points, as BTrack has: push_audio() (STFT + complex-domain
/// onset function inside) and push_odf() for an onset function computed
/// elsewhere. Neither allocates.
///
/// Timing: onset-function sample k comes from the STFT frame whose window
/// ends at sample (k+1)*hop; its centre, (k+1)*hop - frame/2, is the time
/// the sample stands for. Beat times are seconds from the stream start.
///
/// \code
///   beat::DaviesTracker tracker;   // 44.1 kHz, hop 512
///   for (each hop of 512 samples)
///     for (const beat::TrackedBeat& b : tracker.push_audio(hop)) schedule(b.time_s);
/// \endcode
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "robodance/beat/onset.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/units.hpp"

namespace robodance::beat {

/// The tracker's parameters. The defaults are the paper's / Davies' (window,
/// step, harmonics, Rayleigh peak, widths); the six marked "measured" were
/// set on the development corpus (../shared/corpus/synth, score.py).
struct DaviesConfig {
  int sample_rate = 44100;  ///< of the audio the onset function comes from [Hz]
  int hop = 512;            ///< audio samples per onset-function sample
  int frame = 1024;         ///< STFT window [samples]: push_audio's, and the half-frame latency
  int window = 512;         ///< analysis frame [onset samples] (6 s)
  int step = 128;           ///< analysis interval = prediction horizon [onset samples] (1.5 s)
  int harmonics = 4;        ///< comb filter bank elements in the general state
  Bpm rayleigh_bpm = 120.0; ///< peak of the general state's tempo prior
  Bpm min_bpm = 40.0;       ///< slowest beat period considered
  Bpm max_bpm = 240.0;      ///< fastest beat period considered
  Seconds threshold_window_s = 0.186;  ///< moving-mean window of the adaptive threshold (16 samples)
  /// Width of the context-dependent period prior and of the tempo-change
  /// test (3.9 onset samples = 45 ms, aubio's empirically derived value).
  Seconds context_sigma_s = 0.0453;
  /// Analyses whose general periods must agree before the *first*
  /// hypothesis (and again after a whole window of silence). It does not
  /// govern tempo changes: replacing a hypothesis takes change_frames.
  int consistent_frames = 3;
  /// Analyses in a row whose general period must disagree with the context
  /// (by > 2 sigma) and agree among themselves before the hypothesis is
  /// replaced: a tempo change is followed about 1.5 s x change_frames after
  /// the general state notices it. Measured: bench/MEASUREMENTS.md.
  int change_frames = 2;
  /// An extension of the paper for abrupt tempo steps. The rule above waits
  /// for the new tempo to win the whole 6 s window: 4-7 s after a 3:4 step,
  /// and a slower step's double tempo (nearer the Rayleigh peak) could win
  /// instead. With fast_change, every analysis also compares the two halves
  /// of the window (3 s each, comb filter bank on each half's ACF): when the
  /// newest half prefers another period (Rayleigh prior) to the context's,
  /// the newest half's ACF supports it (change_support), and the context
  /// period's strength there has fallen below change_drop x its strength in
  /// the older half, that period becomes the hypothesis at once. The paper's
  /// rule still applies, but only when the newest half agrees (prefers the
  /// new period to the old). Both rules read a new period at the metrical
  /// level of the context: the octave (p/2, p, 2p) nearest it in ratio, but
  /// a slower octave only when the signal agrees (the pulse's subdivision,
  /// ACF at p/2 over ACF at p, in the newest half is nearer the context's
  /// in the oldest half), since the ratio cannot tell 96 -> 144 BPM (72 at
  /// double tempo) from 90 -> 140 BPM (a true step). Measured: bench/MEASUREMENTS.md.
  /// false: the paper's rule alone.
  bool fast_change = true;
  /// See fast_change. Measured: bench/MEASUREMENTS.md.
  double change_drop = 0.7;
  /// See fast_change: the least ACF of the newest half (over its lag 0) at
  /// the new period for the half-window rule (a half that still mixes both
  /// tempi has no clear period). Measured: bench/MEASUREMENTS.md.
  double change_support = 0.2;
  /// The general periods "agree" (consistent_frames, change_frames) when they
  /// span at most this x context_sigma_s, i.e. lie within +-1 sigma.
  double consistency_sigmas = 2.0;
  /// A general period "disagrees" with the context (a tempo change, and
  /// fast_change's new period) when further from it than this x context_sigma_s.
  double change_sigmas = 2.0;
  double phase_sigma = 0.125; ///< context phase prior width, as a fraction of the beat period
  /// The phase prior applies only while the last beat returned is less than
  /// this many beat periods back (after a gap the predicted beat is stale).
  double phase_prior_periods = 2.0;
  /// Meter (3 or 4): the ACF at multiples of the period is read as its
  /// largest value within +-this many lags (meter_from_acf).
  int meter_peak_lags = 2;
  /// Half-life of the recency weighting of beat alignment (Davies and aubio:
  /// one 120 BPM period, 0.5 s). Measured: bench/MEASUREMENTS.md.
  Seconds alignment_half_life_s = 2.0;
  double min_beat_gap = 0.6;  ///< a predicted beat closer than this x period to the last one is a duplicate
  bool rectified_onset = false;  ///< push_audio: Dixon's rectified complex domain
  double silence_db = -80.0;     ///< push_audio: frames below this RMS level [dBFS] give onset value 0
  /// An analysis whose newest `step` onset values are all <= this predicts no
  /// beats (digital silence must not produce beats).
  float silence_odf = 0.0f;

  double odf_rate_hz() const { return double(sample_rate) / hop; }
  /// Beat period [onset samples] of a tempo, and back.
  double period_of(Bpm bpm) const { return 60.0 * odf_rate_hz() / bpm; }
  Bpm bpm_of(double period) const { return 60.0 * odf_rate_hz() / period; }
  /// The onset function's own delay (measured): past the half frame, its peak lags the
  /// start of a sustained sound by about two hops, because the phase
  /// prediction needs two frames of the new sound (+23 ms measured on the
  /// development corpus; +3 ms on 10 ms clicks, which are over by then).
  Seconds onset_latency_s = 0.023;
  /// Time [s] an onset-function sample index (fractional) stands for: the
  /// centre of its STFT frame, less the onset latency.
  Seconds time_of(double odf_index) const {
    return ((odf_index + 1.0) * hop - 0.5 * frame) / sample_rate - onset_latency_s;
  }
  StftConfig stft() const { return {sample_rate, frame, hop}; }
  /// Throws robodance::Error("davies: <field> must be ..., got X") on the first bad field.
  void validate() const;
};

enum class TrackerState {
  general,  ///< no established tempo: Rayleigh prior, flat phase prior
  context   ///< a tempo hypothesis: Gaussian period and phase priors, meter known
};

/// One predicted beat, returned as soon as an analysis predicts it (it lies
/// up to `step` onset samples in the future of the newest sample pushed).
struct TrackedBeat {
  Seconds time_s = 0.0;     ///< from the stream start
  double odf_index = 0.0;   ///< the same as a fractional onset-sample index
  Bpm bpm = 0.0;            ///< the tempo it was predicted with
  double confidence = 0.0;  ///< of that analysis, see Analysis::confidence
};

/// What the latest analysis found.
struct Analysis {
  std::int64_t odf_index = -1;  ///< newest onset sample it saw (-1: none yet)
  Seconds time_s = 0.0;         ///< time that sample stands for
  TrackerState state = TrackerState::general;
  double beat_period = 0.0;     ///< [onset samples]; 0 while nothing is known
  Bpm bpm = 0.0;                ///< 0 while nothing is known
  double general_period = 0.0;  ///< the general state's (Rayleigh) estimate, for tempo-change detection
  int meter = 0;                ///< 3 or 4 in the context state, 0 before
  /// Share of the comb filter bank's output at the chosen period (its peak
  /// over the sum across periods, 0..1): how clearly one period stands out.
  double confidence = 0.0;
  bool silent = false;          ///< no onsets in the newest step: nothing predicted
  int beats_predicted = 0;
};

class DaviesTracker {
 public:
  explicit DaviesTracker(DaviesConfig cfg = {});  ///< validates cfg
  ~DaviesTracker();
  DaviesTracker(DaviesTracker&&) noexcept;
  DaviesTracker& operator=(DaviesTracker&&) noexcept;
  DaviesTracker(const DaviesTracker&) = delete;
  DaviesTracker& operator=(const DaviesTracker&) = delete;

  const DaviesConfig& config() const;

  /// Feeds one onset-function sample. Returns the beats predicted by the
  /// analysis this sample completed (empty on most calls); the span is valid
  /// until the next push. Throws robodance::Error on a negative or non-finite value.
  std::span<const TrackedBeat> push_odf(float onset_value);
  /// Feeds exactly config().hop audio samples through STFT and onset function.
  std::span<const TrackedBeat> push_audio(std::span<const float> hop);
  /// End of stream: analyses the samples since the last analysis (if any) and
  /// returns beats for the part of the stream no prediction covered yet (a
  /// clip shorter than one step gets a best guess from what there is).
  /// Predicts nothing past the end. Further pushes start a new step.
  std::span<const TrackedBeat> finish();
  void reset();

  std::int64_t odf_samples() const;        ///< pushed so far
  std::int64_t analyses() const;           ///< analyses run so far
  const Analysis& last_analysis() const;
  float last_onset_value() const;          ///< what push_audio computed (or push_odf received) last
  TrackerState state() const { return last_analysis().state; }
  Bpm bpm() const { return last_analysis().bpm; }
  double beat_period() const { return last_analysis().beat_period; }
  int meter() const { return last_analysis().meter; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace robodance::beat
