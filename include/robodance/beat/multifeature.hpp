/// \file multifeature.hpp
/// The default beat tracker: a multi-feature onset function, a tempo path
/// over the whole file and a joint decoding of beat times and beat periods.
///
///   1. Onsets (streaming, one push per hop): log-compressed filterbank
///      spectral flux in three frequency regions (low: kick/bass, mid:
///      harmonic, high: hats/snare noise; SuperFlux-style, Boeck & Widmer,
///      DAFx 2013) plus the rectified complex-domain onset function (Bello et
///      al. 2004, Dixon 2006). Only these few floats per frame are kept.
///   2. Tempo (offline, on the features): a tempogram of windowed
///      autocorrelations of the onset function, summed over metrical
///      harmonics, decoded into a tempo path with a Viterbi over log-spaced
///      tempo states (slow drift cheap, rare jumps allowed) under a
///      log-Gaussian tempo prior.
///   3. Beats: a semi-Markov Viterbi over (beat frame, beat period) -- the
///      bar-pointer model of Whiteley et al. 2006 / Krebs et al. 2015 with
///      one state per beat, as in Ellis 2007's dynamic programming but with
///      the period as part of the state, so expressive timing and tempo
///      changes are followed. The period band around the tempo path keeps it
///      O(frames x ~40) in time and memory (one byte of backpointer each).
///   4. Meter (3 or 4) from the autocorrelation of beat-synchronous low-band
///      onset strengths at lags 3 vs 2 and 4; downbeats from the bar phase with
///      the strongest low-band accents.
///
/// \code
///   audio::MonoStream stream(path);
///   beat::Beats b = beat::track_multifeature(stream);
/// \endcode
#pragma once
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "robodance/beat/beats.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/units.hpp"

namespace robodance::audio {
class MonoStream;
}

namespace robodance::beat {

/// Every tunable of the tracker. The defaults are the ones measured best on
/// the development corpus (bench/beat_accuracy.sh); the constructor of each
/// component calls validate().
struct MultifeatureConfig {
  // --- analysis -----------------------------------------------------------
  int sample_rate = 44100;  ///< of the samples pushed [Hz]
  int frame = 2048;         ///< STFT window [samples]: fine enough below 100 Hz for kicks
  int hop = 441;            ///< [samples]; 441 at 44.1 kHz = 100 frames/s (10 ms)

  // --- onset function -----------------------------------------------------
  double min_freq_hz = 30.0;     ///< lowest filterbank band edge
  double max_freq_hz = 16000.0;  ///< highest filterbank band edge
  int bands_per_octave = 12;     ///< log-spaced filterbank resolution
  double low_split_hz = 200.0;   ///< low region (kick, bass) below this
  double high_split_hz = 2500.0; ///< high region (hats, snare noise) above this
  double log_gain = 1000.0;      ///< log(1 + gain * |band|): compresses dynamics (|X| normalised by frame)
  int flux_lag = 2;              ///< flux against the frame `lag` hops back (frames overlap strongly)
  double low_weight = 1.0;       ///< weights of the normalised features in the onset function
  double mid_weight = 1.0;
  double high_weight = 1.0;
  double complex_weight = 1.0;
  Seconds normalise_window_s = 6.0;  ///< adaptive per-feature normalisation (moving RMS) window
  Seconds latency_s = 0.02;          ///< subtracted from beat times: the onset-function peak lags the
                                     ///< onset by ~20 ms (measured on the development corpus)

  // --- tempo --------------------------------------------------------------
  Bpm min_bpm = 40.0;             ///< tempo state range
  Bpm max_bpm = 240.0;
  int tempo_states_per_octave = 60;  ///< log-spaced tempo grid (~1.2 % steps)
  Seconds tempogram_window_s = 8.0;  ///< autocorrelation window
  Seconds tempogram_step_s = 0.5;    ///< one tempo estimate per step
  Bpm prior_bpm = 115.0;             ///< centre of the log-Gaussian tempo prior
  double prior_octaves = 0.9;        ///< its standard deviation [octaves]
  double tempo_drift_octaves = 0.03; ///< std of the log-tempo change per tempogram step
  double tempo_jump_log_penalty = 8.0;  ///< cost of an abrupt tempo change (log units)

