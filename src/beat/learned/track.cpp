// track_learned: audio -> spectrogram -> network -> DBN -> beats, bars.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "../checks.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/beat/block_tracker.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {
namespace {

using detail::median;

// The downbeat activation's peak near a beat (the two are trained apart and
// may peak a frame apart).
float peak_near(std::span<const float> a, double frame) { return float(detail::accent(a, frame, 2)); }

}  // namespace

BarEstimate decode_bars(std::span<const float> down, std::span<const double> beats) {
  // States: (meter 3 or 4, beat in bar q); q advances by one each beat, the
  // meter or the bar phase changes rarely.
  constexpr std::array<int, 2> meters = {3, 4};
  constexpr int S = 7;  // 3 + 4
  constexpr double log_stay = -1e-4, log_switch = -12.0;
  BarEstimate out;
  const std::size_t B = beats.size();
  if (B < 2 * 4) return out;
  auto meter_of = [](int s) { return s < 3 ? 3 : 4; };
  auto pos_of = [](int s) { return s < 3 ? s : s - 3; };
  auto state = [](int meter, int q) { return meter == 3 ? q : 3 + q; };
  std::vector<std::array<double, S>> score(B);
  std::vector<std::array<std::int8_t, S>> back(B);
  auto emit = [&](std::size_t b, int s) {
    const double d = std::clamp(double(peak_near(down, beats[b])), 1e-4, 1.0 - 1e-4);
    return pos_of(s) == 0 ? std::log(d) : std::log(1.0 - d);
  };
  for (int s = 0; s < S; ++s) score[0][std::size_t(s)] = emit(0, s);
  for (std::size_t b = 1; b < B; ++b) {
    for (int s = 0; s < S; ++s) {
      double best = -std::numeric_limits<double>::infinity();
      int arg = 0;
      for (int r = 0; r < S; ++r) {
        const int expect = state(meter_of(r), (pos_of(r) + 1) % meter_of(r));
        const double v = score[b - 1][std::size_t(r)] + (expect == s ? log_stay : log_switch);
        if (v > best) best = v, arg = r;
      }
      score[b][std::size_t(s)] = best + emit(b, s);
      back[b][std::size_t(s)] = std::int8_t(arg);
    }
  }
  int s = int(std::max_element(score[B - 1].begin(), score[B - 1].end()) - score[B - 1].begin());
  std::vector<int> path(B);
  for (std::size_t b = B; b-- > 0;) {
    path[b] = s;
    if (b > 0) s = back[b][std::size_t(s)];
  }
  int count[2] = {0, 0};
  for (std::size_t b = 0; b < B; ++b) {
    ++count[meter_of(path[b]) == 3 ? 0 : 1];
    if (pos_of(path[b]) == 0) out.downbeat_index.push_back(b);
  }
  out.meter = count[0] > count[1] ? meters[0] : meters[1];
  return out;
}

void add_bars(const Activations& act, Beats& b) {
  if (act.downbeat.empty()) return;
  std::vector<double> frames;
  for (Seconds t : b.times_s) frames.push_back((t - act.frame_offset_s) * act.frame_rate_hz);
  const BarEstimate bars = decode_bars(act.downbeat, frames);
  if (bars.downbeat_index.empty()) return;  // too few beats to tell bars
  b.meter = bars.meter;
  b.downbeats_s.clear();
  for (std::size_t i : bars.downbeat_index) b.downbeats_s.push_back(b.times_s[i]);
}

int activation_onsets(std::span<const float> a, double level, int enough) {
  // Peaks, not rises through the level: dense music keeps the activation
  // above it between beats.
  constexpr float kNone = -std::numeric_limits<float>::infinity();
  int onsets = 0;
  const std::size_t n = a.size();
  for (std::size_t t = 0; t < n && onsets < enough; ++t)
    onsets += is_activation_onset(t > 0 ? a[t - 1] : kNone, a[t], t + 1 < n ? a[t + 1] : kNone, level);
  return onsets;
}

void LearnedConfig::validate() const {
  dbn.validate();
  const util::Checks require{"learned"};
  require(min_onsets >= 1 && min_onsets <= 1000, "min_onsets", "in 1..1000", min_onsets);
  require(onset_activation >= 0.0 && onset_activation < 1.0, "onset_activation", "in [0, 1)", onset_activation);
}

