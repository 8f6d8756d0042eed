// Internals shared by the multifeature method's files (not installed).
#pragma once
#include <span>
#include <vector>

#include "robodance/beat/multifeature.hpp"

namespace robodance::beat::detail {

/// Centred moving mean of x (or of x^2) over `window` frames, shrinking at the edges.
std::vector<double> moving_mean(std::span<const float> x, std::size_t window, bool squared);

/// x divided by its moving RMS (cfg.normalise_window_s), floored at a tenth
/// of the global RMS: the adaptive per-feature normalisation.
std::vector<float> normalised(const std::vector<float>& x, double frame_rate_hz, const MultifeatureConfig& cfg);

/// Tempogram: salience of each log-spaced tempo state in each analysis window.
struct Tempogram {
  std::vector<double> bpm;       ///< tempo of each state
  std::size_t windows = 0;
  std::size_t step_frames = 0;   ///< frames between window centres (window w centred at w*step)
  std::vector<float> salience;   ///< windows x states, row-major, >= 0
  std::span<const float> row(std::size_t w) const { return {salience.data() + w * bpm.size(), bpm.size()}; }
};
Tempogram compute_tempogram(std::span<const float> odf, double frame_rate_hz, const MultifeatureConfig& cfg);

/// Global tempo: the state maximising the file's mean salience times the prior,
/// refined by the metrical-level checks. Returns a state index.
std::size_t choose_global_state(const Tempogram& tg, std::span<const float> odf, double frame_rate_hz,
                                const MultifeatureConfig& cfg);

/// Meter (3 or 4) and the index of the first downbeat among `beat_frames`.
struct MeterEstimate {
  int meter = 4;
  int first_downbeat = 0;
};
MeterEstimate estimate_meter(const OnsetFeatures& f, std::span<const double> beat_frames,
                             const MultifeatureConfig::MeterRules& rules);

/// Metrical-level cues measured on tracked beats (accents are maxima of a
/// normalised feature near a position, relative to the mean accent at the beats).
struct LevelStats {
  double mid = 0.0;        ///< combined onset function half-way between beats
  double ternary = 0.0;    ///< at long-short (2:1) positions inside each half of the beat
  double binary = 0.0;     ///< at the quarter positions of the beat
  double low_alt = 1.0;    ///< low band: stronger / weaker of even and odd beats
  double mh_alt = 1.0;     ///< mid+high bands: the low band's strong beats over its weak ones
  double mh_mid = 0.0;     ///< mid+high bands half-way between beats, over at the beats
  double low_mid = 0.0;    ///< low band half-way between beats, over at the beats
  double backbeat = 1.0;   ///< mid+high bands: strongest bar phase against the phase two beats on (4 phases)
  double onbeat = 0.0;     ///< fraction of beats on an onset
};
LevelStats level_stats(const OnsetFeatures& f, std::span<const float> odf, std::span<const double> beat_frames,
                       const MultifeatureConfig& cfg);
/// The factor (1, 2 or 0.5) by which the level's tempo should change; 1.5
/// means "3/2 or 2/3, whichever lands more beats on onsets".
double level_change(const LevelStats& s, Bpm bpm, const MultifeatureConfig::LevelRules& rules);

}  // namespace robodance::beat::detail
