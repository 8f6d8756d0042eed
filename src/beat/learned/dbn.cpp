// The beat DBN decoded by Viterbi (Krebs, Böck & Widmer 2015; madmom's
// DBNBeatTrackingProcessor). State (tempo i, position p): p counts the frames
// since the last beat, 0..T_i-1, so the beat period T_i is part of the
// state and the tempo can change only at a beat. Only the states at p = 0
// have a choice of predecessor, so one byte per tempo and frame is all the
// backtracking needs.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "dbn_model.hpp"
#include "../checks.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {
namespace {
constexpr util::Checks require{"beat dbn"};

// Viterbi's step into tempi lo..hi-1 from tempo i (score li, log transition
// row): a better score takes the predecessor, equal ones keep the earlier.
// Two tempi at a time in vector types: GCC left the plain loop scalar (it
// will not turn a store that may be skipped into one that is not).
void relax_from(std::int64_t i, double li, const double* __restrict row, double* __restrict best,
                std::int64_t* __restrict arg, std::size_t lo, std::size_t hi) {
  using detail::Doubles2;
  using detail::Ints2;
  const Doubles2 l2 = {li, li};
  const Ints2 i2 = {i, i};
  std::size_t j = lo;
  for (; j + 2 <= hi; j += 2) {
    Doubles2 r, b;
    Ints2 a;
    std::memcpy(&r, row + j, sizeof r);
    std::memcpy(&b, best + j, sizeof b);
    std::memcpy(&a, arg + j, sizeof a);
    const Doubles2 v = l2 + r;
    const Ints2 better = v > b;
    b = better ? v : b;
    a = better ? i2 : a;
    std::memcpy(best + j, &b, sizeof b);
    std::memcpy(arg + j, &a, sizeof a);
  }
  for (; j < hi; ++j)
    if (const double v = li + row[j]; v > best[j]) best[j] = v, arg[j] = i;
}
}  // namespace

void BeatDbnConfig::validate() const {
  require(std::isfinite(frame_rate_hz) && frame_rate_hz >= 10.0 && frame_rate_hz <= 1000.0, "frame_rate_hz",
          "in 10..1000", frame_rate_hz);
  require(std::isfinite(min_bpm) && min_bpm >= 10.0, "min_bpm", ">= 10", min_bpm);
  require(std::isfinite(max_bpm) && max_bpm > min_bpm, "max_bpm", "above min_bpm", max_bpm);
  require(60.0 * frame_rate_hz / max_bpm >= 4.0, "max_bpm", "at most 15 * frames per second", max_bpm);
  require(tempo_states == 0 || (tempo_states >= 2 && tempo_states <= 255), "tempo_states", "0 or in 2..255",
          tempo_states);
  require(60.0 * frame_rate_hz / min_bpm - 60.0 * frame_rate_hz / max_bpm < 255.0, "min_bpm",
          "within 255 frames of beat period of max_bpm", min_bpm);
  require(std::isfinite(transition_lambda) && transition_lambda > 0.0, "transition_lambda", "positive",
          transition_lambda);
  require(observation_lambda >= 2 && observation_lambda <= 1000, "observation_lambda", "in 2..1000",
          observation_lambda);
  require(beat_region_frames >= 0 && beat_region_frames <= 60.0 * frame_rate_hz / max_bpm / 2.0,
          "beat_region_frames", "0 or at most half the beat period of max_bpm", beat_region_frames);
  require(std::isfinite(prior_bpm) && prior_bpm > 0.0, "prior_bpm", "positive", prior_bpm);
  require(std::isfinite(prior_octaves) && prior_octaves > 0.0, "prior_octaves", "positive", prior_octaves);
  require(std::isfinite(prior_weight) && prior_weight >= 0.0, "prior_weight", ">= 0", prior_weight);
  require(std::isfinite(tempo_head_weight) && tempo_head_weight >= 0.0, "tempo_head_weight", ">= 0",
          tempo_head_weight);
  require(std::isfinite(threshold) && threshold >= 0.0f && threshold < 1.0f, "threshold", "in [0, 1)", threshold);
}

