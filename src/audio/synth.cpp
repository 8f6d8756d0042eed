// The example music: a beat grid first, then an arrangement of drum, bass and
// pad events placed on it, each rendered by a small voice into one mix bus.
#include "robodance/audio/synth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::audio {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr int kStepsPerBeat = 4;   // the arrangement's grid is sixteenth notes
constexpr int kBarsPerPhrase = 4;  // one chord per bar, four chords a phrase

constexpr util::Checks require{"synth"};

bool tempo_ok(double bpm) { return std::isfinite(bpm) && bpm >= 30.0 && bpm <= 300.0; }

void validate(const SynthConfig& c) {
  require(tempo_ok(c.bpm), "bpm", "in 30..300", c.bpm);
  require(std::isfinite(c.duration_s) && c.duration_s > 0.0 && c.duration_s <= 3600.0,
          "duration_s", "in (0, 3600]", c.duration_s);
  require(c.sample_rate >= 8000 && c.sample_rate <= 192000,
          "sample_rate", "in 8000..192000 Hz", c.sample_rate);
  require(c.beats_per_bar >= 2 && c.beats_per_bar <= 12,
          "beats_per_bar", "in 2..12", c.beats_per_bar);
  require(std::isfinite(c.first_beat_s) && c.first_beat_s >= 0.0 && c.first_beat_s < c.duration_s,
          "first_beat_s", "in [0, duration_s)", c.first_beat_s);
  require(c.bpm_end == 0.0 || tempo_ok(c.bpm_end), "bpm_end", "0 or in 30..300", c.bpm_end);
  require(c.step_bpm == 0.0 || tempo_ok(c.step_bpm), "step_bpm", "0 or in 30..300", c.step_bpm);
  require(std::isfinite(c.step_s) && c.step_s >= 0.0, "step_s", ">= 0", c.step_s);
  require(std::isfinite(c.peak) && c.peak > 0.0 && c.peak < 0.9, "peak", "in (0, 0.9)", c.peak);
}

// ---- randomness: std::mt19937 is specified bit for bit; the distributions are not.
class Rng {
 public:
  explicit Rng(unsigned seed) : gen_(seed) {}
  double uniform() { return double(gen_() >> 8) / 16777216.0; }  // [0, 1), 24 bits
  double white() { return 2.0 * uniform() - 1.0; }
  bool chance(double p) { return uniform() < p; }
  unsigned pick(unsigned n) { return unsigned(gen_() % n); }
  double humanise(double velocity) { return velocity * (1.0 + 0.16 * (uniform() - 0.5)); }

 private:
  std::mt19937 gen_;
};

// ---- the beat grid and musical time
// Positions in beats (2.5 = the "and" of the third beat) map to seconds by
// linear interpolation between grid beats: a tempo change moves every
// subdivision with it.
class BeatMap {
 public:
  explicit BeatMap(std::vector<Seconds> grid) : grid_(std::move(grid)) {}
  Seconds at(double pos_beats) const {
    const double k = std::floor(pos_beats);
    const std::size_t i = std::min(std::size_t(std::max(k, 0.0)), grid_.size() - 2);
    return grid_[i] + (pos_beats - double(i)) * (grid_[i + 1] - grid_[i]);
  }
  Seconds span(double pos_beats, double beats) const { return at(pos_beats + beats) - at(pos_beats); }

 private:
  std::vector<Seconds> grid_;
};

// ---- DSP building blocks
// Topology-preserving state-variable filter (Zavalishin): stable for any
// cutoff, so envelopes may sweep it per sample.
class Svf {
 public:
  Svf(double cutoff_hz, double q, int sample_rate) : fs_(sample_rate) { tune(cutoff_hz, q); }
  void tune(double cutoff_hz, double q) {
    const double fc = std::clamp(cutoff_hz, 10.0, 0.45 * fs_);
    const double g = std::tan(std::numbers::pi * fc / fs_);
    k_ = 1.0 / q;
    a1_ = 1.0 / (1.0 + g * (g + k_));
    a2_ = g * a1_;
    a3_ = g * a2_;
  }
  struct Out {
    double low, band, high;
  };
  Out step(double v0) {
    const double v3 = v0 - ic2_;
    const double v1 = a1_ * ic1_ + a2_ * v3;
    const double v2 = ic2_ + a2_ * ic1_ + a3_ * v3;
    ic1_ = 2.0 * v1 - ic1_;
    ic2_ = 2.0 * v2 - ic2_;
    return {v2, v1, v0 - k_ * v1 - v2};
  }

