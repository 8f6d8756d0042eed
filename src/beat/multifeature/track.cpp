// track_multifeature: features -> onset function -> tempo path -> beats ->
// tempo curve, meter, downbeats.
#include <algorithm>
#include <cmath>

#include "../checks.hpp"
#include "detail.hpp"

namespace robodance::beat {

int flux_onsets(const OnsetFeatures& f, double level, int enough) {
  // Peaks, not frames above: loud dense music and noise stay above throughout.
  const long n = long(f.frames());
  auto flux = [&](long t) { return f.low[std::size_t(t)] + f.mid[std::size_t(t)] + f.high[std::size_t(t)]; };
  int onsets = 0;
  for (long t = 0; t < n && onsets < enough; ++t) {
    const float v = flux(t);
    if (!(v >= level)) continue;
    bool peak = true;
    for (long u = std::max(0L, t - 2); u <= std::min(n - 1, t + 2) && peak; ++u)
      peak = u == t || (u < t ? flux(u) < v : flux(u) <= v);
    onsets += peak;
  }
  return onsets;
}

namespace {
using detail::median;

// Sub-frame beat position: the onset-function peak within +-radius frames,
// refined by a parabola through it and its neighbours (a beat's timing is
// finer than the 10 ms hop, and the tempo is measured from these).
double refine(std::span<const float> odf, double frame, int radius) {
  const long n = long(odf.size());
  const long c = std::lround(frame);
  long best = c;
  for (long i = std::max(1L, c - radius); i <= std::min(n - 2, c + radius); ++i)
    if (odf[std::size_t(i)] > odf[std::size_t(best)]) best = i;
  if (best < 1 || best > n - 2 || !(odf[std::size_t(best)] > 0.0f)) return frame;
  const double a = odf[std::size_t(best - 1)], b = odf[std::size_t(best)], d = odf[std::size_t(best + 1)];
  const double den = a - 2.0 * b + d;
  const double off = den < 0.0 ? std::clamp(0.5 * (a - d) / den, -0.5, 0.5) : 0.0;
  return double(best) + off;
}
}  // namespace

Beats track_multifeature(const OnsetFeatures& f, Seconds duration_s, const MultifeatureConfig& cfg) {
  cfg.validate();
  Beats out;
  out.duration_s = duration_s;
  // Silence has no onset above roughly -60 dB, a steady tone one, its start.
  if (flux_onsets(f, cfg.track.silence_flux, cfg.track.min_onsets) < cfg.track.min_onsets) {
    out.silent = true;
    return out;
  }
  const std::vector<float> odf = onset_function(f, cfg);
  TempoPath tempo = estimate_tempo_path(odf, cfg);
  if (tempo.period_frames.empty()) return out;
  std::vector<double> frames = decode_beats(odf, tempo, cfg);
  // Metrical level: at most cfg.level.max_moves moves, never back.
  double last_factor = 1.0;
  for (int move = 0; move < cfg.level.max_moves; ++move) {
    const detail::LevelStats st = detail::level_stats(f, odf, frames, cfg);
    const double factor = detail::level_change(st, tempo.global_bpm, cfg.level);
    if (factor == 1.0 || factor * last_factor == 1.0) break;
    if (factor == 1.5) {
      // A slower level lands on onsets trivially (it picks a subset), so the
      // faster candidate is taken whenever it lands on more of them than now.
      bool moved = false;
      for (double fac : {1.5, 2.0 / 3.0}) {
        TempoPath t = estimate_tempo_path(odf, cfg, tempo.global_bpm * fac);
        std::vector<double> b = decode_beats(odf, t, cfg);
        const double on = detail::level_stats(f, odf, b, cfg).onbeat;
        if (on > st.onbeat + cfg.level.move_margin) {
          tempo = std::move(t);
          frames = std::move(b);
          moved = true;
          break;
        }
      }
      if (!moved) break;
      last_factor = factor;
      continue;
    }
    last_factor = factor;
    tempo = estimate_tempo_path(odf, cfg, tempo.global_bpm * factor);
    frames = decode_beats(odf, tempo, cfg);
  }
  const double fps = f.frame_rate_hz;
  std::vector<bool> kept(frames.size(), false);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double t = refine(odf, frames[k], cfg.track.refine_frames) / fps - cfg.latency_s;
    if (t >= 0.0 && t <= duration_s) out.times_s.push_back(t), kept[k] = true;
  }
  if (out.times_s.size() < 2) {
    out.bpm = tempo.global_bpm;
    return out;
  }
  std::vector<double> ibi;
  for (std::size_t k = 1; k < out.times_s.size(); ++k) ibi.push_back(out.times_s[k] - out.times_s[k - 1]);
  out.bpm = 60.0 / median(ibi);
  // Local tempo at each beat: median of the (up to) curve_intervals surrounding
  // intervals, so one late beat does not show as a tempo change.
  const std::size_t width = std::size_t(cfg.track.curve_intervals), before = (width + 1) / 2;
  for (std::size_t k = 0; k < out.times_s.size(); ++k) {
    const std::size_t lo = k >= before ? k - before : 0, hi = std::min(ibi.size(), k + width - before);
    out.tempo_curve.push_back({out.times_s[k], 60.0 / median({ibi.begin() + long(lo), ibi.begin() + long(hi)})});
  }
  const detail::MeterEstimate m = detail::estimate_meter(f, frames, cfg.meter);
  out.meter = m.meter;
  if (frames.size() >= std::size_t(cfg.meter.min_beats)) {
    std::size_t index = 0;  // into times_s
    for (std::size_t k = 0; k < frames.size(); ++k) {
      if (!kept[k]) continue;
      if (k >= std::size_t(m.first_downbeat) && (k - std::size_t(m.first_downbeat)) % std::size_t(m.meter) == 0)
        out.downbeats_s.push_back(out.times_s[index]);
      ++index;
    }
  }
  return out;
}

Beats track_multifeature(std::span<const float> samples, const MultifeatureConfig& cfg) {
  MultifeatureOnset onset(cfg);
  onset.reserve(samples.size() / std::size_t(cfg.hop) + 1);
  onset.push_samples(samples);
  return track_multifeature(onset.features(), double(samples.size()) / cfg.sample_rate, cfg);
}

}  // namespace robodance::beat
