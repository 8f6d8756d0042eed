/// \file learned.hpp
/// The learned beat tracker: a small temporal convolutional network turns a
/// log-frequency spectrogram (100 frames/s) into beat and downbeat
/// activations; a dynamic Bayesian network over (beat period, position in the
/// beat) decodes them into beats (Böck, Krebs & Widmer, ISMIR 2014-2016; Böck
/// & Davies, ISMIR 2020). Offline it is Viterbi-decoded over the whole file;
/// live, the same state space is filtered forward frame by frame.
///
/// The network's weights are a versioned file (`data/beat_tcn.rdnn`, made by
/// `train/train_beat_model.sh`, compiled into the library at build time so
/// the command needs no data folder): the model is immutable once loaded, as
/// MuJoCo's mjModel; what changes as audio arrives lives in the streaming
/// objects.
///
/// \code
///   auto net = beat::BeatNetwork::load_default();
///   audio::MonoStream stream(path);
///   beat::Beats b = beat::track_learned(stream, *net);
/// \endcode
#pragma once
#include <complex>
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "robodance/beat/beats.hpp"
#include "robodance/beat/davies.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/units.hpp"

namespace robodance::audio {
class MonoStream;
}

namespace robodance::beat {

/// The network's input: log-compressed magnitudes of a log-spaced filterbank.
/// The values are part of a trained model (its file stores them and the
/// loader checks them), so change them only together with new weights.
struct SpectrogramConfig {
  int sample_rate = 44100;       ///< [Hz]
  int frame = 2048;              ///< Hann window [samples]
  int hop = 441;                 ///< 100 frames/s at 44.1 kHz
  double min_freq_hz = 30.0;     ///< lowest band edge
  double max_freq_hz = 17000.0;  ///< highest band edge (capped at Nyquist)
  int bands_per_octave = 12;
  double log_gain = 1000.0;      ///< log(1 + gain * band amplitude)
  double frame_rate_hz() const { return double(sample_rate) / hop; }
  /// Time of frame k's window centre: k / frame_rate + frame_offset_s().
  Seconds frame_offset_s() const { return double(hop - frame / 2) / sample_rate; }
  void validate() const;  ///< throws Error("spectrogram: <field> must be ..., got X")
};

struct FeatureMatrix;

/// Streaming log-filtered spectrogram: create once, push one hop, read one
/// frame of bands(). Allocates nothing per push.
class LogSpectrogram {
 public:
  explicit LogSpectrogram(const SpectrogramConfig& cfg = {});
  ~LogSpectrogram();
  LogSpectrogram(LogSpectrogram&&) noexcept;
  LogSpectrogram& operator=(LogSpectrogram&&) noexcept;