 private:
  double fs_, k_ = 1, a1_ = 0, a2_ = 0, a3_ = 0, ic1_ = 0, ic2_ = 0;
};

// Band-limited sawtooth (polyBLEP) so the bass and pad do not alias.
class Saw {
 public:
  Saw(double freq_hz, int sample_rate, double phase = 0.0) : dt_(freq_hz / sample_rate), phase_(phase) {}
  double step() {
    double v = 2.0 * phase_ - 1.0 - blep(phase_);
    phase_ += dt_;
    if (phase_ >= 1.0) phase_ -= 1.0;
    return v;
  }

 private:
  double blep(double t) const {
    if (t < dt_) {
      t /= dt_;
      return t + t - t * t - 1.0;
    }
    if (t > 1.0 - dt_) {
      t = (t - 1.0) / dt_;
      return t * t + t + t + 1.0;
    }
    return 0.0;
  }
  double dt_, phase_;
};

double midi_hz(int note) { return 440.0 * std::pow(2.0, (note - 69) / 12.0); }

// The mix bus; voices add into it, anything past the end is dropped.
class Bus {
 public:
  Bus(std::size_t frames, int sample_rate) : mix_(frames, 0.0), fs_(sample_rate) {}
  int fs() const { return fs_; }
  std::int64_t index(Seconds t) const { return std::llround(t * fs_); }
  // Samples a voice starting at `start` may write.
  std::int64_t room(std::int64_t start, Seconds length_s) const {
    return std::clamp<std::int64_t>(std::int64_t(mix_.size()) - start, 0, std::llround(length_s * fs_));
  }
  void add(std::int64_t n, double v) { mix_[std::size_t(n)] += v; }
  std::vector<double>& samples() { return mix_; }

 private:
  std::vector<double> mix_;
  int fs_;
};

// ---- voices
void kick(Bus& bus, Seconds t0, double vel, Rng& rng) {
  const int fs = bus.fs();
  const std::int64_t n0 = bus.index(t0), n = bus.room(n0, 0.45);
  Svf click(2500.0, 0.7, fs);
  double phase = 0.0;
  for (std::int64_t i = 0; i < n; ++i) {
    const double t = double(i) / fs;
    phase += kTwoPi * (45.0 + 110.0 * std::exp(-t / 0.03)) / fs;  // the pitch drop is the "thump"
    const double body = std::sin(phase) * std::exp(-t / 0.2) * std::min(1.0, t / 0.0005);
    const double beater = t < 0.02 ? 0.5 * click.step(rng.white()).low * std::exp(-t / 0.004) : 0.0;
    bus.add(n0 + i, vel * std::tanh(1.4 * (body + beater)));
  }
}

void snare(Bus& bus, Seconds t0, double vel, Rng& rng) {
  const int fs = bus.fs();
  const std::int64_t n0 = bus.index(t0), n = bus.room(n0, 0.3);
  Svf wires(3800.0, 0.8, fs);
  for (std::int64_t i = 0; i < n; ++i) {
    const double t = double(i) / fs;
    const double shell = 0.5 * std::sin(kTwoPi * 185.0 * t) * std::exp(-t / 0.05) +
                         0.3 * std::sin(kTwoPi * 330.0 * t) * std::exp(-t / 0.03);
    const double rattle = 1.6 * wires.step(rng.white()).band * std::exp(-t / 0.07);
    bus.add(n0 + i, vel * (shell + rattle) * std::min(1.0, t / 0.0005));
  }
}

void hihat(Bus& bus, Seconds t0, double vel, bool open, Rng& rng) {
  const int fs = bus.fs();
  const double decay_s = open ? 0.12 : 0.018;
  const std::int64_t n0 = bus.index(t0), n = bus.room(n0, 6.0 * decay_s);
  Svf low_cut(open ? 6000.0 : 7000.0, 0.7, fs), air(11000.0, 0.9, fs);
  for (std::int64_t i = 0; i < n; ++i) {
    const double t = double(i) / fs;
    const double hiss = low_cut.step(rng.white()).high;
    bus.add(n0 + i, vel * (0.6 * hiss + 0.8 * air.step(hiss).band) * std::exp(-t / decay_s));
  }
}

