// Beat decoding: a semi-Markov Viterbi whose state is (beat frame t, beat
// period p = t - previous beat). Like Ellis (2007) the score is the onset
// function at the beats, but the period is part of the state, so the change
// from one period to the next (expressive timing) and the distance from the
// tempo path (tempo prior) are penalised separately. Periods live in a band
// around the tempo path; one int8 backpointer per (t, p) is all that is kept
// for the whole file, the scores only for the last maximum period.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "detail.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {
namespace {
constexpr std::int8_t kStart = std::numeric_limits<std::int8_t>::min();  // no previous beat
}

std::vector<double> decode_beats(std::span<const float> odf, const TempoPath& tempo, const MultifeatureConfig& cfg) {
  cfg.validate();
  const std::size_t T = odf.size();
  if (T == 0) return {};
  if (tempo.period_frames.size() != T)
    throw Error("multifeature", "tempo path has " + std::to_string(tempo.period_frames.size()) +
                                    " frames, the onset function " + std::to_string(T));
  const double b = 1.0 + cfg.period_band;
  // Per-frame period band [plo, plo + width).
  std::vector<std::uint16_t> plo(T), width(T);
  std::vector<std::size_t> offset(T + 1, 0);
  int max_p = 0, max_w = 0;
  for (std::size_t t = 0; t < T; ++t) {
    const double P = tempo.period_frames[t];
    const int lo = std::max(2, int(std::floor(P / b)));
    const int hi = std::min(65535, std::max(lo, int(std::ceil(P * b))));
    plo[t] = std::uint16_t(lo);
    width[t] = std::uint16_t(hi - lo + 1);
    offset[t + 1] = offset[t] + width[t];
    max_p = std::max(max_p, hi);
    max_w = std::max(max_w, hi - lo + 1);
  }
  std::vector<std::int8_t> back(offset[T]);
  // Ring of scores: row t % ring holds C(t, plo[t] + i).
  const std::size_t ring = std::size_t(max_p) + 1;
  std::vector<double> score(ring * std::size_t(max_w), -std::numeric_limits<double>::infinity());
  // Log-period tables: the penalties are squares of log ratios.
  std::vector<double> logp(std::size_t(max_p) + 1, 0.0);
  for (int p = 1; p <= max_p; ++p) logp[p] = std::log(double(p));

  double best_end = -std::numeric_limits<double>::infinity();
  std::size_t end_t = 0;
  int end_p = 0;
  for (std::size_t t = 0; t < T; ++t) {
    double* row = &score[(t % ring) * max_w];
    const double obs = odf[t];
    const double logP = std::log(double(tempo.period_frames[t]));
    for (int i = 0; i < width[t]; ++i) {
      const int p = plo[t] + i;
      const double dev = logp[p] - logP;
      double best = 0.0;  // starting a new chain here
      std::int8_t arg = kStart;
      if (std::size_t(p) <= t) {
        const std::size_t u = t - std::size_t(p);
        const double* prev = &score[(u % ring) * max_w];
        const int max_d = int(cfg.track.max_period_change * p) + 1;
        const int q_lo = std::max<int>(plo[u], p - max_d), q_hi = std::min<int>(plo[u] + width[u] - 1, p + max_d);
        for (int q = q_lo; q <= q_hi; ++q) {
          const double dq = logp[p] - logp[q];
          const double v = prev[q - plo[u]] - cfg.timing_tightness * dq * dq;
          if (v > best) best = v, arg = std::int8_t(q - p);
        }
      }
      row[i] = obs + best - cfg.tempo_tightness * dev * dev;
      back[offset[t] + i] = arg;
      // The last beat must lie within one period of the end.
      if (t + std::size_t(p) >= T && row[i] > best_end) best_end = row[i], end_t = t, end_p = p;
    }
  }
  std::vector<double> beats;
  if (!(best_end > -std::numeric_limits<double>::infinity())) return beats;
  std::size_t t = end_t;
  int p = end_p;
  for (;;) {
    beats.push_back(double(t));
    const std::int8_t d = back[offset[t] + std::size_t(p - plo[t])];
    if (d == kStart) break;
    t -= std::size_t(p);
    p += d;
  }
  std::reverse(beats.begin(), beats.end());
  return beats;
}

}  // namespace robodance::beat