  // --- beat decoding ------------------------------------------------------
  double period_band = 0.25;     ///< beat periods allowed within tempo path x [1/(1+b), 1+b]
  double tempo_tightness = 6.0;  ///< weight of (log(period / tempo path))^2
  double timing_tightness = 40.0;  ///< weight of (log(period / previous period))^2

  // --- rules: the tracker's thresholds, named (defaults measured as above) --

  /// Onset function (multifeature/onset.cpp, odf.cpp).
  struct OnsetRules {
    /// SuperFlux maximum filter: flux against the max of +-this many neighbouring bands (0: plain flux).
    int flux_max_bands = 1;
    /// Normalisation floor, x global RMS: near-silent passages are not blown up to full scale.
    double normalise_floor = 0.1;
    /// Local mean removed from the combined function: dense passages do not lift every frame.
    Seconds mean_window_s = 1.0;
  } onset;

  /// Tempogram and tempo path (multifeature/tempogram.cpp, tempo_path.cpp).
  struct TempoRules {
    int harmonics = 4;             ///< metrical multiples of each period summed in the tempogram
    double max_lag_fraction = 0.5; ///< of the window: longer lags rest on too few products
    /// The path's states either side of the global tempo [octaves]: 0.54 = log2(1.45),
    /// a step of up to ~45 % is followed, a metrical-level flip (an octave) is not.
    double path_band_octaves = 0.54;
    double observation_weight = 4.0;  ///< tempogram salience (normalised per window) -> log-likelihood
  } tempo;

  /// Beat decoding and the beats returned (multifeature/beat_dp.cpp, track.cpp).
  struct TrackRules {
    /// Largest change of the period from one beat to the next, as a fraction of it
    /// (plus one frame); the backpointer is one byte, so at most 0.5.
    double max_period_change = 0.08;
    int refine_frames = 2;      ///< a beat moves to the onset-function peak within +-this many frames
    /// Fewer than min_onsets peaks of the low+mid+high flux (the highest
    /// frame within +-2) reaching silence_flux [log units]: no beat to
    /// follow, no beats. Digital silence has none (nothing above ~-60 dB), a
    /// steady tone one (its start).
    double silence_flux = 1.0;
    int min_onsets = 4;
    int curve_intervals = 5;    ///< inter-beat intervals in each tempo-curve median (one late beat is no change)
  } track;

  /// Metrical-level check on the tracked beats (multifeature/level.cpp, track.cpp):
  /// the rules of level_change() in the order they are tried.
  struct LevelRules {
    int min_beats = 8;            ///< fewer tracked beats: no level check
    int beat_accent_frames = 2;   ///< accent at a beat: the max within +-this many frames
    int between_accent_frames = 1;  ///< accent between beats (half, thirds, quarters): within +-this
    double onbeat_accent = 0.25;  ///< a beat is "on an onset" when its accent exceeds this x the mean
    double onbeat_min = 0.65;     ///< fewer beats on onsets: the level cuts across the bar, try 3/2 and 2/3
    double swing_mid_min = 0.6;   ///< swing (double): half-way accent above this,
    double swing_ternary_min = 0.12;  ///< long-short accent above this,
    double swing_ratio = 1.5;     ///< and above this x the quarter-position accent
    double mid_double = 0.9;      ///< half-way points at least this strong are beats: double
    double bass_mid_min = 0.4;    ///< ... or at least this strong
    double bass_low_mid = 1.1;    ///< and carrying at least this x the beats' bass: double
    Bpm bass_halve_min_bpm = 55.0;  ///< bass halving only when half the tempo is at least this
    double low_alt_min = 1.6;     ///< bass strong/weak beat ratio at least this
    double mh_alt_min = 0.8;      ///< and the weak beats carry no backbeat (mid+high ratio at least this): halve
    Bpm backbeat_halve_min_bpm = 60.0;  ///< backbeat halving only when half the tempo is at least this
    double backbeat_min = 1.9;    ///< backbeat every four beats (phase ratio at least this): halve
    int max_moves = 2;            ///< level changes at most this many times (never back)
    /// A 3/2 or 2/3 level is taken when this much larger a fraction of its beats is on onsets.
    double move_margin = 0.05;
  } level;