// A saw through a resonant low-pass whose cutoff falls after the attack (the
// "pluck"), plus a sine at the same pitch for the fundamental.
void bass_note(Bus& bus, Seconds t0, Seconds gate_s, int note, double vel) {
  const int fs = bus.fs();
  const double f = midi_hz(note), release_s = 0.03;
  const std::int64_t n0 = bus.index(t0), n = bus.room(n0, gate_s + 5.0 * release_s);
  Saw saw(f, fs);
  Svf filter(800.0, 2.0, fs);
  double sub_phase = 0.0;
  for (std::int64_t i = 0; i < n; ++i) {
    const double t = double(i) / fs;
    filter.tune(f * 2.0 + 1600.0 * vel * std::exp(-t / 0.07), 2.0);
    sub_phase += kTwoPi * f / fs;
    const double env = std::min(1.0, t / 0.003) * (t < gate_s ? 1.0 : std::exp(-(t - gate_s) / release_s));
    bus.add(n0 + i, vel * env * (0.5 * filter.step(saw.step()).low + 0.5 * std::sin(sub_phase)));
  }
}

// Detuned saw pairs, low-passed, slow attack: harmony without onsets of its own.
void pad_chord(Bus& bus, Seconds t0, Seconds gate_s, const std::array<int, 3>& notes, double level) {
  const int fs = bus.fs();
  const double attack_s = 0.08, release_s = 0.25;
  const std::int64_t n0 = bus.index(t0), n = bus.room(n0, gate_s + 4.0 * release_s);
  for (std::size_t v = 0; v < notes.size(); ++v) {
    const double f = midi_hz(notes[v]);
    Saw a(f * 1.004, fs, 0.1 * double(v)), b(f * 0.996, fs, 0.5 + 0.1 * double(v));
    Svf warm(1400.0, 0.7, fs);
    for (std::int64_t i = 0; i < n; ++i) {
      const double t = double(i) / fs;
      const double env = std::min(1.0, t / attack_s) * (t < gate_s ? 1.0 : std::exp(-(t - gate_s) / release_s));
      bus.add(n0 + i, level * env * warm.step(0.5 * (a.step() + b.step())).low);
    }
  }
}

// A short plucked chord on an off-beat: the syncopation a listener hears.
void stab(Bus& bus, Seconds t0, const std::array<int, 3>& notes, double vel) {
  const int fs = bus.fs();
  const std::int64_t n0 = bus.index(t0), n = bus.room(n0, 0.35);
  for (int note : notes) {
    Saw saw(midi_hz(note + 12), fs);
    Svf body(1800.0, 1.2, fs);
    for (std::int64_t i = 0; i < n; ++i) {
      const double t = double(i) / fs;
      bus.add(n0 + i, vel * std::min(1.0, t / 0.002) * std::exp(-t / 0.09) * body.step(saw.step()).band);
    }
  }
}

// ---- the arrangement
struct Chord {
  int degree;  // semitones above the key's root
  bool minor;
};
struct BassHit {
  int step, length, interval;  // in sixteenths within a 4-beat cell; semitones above the chord root
};

constexpr std::array<std::array<Chord, kBarsPerPhrase>, 4> kProgressions{{
    {{{0, true}, {8, false}, {3, false}, {10, false}}},  // i VI III VII
    {{{0, true}, {5, true}, {10, false}, {3, false}}},   // i iv VII III
    {{{0, true}, {10, false}, {8, false}, {10, false}}}, // i VII VI VII
    {{{0, true}, {7, true}, {8, false}, {5, true}}},     // i v VI iv
}};