namespace detail {

DbnModel::DbnModel(const BeatDbnConfig& cfg) {
  cfg.validate();
  const double lo = 60.0 * cfg.frame_rate_hz / cfg.max_bpm, hi = 60.0 * cfg.frame_rate_hz / cfg.min_bpm;
  if (cfg.tempo_states == 0) {
    for (int iv = int(std::lround(lo)); iv <= int(std::lround(hi)); ++iv) interval.push_back(iv);
  } else {
    for (int k = 0; k < cfg.tempo_states; ++k) {
      const double e = std::log2(lo) + (std::log2(hi) - std::log2(lo)) * k / (cfg.tempo_states - 1);
      const int iv = int(std::lround(std::exp2(e)));
      if (interval.empty() || iv != interval.back()) interval.push_back(iv);
    }
  }
  const std::size_t n = interval.size();
  offset.resize(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    offset[i + 1] = offset[i] + std::size_t(interval[i]);
    region.push_back(cfg.beat_region_frames > 0 ? cfg.beat_region_frames
                                                : std::max(1, int(std::ceil(double(interval[i]) / cfg.observation_lambda))));
    before.push_back(region.back() / 2);
    after.push_back(region.back() - before.back());
    const double bpm = 60.0 * cfg.frame_rate_hz / interval[i];
    const double z = std::log2(bpm / cfg.prior_bpm) / cfg.prior_octaves;
    prior.push_back(-0.5 * z * z * cfg.prior_weight);
  }
  // Tempo change at a beat: exp(-lambda |T_to / T_from - 1|), normalised over
  // the destinations; very unlikely changes are impossible (as madmom).
  log_trans.assign(n * n, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    std::vector<double> p(n);
    for (std::size_t j = 0; j < n; ++j) {
      p[j] = std::exp(-cfg.transition_lambda * std::abs(double(interval[j]) / interval[i] - 1.0));
      sum += p[j];
    }
    for (std::size_t j = 0; j < n; ++j)
      if (p[j] / sum > 1e-12) log_trans[i * n + j] = std::log(p[j] / sum);
  }
  to_lo.assign(n, n);
  to_hi.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      if (std::isfinite(log_trans[i * n + j])) to_lo[i] = std::min(to_lo[i], j), to_hi[i] = j + 1;
}

double DbnModel::bpm(std::size_t tempo, double frame_rate_hz) const { return 60.0 * frame_rate_hz / interval[tempo]; }

}  // namespace detail

float TempoActivation::at(std::size_t frame, int interval) const {
  const std::size_t r = std::min(rows() - 1, (frame + std::size_t(stride) / 2) / std::size_t(stride));
  const float* row = log_prob.data() + r * std::size_t(classes);
  const int k = interval - min_interval;
  if (k >= 0 && k < classes) return row[k];
  return *std::min_element(row, row + classes);
}

int TempoActivation::most_likely_interval(std::size_t frame) const {
  const std::size_t r = std::min(rows() - 1, (frame + std::size_t(stride) / 2) / std::size_t(stride));
  const float* row = log_prob.data() + r * std::size_t(classes);
  return min_interval + int(std::max_element(row, row + classes) - row);
}