  /// Meter and downbeats (multifeature/meter.cpp, track.cpp).
  struct MeterRules {
    int min_beats = 12;      ///< fewer tracked beats: meter 4, no downbeats
    int accent_frames = 2;   ///< a beat's low-band accent: the max within +-this many frames
  } meter;

  StftConfig stft() const { return {sample_rate, frame, hop}; }
  double frame_rate_hz() const { return double(sample_rate) / hop; }
  /// Throws robodance::Error("multifeature: <field> must be ..., got X") on the first bad field.
  void validate() const;
};

/// The per-frame features of a whole file: all the tracker keeps in memory.
/// Frame k is the STFT frame whose window ends at sample (k+1)*hop.
struct OnsetFeatures {
  double frame_rate_hz = 0.0;
  std::vector<float> low, mid, high;  ///< log-filterbank flux per region (unnormalised)
  std::vector<float> complex_domain;  ///< rectified complex-domain deviation (unnormalised)
  std::size_t frames() const { return low.size(); }
};

/// The onsets of the features: peaks of the low+mid+high flux (the highest
/// frame within +-2) reaching `level` [log units], counted up to `enough`.
int flux_onsets(const OnsetFeatures& f, double level, int enough = std::numeric_limits<int>::max());

/// Streaming multi-feature onset detector: create once, push one hop at a time.
class MultifeatureOnset {
 public:
  explicit MultifeatureOnset(const MultifeatureConfig& cfg = {});
  ~MultifeatureOnset();
  MultifeatureOnset(MultifeatureOnset&&) noexcept;
  MultifeatureOnset& operator=(MultifeatureOnset&&) noexcept;

  /// Feeds exactly cfg.hop samples and appends one frame to features().
  /// Allocates only when the feature vectors grow (amortised, reserve() first).
  void push(std::span<const float> hop);
  /// The same from the hop's STFT frame, computed elsewhere with
  /// cfg.stft() (several trackers then share one STFT).
  void push_spectrum(std::span<const std::complex<float>> frame);
  /// Feeds any number of samples, buffering the remainder of a hop.
  void push_samples(std::span<const float> samples);
  void reserve(std::size_t frames);
  const OnsetFeatures& features() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The combined onset function: each feature divided by its moving RMS
/// (adaptive per-band normalisation), weighted, summed, local mean removed
/// and half-wave rectified. One value per frame.
std::vector<float> onset_function(const OnsetFeatures& features, const MultifeatureConfig& cfg = {});

/// The tempo path: one beat period [frames] per frame (what the beat decoder
/// centres its period band on), from the tempogram Viterbi.
struct TempoPath {
  std::vector<float> period_frames;  ///< per frame
  Bpm global_bpm = 0.0;              ///< strongest tempo over the file
};
/// `global_bpm` > 0 imposes the metrical level (the path stays near it);
/// 0 lets the tempogram and the prior choose it.
TempoPath estimate_tempo_path(std::span<const float> onset_function, const MultifeatureConfig& cfg = {},
                              Bpm global_bpm = 0.0);

/// Beat frames (ascending, fractional for peak interpolation) by the
/// semi-Markov Viterbi over (beat frame, beat period).
std::vector<double> decode_beats(std::span<const float> onset_function, const TempoPath& tempo,
                                 const MultifeatureConfig& cfg = {});

/// Tracker stages after the onsets, on precomputed features (tests and tools
/// can call this with synthetic features).
Beats track_multifeature(const OnsetFeatures& features, Seconds duration_s, const MultifeatureConfig& cfg = {});
/// Whole-clip convenience for tests: samples at cfg.sample_rate.
Beats track_multifeature(std::span<const float> samples, const MultifeatureConfig& cfg = {});
/// The entry point: streams `stream` through the onset detector (the audio is
/// never kept), then decodes. stream.sample_rate() must equal cfg.sample_rate.
Beats track_multifeature(audio::MonoStream& stream, const MultifeatureConfig& cfg = {});

}  // namespace robodance::beat