  int bands() const;
  const SpectrogramConfig& config() const;
  /// Feeds exactly cfg.hop samples; returns bands() values, valid until the next push.
  std::span<const float> push(std::span<const float> hop);
  /// The same from the hop's STFT frame, computed elsewhere with stft()'s
  /// settings (several trackers then share one STFT).
  std::span<const float> push_spectrum(std::span<const std::complex<float>> frame);
  StftConfig stft() const;  ///< the STFT push_spectrum() takes
  /// Feeds any number of samples (a decoder's blocks): appends a frame to
  /// `out` per complete hop and keeps the remainder for the next call.
  void push_samples(std::span<const float> samples, FeatureMatrix& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Frames x bands, row-major (frame t's bands at data[t * bands]).
struct FeatureMatrix {
  int bands = 0;
  std::vector<float> data;
  std::size_t frames() const { return bands > 0 ? data.size() / std::size_t(bands) : 0; }
  std::span<const float> frame(std::size_t t) const { return {data.data() + t * bands, std::size_t(bands)}; }
};
/// Whole-signal convenience: samples at cfg.sample_rate, one frame per full hop.
FeatureMatrix log_spectrogram(std::span<const float> samples, const SpectrogramConfig& cfg = {});

/// A tempo head's answer (Böck & Davies 2020's third output): for every
/// `stride` frames, the log probability of each beat period from
/// min_interval to min_interval + classes - 1 frames, judged from the
/// frames around it (a window as long as a training segment).
struct TempoActivation {
  int min_interval = 0;
  int classes = 0;               ///< 0: the network has no tempo head
  int stride = 100;              ///< frames per row
  std::vector<float> log_prob;   ///< rows x classes, row-major
  bool empty() const { return classes == 0 || log_prob.empty(); }
  std::size_t rows() const { return classes > 0 ? log_prob.size() / std::size_t(classes) : 0; }
  /// The nearest row's log probability of a beat period of `interval`
  /// frames; a period outside the classes gets the row's least likely class.
  float at(std::size_t frame, int interval) const;
  /// The most likely beat period [frames] of the row nearest `frame`.
  int most_likely_interval(std::size_t frame) const;
};

/// Per-frame network outputs in [0, 1].
struct Activations {
  double frame_rate_hz = 100.0;
  Seconds frame_offset_s = 0.0;  ///< time of frame 0
  std::vector<float> beat;
  std::vector<float> downbeat;
  TempoActivation tempo;         ///< empty unless the network has a tempo head
  std::size_t frames() const { return beat.size(); }
};

/// A trained network (immutable), or an ensemble of them: several networks
/// trained alike whose activations are averaged (their metrical-level slips
/// are partly independent, so the mean's peaks side with the level most of
/// them heard). The file format is documented in
/// src/beat/learned/network_file.cpp; load() checks the magic, the format
/// version, the header, every tensor's shape, the exact size and a checksum
/// (of the file and of each member), that an ensemble's members share their
/// features (a causal network may join offline ones: the ensemble then
/// looks ahead), and throws Error("PATH: problem") on the first fault.
class BeatNetwork {
 public:
  static std::shared_ptr<const BeatNetwork> load(const std::string& path);
  /// load() of a file's bytes already in memory; `name` stands for the file in errors.
  static std::shared_ptr<const BeatNetwork> load_bytes(const std::string& name, std::span<const unsigned char> bytes);
  /// The shipped model: the file $ROBODANCE_BEAT_MODEL names, else the
  /// weights compiled into the library from data/beat_tcn.rdnn. Loaded once.
  static std::shared_ptr<const BeatNetwork> load_default();
  /// The shipped causal model ($ROBODANCE_BEAT_MODEL_CAUSAL, else the
  /// compiled-in data/beat_tcn_causal.rdnn), for live tracking.
  static std::shared_ptr<const BeatNetwork> load_default_causal();

  ~BeatNetwork();
  const SpectrogramConfig& features() const;
  int bands() const;
  bool causal() const;            ///< output at frame t sees frames <= t only (every member's)
  bool has_tempo_head() const;    ///< (never in an ensemble)
  /// Frames each side (non-causal) or back (causal); an ensemble's widest
  /// member's (a causal member of an offline ensemble counts its look-back).
  int receptive_field() const;
  std::size_t parameters() const; ///< of all members
  std::size_t members() const;    ///< networks averaged (1: a single network)
  const std::string& description() const;  ///< what trained it (from the file; an ensemble's lists its members')

  /// Offline inference over a whole feature matrix (frames x bands()):
  /// the members' mean activations.
  Activations run(const FeatureMatrix& features) const;

  struct Weights;  ///< defined in the library
  const Weights& weights(std::size_t member = 0) const;

 private:
  BeatNetwork();
  std::vector<std::unique_ptr<Weights>> w_;
  std::string description_;
  friend struct NetworkLoader;
};

/// Causal streaming inference: create once per stream, push one feature
/// frame, read the two activations (an ensemble's mean). Needs a causal
/// network. Allocates nothing per push (ring buffers sized from the
/// receptive field).
class BeatNetworkStream {
 public:
  explicit BeatNetworkStream(std::shared_ptr<const BeatNetwork> net);
  ~BeatNetworkStream();
  BeatNetworkStream(BeatNetworkStream&&) noexcept;
  BeatNetworkStream& operator=(BeatNetworkStream&&) noexcept;
  struct Output {
    float beat, downbeat;
  };
  Output push(std::span<const float> frame);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The beat DBN (Krebs, Böck & Widmer, ISMIR 2015: a beat-pointer state
/// space with one tempo per beat period in frames) and its priors.
struct BeatDbnConfig {
  Bpm min_bpm = 55.0;               ///< tempo state range
  Bpm max_bpm = 215.0;
  /// Log-spaced beat periods (fewer when they round alike); 0: every whole
  /// number of frames in the range (82 at 100 frames/s), so a steady tempo
  /// between two states does not have to alternate between them.
  int tempo_states = 0;
  double transition_lambda = 100.0; ///< tempo change at a beat: p ~ exp(-lambda |T'/T - 1|)
  /// The 1/lambda of a beat period around a beat is "at a beat". madmom's 16;
  /// 24 measured better on the development sets (see README, DBN settings).
  int observation_lambda = 24;
  /// The beat region's width in frames for every tempo; 0: a 1/observation_lambda
  /// of each period (madmom). A network's activation peak is about as wide
  /// at any tempo, so a region that grows with the period lets a broad peak
  /// fill more of a slow tempo's beat states than of a fast one's, a lean
  /// to the slower level.
  int beat_region_frames = 0;
  /// Log-Gaussian tempo prior added to every frame's score: the metrical
  /// level the activations leave open (say 90 vs 180 BPM) goes to the tempo
  /// nearer prior_bpm. prior_weight 0 turns it off.
  /// Off by default: the best prior on the development sets (80 BPM, weight
  /// 0.03) halved the validation recordings' tempo (README, DBN settings).
  Bpm prior_bpm = 100.0;
  double prior_octaves = 1.0;       ///< the prior's standard deviation
  double prior_weight = 0.0;        ///< per frame, in log-probability units
  /// With a network's tempo head (Activations::tempo): its log probability
  /// of each state's beat period, times this, is added to every frame's
  /// score, so the level the beat activation leaves open goes to the tempo
  /// the head heard. 0 ignores the head.
  /// Off by default: a head trained on the frozen body of the network
  /// shipped before (10 blocks) helped the development sets at 0.05 (F
  /// 0.863 -> 0.888 held-out MIDI, 0.858 -> 0.902 synth) but not the
  /// validation recordings (0.586 -> 0.579, tempo Acc2 0.75 -> 0.25), so
  /// the shipped network has no head
  /// (README, "Tempo head").
  double tempo_head_weight = 0.0;
  /// Only the span from the first to the last frame whose activation reaches
  /// this is decoded, so no beat is placed in the silence before or after
  /// the music (madmom's threshold).
  float threshold = 0.05f;
  bool correct = true;              ///< a beat goes to the activation peak of its beat region (madmom's "correct")
  double frame_rate_hz = 100.0;
  void validate() const;  ///< throws Error("beat dbn: <field> must be ..., got X")
};

/// Offline Viterbi decoding of beat activations: beat frames (fractional,
/// peak-interpolated), ascending.
/// `tempo` (may be null or empty): a tempo head's answer over the same
/// frames, weighed by cfg.tempo_head_weight.
std::vector<double> decode_beats_dbn(std::span<const float> beat_activation, const BeatDbnConfig& cfg = {},
                                     const TempoActivation* heard_tempo = nullptr);

/// Meter and downbeats from the downbeat activation at the beats: a small HMM
/// over (meter, beat-in-bar) along the beats. Returns the meter (3 or 4) and
/// the indices of the beats that start a bar.
struct BarEstimate {
  int meter = 4;
  std::vector<std::size_t> downbeat_index;
};
BarEstimate decode_bars(std::span<const float> downbeat_activation, std::span<const double> beat_frames);
/// The bars of beats any tracker found, from a network's downbeat
/// activation at their times (decode_bars): sets b.meter and b.downbeats_s.
/// Leaves b as it is when the activations or the beats are too few for it.
void add_bars(const Activations& act, Beats& b);

/// Whether a frame's beat activation `a` is an onset: a peak (above the
/// frame before, not below the frame after) reaching `level`. The one rule
/// of the offline count and the live tracker's window.
inline bool is_activation_onset(float before, float a, float after, double level) {
  return a >= level && a > before && a >= after;
}
/// The onsets of a beat activation (is_activation_onset; the first and last
/// frames' missing neighbour counts as lower), counted up to `enough`.
int activation_onsets(std::span<const float> beat_activation, double level,
                      int enough = std::numeric_limits<int>::max());

/// Everything the learned tracker uses.
struct LearnedConfig {
  BeatDbnConfig dbn;
  double silence_activation = 0.05;  ///< below this everywhere: no beats (silence, not music)
  /// No band of any frame above this (log(1 + 1000 x) = 0.01: about -100 dB):
  /// digital silence, no beats, whatever the network's biases make of it.
  float silence_band = 0.01f;
  /// Fewer onsets than min_onsets in the file, an onset being a peak of the
  /// beat activation reaching onset_activation: no beat to follow, no beats.
  /// A steady tone, chord or hum has one or two (its start); every song of
  /// the development sets has at least 33 (README, "No beat in a steady sound").
  int min_onsets = 4;
  double onset_activation = 0.1;
  /// Throws Error("learned: <field> must be ..., got X"), or the DBN's own
  /// ("beat dbn: ..."). Checked when a tracker is made, before any audio.
  void validate() const;
};

/// From activations to Beats (times, BPM, tempo curve, meter, downbeats).
Beats beats_from_activations(const Activations& act, Seconds duration_s, const LearnedConfig& cfg = {});
/// The entry point: stream -> spectrogram -> network -> DBN. The stream's
/// sample rate must equal the network's.
Beats track_learned(audio::MonoStream& stream, const BeatNetwork& net, const LearnedConfig& cfg = {});
/// Whole clip at net.features().sample_rate (tests).
Beats track_learned(std::span<const float> samples, const BeatNetwork& net, const LearnedConfig& cfg = {});

/// The beat DBN filtered forward, one activation at a time (the online
/// half of madmom's DBN): after each push, the most likely tempo and the
/// frames until the next beat. Allocates nothing per push.
class BeatDbnFilter {
 public:
  explicit BeatDbnFilter(const BeatDbnConfig& cfg = {});
  ~BeatDbnFilter();
  BeatDbnFilter(BeatDbnFilter&&) noexcept;
  BeatDbnFilter& operator=(BeatDbnFilter&&) noexcept;
  void push(float beat_activation);
  std::int64_t frames() const;     ///< pushed so far
  double beat_period() const;      ///< of the most likely state [frames]
  Bpm bpm() const;
  /// Posterior mass of the tempi within 4 % of the most likely one.
  double confidence() const;
  /// Frames from the newest frame to the next beat the most likely state
  /// runs into (1..period).
  int frames_to_next_beat() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The causal learned tracker's parameters.
struct LearnedTrackerConfig {
  /// The offline decoder's settings but a beat region of 1/20 of the period:
  /// on the development sets as good as any lambda tried for the causal
  /// network (README, "The live filter's beat region"); and with the regions
  /// rounded up to whole frames, 64 BPM's is then less than twice 128 BPM's
  /// (5 frames against 3; 4 against 2 at 1/24), so the network's broad peaks
  /// on a kick-snare pattern no longer pull the filter to half tempo.
  BeatDbnConfig dbn = {.observation_lambda = 20};
  /// A beat is announced once, when the filtered state says it is due within
  /// this much of the audio heard so far, so a listener can act on it before
  /// it sounds. It is never revised.
  Seconds announce_ahead_s = 0.15;
  /// No announcement until the filter has heard this much (the first beats
  /// of a stream are guesses) and while the tempo posterior is this unsure:
  /// the mass of the most likely tempo's neighbourhood below min_confidence.
  Seconds warmup_s = 2.0;
  double min_confidence = 0.2;
  double min_beat_gap = 0.6;  ///< an announced beat closer than this x period to the last is a duplicate
  /// No announcement while no frame of the last quiet_s was heard: before
  /// the music starts and once it has stopped. The filter's posterior is
  /// normalised whatever it hears, and the network's biases give digital
  /// silence an activation of its own, so on silence the filter is as sure
  /// of some tempo as on music. A frame is heard when a band reaches
  /// silence_band (LearnedConfig's, about -100 dB) and its beat activation
  /// dbn.threshold: the offline decoder's two silence rules, causal. A few
  /// beat periods at the slowest tempo, so a quiet bar keeps the beat.
  Seconds quiet_s = 3.0;
  float silence_band = 0.01f;
  /// No announcement until the last onset_window_s held min_onsets onsets
  /// (peaks of the beat activation reaching onset_activation, seen a frame
  /// late; LearnedConfig's rule over a window): a steady tone or hum is
  /// heard, but has no beat. 30 s: in 10 s windows four held-out songs
  /// have a quiet stretch with fewer.
  int min_onsets = 4;
  float onset_activation = 0.1f;
  Seconds onset_window_s = 30.0;
  void validate() const;       ///< throws Error("learned tracker: <field> ...")
};

/// The learned method live: spectrogram -> causal network -> the beat DBN
/// filtered forward (madmom's online mode), one hop at a time. The beats it
/// returns are predictions of beats just ahead (announce_ahead_s). Shaped as
/// DaviesTracker: create once, push hops, read what each push announced.
class LearnedTracker {
 public:
  /// Throws Error when `net` looks ahead (it must be causal).
  explicit LearnedTracker(std::shared_ptr<const BeatNetwork> net, LearnedTrackerConfig cfg = {});
  ~LearnedTracker();
  LearnedTracker(LearnedTracker&&) noexcept;
  LearnedTracker& operator=(LearnedTracker&&) noexcept;

  int hop() const;          ///< samples per push
  int sample_rate() const;  ///< of the audio pushed
  /// Feeds exactly hop() samples; returns the beats announced by this push
  /// (usually none), valid until the next push. Allocates nothing.
  std::span<const TrackedBeat> push_audio(std::span<const float> hop);
  /// The same from the hop's STFT frame (LogSpectrogram::push_spectrum).
  std::span<const TrackedBeat> push_spectrum(std::span<const std::complex<float>> frame);
  StftConfig stft() const;  ///< the STFT push_spectrum() takes
  /// End of stream: announces nothing further (a prediction past the end is
  /// not a beat). Returns an empty span; for symmetry with DaviesTracker.
  std::span<const TrackedBeat> finish();

  Bpm bpm() const;            ///< the filtered tempo (0 before any music)
  double confidence() const;  ///< of that tempo, 0..1
  /// Whether it follows a beat now: past warmup_s, music heard in the last
  /// quiet_s, min_onsets onsets in the last onset_window_s, the tempo sure
  /// enough. Beats are announced only then.
  bool following() const;
  std::int64_t frames() const;
  /// The latest activations (for plots and tests).
  float last_beat_activation() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The causal tracker over a whole stream: the beats as it announced them.
Beats track_learned_causal(audio::MonoStream& stream, std::shared_ptr<const BeatNetwork> net,
                           const LearnedTrackerConfig& cfg = {});
Beats track_learned_causal(std::span<const float> samples, std::shared_ptr<const BeatNetwork> net,
                           const LearnedTrackerConfig& cfg = {});

}  // namespace robodance::beat
