// The tempo path: Viterbi over tempo states per tempogram window, kept within
// an octave-safe band around the global tempo so it follows drift and steps
// but never flips metrical level.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "detail.hpp"

namespace robodance::beat {

TempoPath estimate_tempo_path(std::span<const float> odf, const MultifeatureConfig& cfg, Bpm global_bpm) {
  cfg.validate();
  const double fps = cfg.frame_rate_hz();
  TempoPath path;
  const detail::Tempogram tg = detail::compute_tempogram(odf, fps, cfg);
  if (tg.windows == 0) return path;
  std::size_t global = 0;
  if (global_bpm > 0.0) {
    const double s = std::round(cfg.tempo_states_per_octave * std::log2(global_bpm / cfg.min_bpm));
    global = std::size_t(std::clamp(s, 0.0, double(tg.bpm.size() - 1)));
  } else {
    global = detail::choose_global_state(tg, odf, fps, cfg);
  }
  path.global_bpm = tg.bpm[global];

  // A step change of up to ~45 % either side of the global tempo (path_band_octaves).
  const int band = int(std::ceil(cfg.tempo.path_band_octaves * cfg.tempo_states_per_octave));
  const int lo = std::max(0, int(global) - band);
  const int hi = std::min(int(tg.bpm.size()) - 1, int(global) + band);
  const int n = hi - lo + 1;
  const double drift_states = cfg.tempo_drift_octaves * cfg.tempo_states_per_octave;
  const double obs_scale = cfg.tempo.observation_weight;  // salience -> log-likelihood

  std::vector<double> score(n), next(n);
  std::vector<std::uint16_t> back(tg.windows * std::size_t(n));
  auto observe = [&](std::size_t w, std::vector<double>& out) {
    const auto row = tg.row(w);
    double mx = 0.0;
    for (int i = 0; i < n; ++i) mx = std::max(mx, double(row[lo + i]));
    for (int i = 0; i < n; ++i) {
      const double oct = std::log2(tg.bpm[lo + i] / path.global_bpm) / cfg.prior_octaves;
      out[i] += obs_scale * (mx > 0.0 ? row[lo + i] / mx : 0.0) - 0.5 * oct * oct;
    }
  };
  std::fill(score.begin(), score.end(), 0.0);
  observe(0, score);
  for (std::size_t w = 1; w < tg.windows; ++w) {
    for (int i = 0; i < n; ++i) {
      double best = -std::numeric_limits<double>::infinity();
      int arg = i;
      for (int j = 0; j < n; ++j) {
        const double d = double(i - j) / drift_states;
        const double cost = std::min(0.5 * d * d, cfg.tempo_jump_log_penalty);
        const double v = score[j] - cost;
        if (v > best) best = v, arg = j;
      }
      next[i] = best;
      back[w * n + i] = std::uint16_t(arg);
    }
    observe(w, next);
    std::swap(score, next);
  }
  std::vector<int> state(tg.windows);
  state.back() = int(std::max_element(score.begin(), score.end()) - score.begin());
  for (std::size_t w = tg.windows - 1; w > 0; --w) state[w - 1] = back[w * n + state[w]];

  // Per frame: interpolate the log-period between window centres.
  const std::size_t frames = odf.size();
  path.period_frames.resize(frames);
  for (std::size_t t = 0; t < frames; ++t) {
    const double pos = double(t) / double(tg.step_frames);
    const std::size_t w0 = std::min(std::size_t(pos), tg.windows - 1), w1 = std::min(w0 + 1, tg.windows - 1);
    const double f = std::clamp(pos - double(w0), 0.0, 1.0);
    const double l0 = std::log(60.0 * fps / tg.bpm[lo + state[w0]]);
    const double l1 = std::log(60.0 * fps / tg.bpm[lo + state[w1]]);
    path.period_frames[t] = float(std::exp(l0 * (1.0 - f) + l1 * f));
  }
  return path;
}

}  // namespace robodance::beat