constexpr std::array<std::array<BassHit, 6>, 3> kBassRhythms{{
    {{{0, 3, 0}, {3, 3, 0}, {6, 2, 12}, {8, 3, 0}, {11, 3, 7}, {14, 2, 12}}},   // 3+3+2 over each half
    {{{0, 2, 0}, {3, 1, 0}, {4, 2, 12}, {7, 3, 0}, {10, 2, 7}, {12, 3, 10}}},   // pushed sixteenths
    {{{0, 4, 0}, {6, 2, 0}, {8, 2, 7}, {10, 2, 0}, {12, 2, 12}, {14, 2, 10}}},  // rolling
}};

struct Song {
  int root_note;  // the bass register's tonic, E1..D#2
  const std::array<Chord, kBarsPerPhrase>* progression;
  const std::array<BassHit, 6>* bass;
};

Song choose_song(Rng& rng) {
  return {28 + int(rng.pick(12)), &kProgressions[rng.pick(unsigned(kProgressions.size()))],
          &kBassRhythms[rng.pick(unsigned(kBassRhythms.size()))]};
}

std::array<int, 3> triad(int root_note, Chord c) {
  const int r = 52 + ((root_note + c.degree - 52) % 12 + 12) % 12;  // voiced in E3..D#4
  return {r, r + (c.minor ? 3 : 4), r + 7};
}

void play_drums(Bus& bus, const BeatMap& map, int bar, int beats_per_bar, Rng& rng) {
  const double bar_pos = double(bar) * beats_per_bar;
  for (int b = 0; b < beats_per_bar; ++b) {
    const double pos = bar_pos + b;
    const bool kick_beat = b == 0 || (beats_per_bar % 2 == 0 && b % 2 == 0);
    if (kick_beat)
      kick(bus, map.at(pos), rng.humanise(1.0), rng);
    else
      snare(bus, map.at(pos), rng.humanise(0.85), rng);
    hihat(bus, map.at(pos), rng.humanise(0.7), false, rng);
    const bool open = b == beats_per_bar - 1 && rng.chance(0.4);
    hihat(bus, map.at(pos + 0.5), rng.humanise(open ? 0.45 : 0.5), open, rng);
    for (double ghost : {0.25, 0.75})
      if (rng.chance(0.3)) hihat(bus, map.at(pos + ghost), rng.humanise(0.22), false, rng);
  }
  // Syncopation: a kick on the "and" of three, ghost snares, a fill to close the phrase.
  if (beats_per_bar >= 4 && rng.chance(0.6)) kick(bus, map.at(bar_pos + 2.5), rng.humanise(0.6), rng);
  if (rng.chance(0.35)) snare(bus, map.at(bar_pos + (rng.chance(0.5) ? 1.75 : 3.25)), rng.humanise(0.22), rng);
  if (bar % kBarsPerPhrase == kBarsPerPhrase - 1)
    for (int s = 1; s < kStepsPerBeat; ++s)
      snare(bus, map.at(bar_pos + beats_per_bar - 1 + double(s) / kStepsPerBeat), rng.humanise(0.2 + 0.1 * s), rng);
}

void play_bass(Bus& bus, const BeatMap& map, int bar, int beats_per_bar, const Song& song, Rng& rng) {
  const Chord chord = (*song.progression)[std::size_t(bar % kBarsPerPhrase)];
  int root = song.root_note + chord.degree;
  if (root > 40) root -= 12;  // keep the line under ~80 Hz
  const int steps_in_bar = beats_per_bar * kStepsPerBeat, cell = 4 * kStepsPerBeat;
  for (int offset = 0; offset < steps_in_bar; offset += cell)
    for (const BassHit& h : *song.bass) {
      const int step = offset + h.step;
      if (step >= steps_in_bar) continue;
      const int length = std::min(h.length, steps_in_bar - step);
      const double pos = double(bar) * beats_per_bar + double(step) / kStepsPerBeat;
      const double gate_s = 0.85 * map.span(pos, double(length) / kStepsPerBeat);
      bass_note(bus, map.at(pos), gate_s, root + h.interval, rng.humanise(step % kStepsPerBeat == 0 ? 0.9 : 0.75));
    }
}

void play_chords(Bus& bus, const BeatMap& map, int bar, int beats_per_bar, const Song& song, Rng& rng) {
  const auto notes = triad(song.root_note, (*song.progression)[std::size_t(bar % kBarsPerPhrase)]);
  const double bar_pos = double(bar) * beats_per_bar;
  pad_chord(bus, map.at(bar_pos), map.span(bar_pos, beats_per_bar), notes, 0.07);
  if (bar % 2 == 1 && rng.chance(0.6)) stab(bus, map.at(bar_pos + 1.5), notes, rng.humanise(0.35));
}