std::vector<double> decode_beats_dbn(std::span<const float> all, const BeatDbnConfig& cfg,
                                     const TempoActivation* heard_tempo) {
  const detail::DbnModel m(cfg);
  std::size_t first = 0, end = all.size();
  while (first < end && all[first] < cfg.threshold) ++first;
  while (end > first && all[end - 1] < cfg.threshold) --end;
  const std::span<const float> act = all.subspan(first, end - first);
  const std::size_t n = m.interval.size(), S = m.offset.back(), T = act.size();
  if (T == 0) return {};
  // Each tempo's scores are a ring: position p sits at slot (head + p) mod
  // T_i, so advancing every position by one frame is one index change.
  std::vector<double> score(S, -std::log(double(S))), last(n), fresh(n);
  std::vector<int> head(n, 0);
  std::vector<std::uint8_t> back(T * n, 0);
  std::vector<std::int64_t> arg(n);  // as wide as a double, so the select below vectorises
  const double lambda = cfg.observation_lambda;
  const bool heard = heard_tempo && !heard_tempo->empty() && cfg.tempo_head_weight > 0.0;
  auto observe = [&](std::size_t t) {
    const double a = std::clamp(double(act[t]), 1e-6, 1.0 - 1e-6);
    const double at = std::log(a), off = std::log((1.0 - a) / (lambda - 1.0));
    for (std::size_t i = 0; i < n; ++i) {
      double* s = score.data() + m.offset[i];
      const int len = m.interval[i];
      double base = off + m.prior[i];
      if (heard) base += cfg.tempo_head_weight * heard_tempo->at(first + t, len);
      const double gain = at - off;
      for (int k = 0; k < len; ++k) s[k] += base;
      // The beat region: positions 0..after-1 and len-before..len-1.
      for (int p = -m.before[i]; p < m.after[i]; ++p) {
        const int slot = head[i] + p;  // in -before..len+after-1: one wrap at most
        s[slot < 0 ? slot + len : (slot >= len ? slot - len : slot)] += gain;
      }
    }
    // Keep the numbers small over hours of audio (only the differences matter).
    if (t % 64 == 0) {
      const double best = *std::max_element(score.begin(), score.end());
      for (double& v : score) v -= best;
    }
  };
  observe(0);
  for (std::size_t t = 1; t < T; ++t) {
    for (std::size_t i = 0; i < n; ++i) {
      const int len = m.interval[i];
      head[i] = (head[i] + len - 1) % len;  // the old last position's slot becomes position 0
      last[i] = score[m.offset[i] + std::size_t(head[i])];
    }
    // The best predecessor of each tempo j, the first on ties: row by row
    // (i ascending, strictly greater wins) so that the inner loop runs over
    // independent j and vectorises; a column's running maximum did not.
    std::fill(fresh.begin(), fresh.end(), -std::numeric_limits<double>::infinity());
    for (std::size_t j = 0; j < n; ++j) arg[j] = std::int64_t(j);
    for (std::size_t i = 0; i < n; ++i)
      relax_from(std::int64_t(i), last[i], m.log_trans.data() + i * n, fresh.data(), arg.data(), m.to_lo[i], m.to_hi[i]);
    for (std::size_t j = 0; j < n; ++j) back[t * n + j] = std::uint8_t(arg[j]);
    for (std::size_t j = 0; j < n; ++j) score[m.offset[j] + std::size_t(head[j])] = fresh[j];
    observe(t);
  }
  // Backtrack from the best final state.
  std::size_t best_state = std::size_t(std::max_element(score.begin(), score.end()) - score.begin());
  std::size_t tempo = std::size_t(std::upper_bound(m.offset.begin(), m.offset.end(), best_state) - m.offset.begin()) - 1;
  const int slot = int(best_state - m.offset[tempo]), len0 = m.interval[tempo];
  int pos = (slot - head[tempo] + len0) % len0;
  std::vector<std::uint8_t> starts(T, 0);
  std::vector<int> period(T, 0);
  // A path that ends just before a position 0 (inside its beat region) has
  // a beat at the end too; likewise one that starts just after one.
  const bool ends_in_region = pos > 0 && pos >= m.interval[tempo] - m.before[tempo];
  for (std::size_t t = T; t-- > 0;) {
    if (pos == 0) starts[t] = 1;
    period[t] = m.interval[tempo];
    if (t == 0) break;  // pos, tempo: the state at frame 0
    if (pos > 0) {
      --pos;
    } else {
      tempo = back[t * n + tempo];
      pos = m.interval[tempo] - 1;
    }
  }
  if (pos > 0 && pos < m.after[tempo]) starts[0] = 1;
  if (ends_in_region) starts[T - 1] = 1;
  // One beat per position 0: there, or (correct) at the activation peak
  // within its beat region, refined by a parabola.
  std::vector<double> beats;
  for (std::size_t t = 0; t < T; ++t) {
    if (!starts[t]) continue;
    std::size_t peak = t;
    if (cfg.correct) {
      const int reg = std::max(1, int(std::ceil(double(period[t]) / cfg.observation_lambda)));
      const std::size_t lo = t >= std::size_t(reg / 2) ? t - std::size_t(reg / 2) : 0;
      const std::size_t hi = std::min(T, t + std::size_t(reg - reg / 2));
      for (std::size_t u = lo; u < hi; ++u)
        if (act[u] > act[peak]) peak = u;
    }
    double frame = double(peak);
    if (cfg.correct && peak > 0 && peak + 1 < T) {
      const double a = act[peak - 1], b = act[peak], d = act[peak + 1];
      const double den = a - 2.0 * b + d;
      if (den < 0.0) frame += std::clamp(0.5 * (a - d) / den, -0.5, 0.5);
    }
    frame += double(first);
    if (beats.empty() || frame > beats.back()) beats.push_back(frame);
  }
  return beats;
}

}  // namespace robodance::beat
