// Metrical-level check on tracked beats. Periodicity alone cannot tell a beat
// from its eighths; where the accents fall can:
//  - a beat subdivided long-short (2:1, swing) is the beat: if the half-beat
//    positions of this level hold beats of their own that swing, double;
//  - half-way points as strong as the beats, or carrying as much bass, are
//    beats themselves: double;
//  - bass notes mark the beat: if the low band alternates strong-weak from
//    beat to beat and the weak beats carry no backbeat instead, the weak
//    ones are off-beats: halve;
//  - a backbeat (snare) recurs every two beats: if it recurs every four, the
//    level is the eighths of a slower beat, halve.
//  - beats that fall on nothing every other time cut across the bar (a 3/4
//    bar tracked in two): the level is 3/2 or 2/3 of the true one.
// Halving is refused below ~60 BPM, where the slow level is a bar's half.
// The thresholds are MultifeatureConfig::LevelRules.
#include <algorithm>
#include <cmath>

#include "../checks.hpp"
#include "detail.hpp"

namespace robodance::beat::detail {
namespace {
double ratio(double a, double b) { return std::max(a, b) / std::max(std::min(a, b), 1e-9); }
}  // namespace

LevelStats level_stats(const OnsetFeatures& f, std::span<const float> odf, std::span<const double> beats,
                       const MultifeatureConfig& cfg) {
  LevelStats s;
  const std::size_t n = beats.size();
  const MultifeatureConfig::LevelRules& r = cfg.level;
  if (n < std::size_t(r.min_beats)) return s;
  const std::vector<float> low = normalised(f.low, f.frame_rate_hz, cfg);
  std::vector<float> mh = normalised(f.mid, f.frame_rate_hz, cfg);
  const std::vector<float> high = normalised(f.high, f.frame_rate_hz, cfg);
  for (std::size_t i = 0; i < mh.size(); ++i) mh[i] += high[i];

  double on = 0.0, mid = 0.0, tern = 0.0, bin = 0.0;
  std::vector<double> on_acc(n);
  for (std::size_t k = 0; k < n; ++k) on_acc[k] = accent(odf, beats[k], r.beat_accent_frames), on += on_acc[k];
  on /= double(n);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double a = beats[k], d = beats[k + 1] - beats[k];
    auto at = [&](double frac) { return accent(odf, a + frac * d, r.between_accent_frames); };
    mid += at(0.5);
    tern += 0.5 * std::max(at(1.0 / 3) + at(5.0 / 6), at(1.0 / 6) + at(2.0 / 3));
    bin += 0.5 * (at(0.25) + at(0.75));
  }
  const double gaps = double(n - 1);
  s.mid = mid / gaps / std::max(on, 1e-9);
  s.ternary = tern / gaps / std::max(on, 1e-9);
  s.binary = bin / gaps / std::max(on, 1e-9);
  std::size_t hits = 0;
  for (double a : on_acc) hits += a > r.onbeat_accent * on;
  s.onbeat = double(hits) / double(n);

  double low_even = 0.0, low_odd = 0.0, mh_even = 0.0, mh_odd = 0.0, mh_on = 0.0, mh_between = 0.0, low_on = 0.0, low_between = 0.0;
  double phase[4] = {0, 0, 0, 0};
  int count[4] = {0, 0, 0, 0};
  for (std::size_t k = 0; k < n; ++k) {
    const double l = accent(low, beats[k], r.beat_accent_frames);
    (k % 2 ? low_odd : low_even) += l;
    low_on += l;
    if (k + 1 < n) low_between += accent(low, 0.5 * (beats[k] + beats[k + 1]), r.between_accent_frames);
    const double m = accent(mh, beats[k], r.beat_accent_frames);
    (k % 2 ? mh_odd : mh_even) += m;
    mh_on += m;
    if (k + 1 < n) mh_between += accent(mh, 0.5 * (beats[k] + beats[k + 1]), r.between_accent_frames);
    phase[k % 4] += m;
    ++count[k % 4];
  }
  const double le = low_even / double((n + 1) / 2), lo = low_odd / double(n / 2);
  const double me = mh_even / double((n + 1) / 2), mo = mh_odd / double(n / 2);
  s.low_alt = ratio(le, lo);
  s.mh_alt = le >= lo ? me / std::max(mo, 1e-9) : mo / std::max(me, 1e-9);
  s.low_mid = low_between / gaps / std::max(low_on / double(n), 1e-9);
  s.mh_mid = mh_between / gaps / std::max(mh_on / double(n), 1e-9);
  for (int j = 0; j < 4; ++j) phase[j] /= std::max(1, count[j]);
  s.backbeat = std::max(ratio(phase[0], phase[2]), ratio(phase[1], phase[3]));
  return s;
}

double level_change(const LevelStats& s, Bpm bpm, const MultifeatureConfig::LevelRules& r) {
  // Every other beat on nothing: the level cuts across the bar (two beats for
  // three, or three for two); the caller tries both.
  if (s.onbeat < r.onbeat_min) return 1.5;
  if (s.mid > r.swing_mid_min && s.ternary > r.swing_ternary_min && s.ternary > r.swing_ratio * s.binary)
    return 2.0;  // swing
  // Half-way points as strong as the beats, or as bass-heavy: they are beats.
  if (s.mid >= r.mid_double || (s.mid >= r.bass_mid_min && s.low_mid >= r.bass_low_mid)) return 2.0;
  // Bass on every other beat, the others not carrying a backbeat instead.
  if (bpm / 2.0 >= r.bass_halve_min_bpm && s.low_alt >= r.low_alt_min && s.mh_alt >= r.mh_alt_min) return 0.5;
  if (bpm / 2.0 >= r.backbeat_halve_min_bpm && s.backbeat >= r.backbeat_min) return 0.5;
  return 1.0;
}

}  // namespace robodance::beat::detail