// DC blocker, gentle bus saturation (glues the mix, never clips), fade-out of
// the cut at the end, then exact peak normalisation.
std::vector<float> master(std::vector<double>& mix, int sample_rate, double peak) {
  const double r = std::exp(-kTwoPi * 20.0 / sample_rate);
  double x1 = 0.0, y1 = 0.0, top = 0.0;
  for (double& x : mix) {
    const double y = x - x1 + r * y1;
    x1 = x;
    y1 = y;
    x = y;
    top = std::max(top, std::abs(y));
  }
  const std::size_t fade = std::min(mix.size(), std::size_t(0.01 * sample_rate));
  for (std::size_t i = 0; i < fade; ++i) mix[mix.size() - 1 - i] *= double(i) / double(fade);
  std::vector<float> out(mix.size(), 0.0f);
  if (top <= 0.0) return out;
  constexpr double drive = 1.6;
  double top_after = 0.0;
  for (double& x : mix) {
    x = std::tanh(drive * x / top);
    top_after = std::max(top_after, std::abs(x));
  }
  if (top_after <= 0.0) return out;
  for (std::size_t i = 0; i < mix.size(); ++i) out[i] = float(mix[i] * (peak / top_after));
  return out;
}

}  // namespace

std::vector<Seconds> synth_beat_grid(const SynthConfig& cfg, int past_end) {
  validate(cfg);
  const double t_first = cfg.first_beat_s, t_last = cfg.duration_s;
  const bool ramp = cfg.bpm_end > 0.0 && cfg.bpm_end != cfg.bpm;
  auto tempo_at = [&](Seconds t) {
    const double u = std::clamp((t - t_first) / (t_last - t_first), 0.0, 1.0);
    return cfg.bpm + (cfg.bpm_end - cfg.bpm) * u;
  };
  std::vector<Seconds> grid;
  bool stepped = false;
  int after_end = 0;
  Seconds t = t_first;
  for (long k = 0;; ++k) {
    if (t >= cfg.duration_s && after_end++ >= past_end) break;
    grid.push_back(t);
    if (cfg.step_bpm > 0.0 && !stepped && k % cfg.beats_per_bar == 0 && t >= cfg.step_s) stepped = true;
    double period_s = 60.0 / (stepped ? cfg.step_bpm : cfg.bpm);
    if (ramp && !stepped)
      // For a tempo linear in time, one beat of phase passes in dt = 60 / tempo(t + dt/2)
      // exactly (the midpoint rule is exact for a linear integrand): iterate to it.
      for (int it = 0; it < 20; ++it) period_s = 60.0 / tempo_at(t + 0.5 * period_s);
    t += period_s;
  }
  return grid;
}

SynthTrack synth_track(const SynthConfig& cfg) {
  validate(cfg);
  const int bpb = cfg.beats_per_bar;
  std::vector<Seconds> grid = synth_beat_grid(cfg, 2 * bpb);  // the last bar's events reach past the end
  SynthTrack track;
  track.sample_rate = cfg.sample_rate;
  for (std::size_t k = 0; k < grid.size() && grid[k] < cfg.duration_s; ++k) {
    track.beats_s.push_back(grid[k]);
    if (k % std::size_t(bpb) == 0) track.downbeats_s.push_back(grid[k]);
  }
  const BeatMap map(std::move(grid));
  Bus bus(std::size_t(std::llround(cfg.duration_s * cfg.sample_rate)), cfg.sample_rate);
  Rng rng(cfg.seed);
  const Song song = choose_song(rng);
  for (std::size_t bar = 0; bar < track.downbeats_s.size(); ++bar) {
    play_drums(bus, map, int(bar), bpb, rng);
    play_bass(bus, map, int(bar), bpb, song, rng);
    play_chords(bus, map, int(bar), bpb, song, rng);
  }
  track.samples = master(bus.samples(), cfg.sample_rate, cfg.peak);
  return track;
}

}  // namespace robodance::audio