Beats beats_from_activations(const Activations& act, Seconds duration_s, const LearnedConfig& cfg) {
  cfg.validate();
  Beats out;
  out.duration_s = duration_s;
  const float peak = act.beat.empty() ? 0.0f : *std::max_element(act.beat.begin(), act.beat.end());
  if (peak < cfg.silence_activation || activation_onsets(act.beat, cfg.onset_activation, cfg.min_onsets) < cfg.min_onsets) {
    out.silent = true;
    return out;
  }
  BeatDbnConfig dcfg = cfg.dbn;
  dcfg.frame_rate_hz = act.frame_rate_hz;
  const std::vector<double> frames = decode_beats_dbn(act.beat, dcfg, &act.tempo);
  std::vector<double> kept;
  for (double f : frames) {
    const double t = f / act.frame_rate_hz + act.frame_offset_s;
    if (t >= 0.0 && t <= duration_s) out.times_s.push_back(t), kept.push_back(f);
  }
  if (out.times_s.size() < 2) return out;
  std::vector<double> ibi;
  for (std::size_t k = 1; k < out.times_s.size(); ++k) ibi.push_back(out.times_s[k] - out.times_s[k - 1]);
  out.bpm = 60.0 / median(ibi);
  // Local tempo at each beat: median of the (up to) five surrounding intervals.
  for (std::size_t k = 0; k < out.times_s.size(); ++k) {
    const std::size_t lo = k >= 3 ? k - 3 : 0, hi = std::min(ibi.size(), k + 2);
    out.tempo_curve.push_back({out.times_s[k], 60.0 / median({ibi.begin() + long(lo), ibi.begin() + long(hi)})});
  }
  const BarEstimate bars = decode_bars(act.downbeat, kept);
  out.meter = bars.meter;
  for (std::size_t i : bars.downbeat_index) out.downbeats_s.push_back(out.times_s[i]);
  return out;
}

namespace {
Beats decode(const FeatureMatrix& m, Seconds duration_s, const BeatNetwork& net, const LearnedConfig& cfg,
             Activations* keep = nullptr) {
  if (m.data.empty() || *std::max_element(m.data.begin(), m.data.end()) < cfg.silence_band) {
    Beats out;
    out.duration_s = duration_s;
    out.silent = true;
    return out;
  }
  Activations act = net.run(m);
  Beats out = beats_from_activations(act, duration_s, cfg);
  if (keep) *keep = std::move(act);
  return out;
}

// The spectrogram as the blocks come; the network and the DBN at the end.
class LearnedBlocks final : public BlockTracker {
 public:
  LearnedBlocks(const BeatNetwork& net, std::shared_ptr<const BeatNetwork> owner, const LearnedConfig& cfg,
                Activations* keep = nullptr)
      : net_(net), owner_(std::move(owner)), cfg_((cfg.validate(), cfg)), spec_(net.features()), keep_(keep) {}
  int sample_rate() const override { return net_.features().sample_rate; }
  void push(std::span<const float> samples) override {
    samples_ += samples.size();
    spec_.push_samples(samples, m_);
  }
  void expect(Seconds duration_s) override {
    const double frames = duration_s * net_.features().frame_rate_hz() + 2.0;
    m_.data.reserve(std::size_t(frames) * std::size_t(spec_.bands()));
  }
  std::optional<StftConfig> spectrum() const override { return spec_.stft(); }
  void push_spectrum(std::span<const std::complex<float>> frame) override {
    samples_ += std::size_t(net_.features().hop);
    const auto bands = spec_.push_spectrum(frame);
    m_.data.insert(m_.data.end(), bands.begin(), bands.end());
  }
  Beats finish() override {
    m_.bands = spec_.bands();  // a stream too short for one hop still has bands
    return decode(m_, double(samples_) / net_.features().sample_rate, net_, cfg_, keep_);
  }

 private:
  const BeatNetwork& net_;
  std::shared_ptr<const BeatNetwork> owner_;  ///< null when the caller keeps net_ alive (track_learned)
  LearnedConfig cfg_;
  LogSpectrogram spec_;
  FeatureMatrix m_;
  std::size_t samples_ = 0;
  Activations* keep_;
};
}  // namespace

Beats track_learned(audio::MonoStream& stream, const BeatNetwork& net, const LearnedConfig& cfg) {
  const SpectrogramConfig& sc = net.features();
  if (stream.sample_rate() != sc.sample_rate)
    throw Error("learned tracker", "stream at " + std::to_string(stream.sample_rate()) + " Hz, the network needs " +
                                       std::to_string(sc.sample_rate));
  LearnedBlocks tracker(net, nullptr, cfg);
  return track_blocks(stream, tracker);
}

std::unique_ptr<BlockTracker> learned_block_tracker(std::shared_ptr<const BeatNetwork> net, const LearnedConfig& cfg,
                                                    Activations* keep) {
  const BeatNetwork& n = *net;
  return std::make_unique<LearnedBlocks>(n, std::move(net), cfg, keep);
}

Beats track_learned(std::span<const float> samples, const BeatNetwork& net, const LearnedConfig& cfg) {
  cfg.validate();
  return decode(log_spectrogram(samples, net.features()), double(samples.size()) / net.features().sample_rate, net,
                cfg);
}

}  // namespace robodance::beat
