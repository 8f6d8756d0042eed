// Validation of MultifeatureConfig: every component calls it before it
// derives sizes from the config, so a bad value fails here with its name.
#include <cmath>
#include <sstream>
#include <utility>

#include "robodance/beat/multifeature.hpp"
#include "../checks.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {
namespace {
constexpr util::Checks require{"multifeature"};
bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }
bool non_negative(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace

void MultifeatureConfig::validate() const {
  require(sample_rate >= 8000 && sample_rate <= 192000, "sample_rate", "in 8000..192000 Hz", sample_rate);
  require(frame >= 64 && frame % 2 == 0, "frame", "even and >= 64", frame);
  require(hop >= 1 && hop <= frame, "hop", "in 1..frame", hop);
  require(finite_pos(min_freq_hz), "min_freq_hz", "positive", min_freq_hz);
  require(std::isfinite(max_freq_hz) && max_freq_hz > min_freq_hz, "max_freq_hz", "above min_freq_hz", max_freq_hz);
  require(bands_per_octave >= 1 && bands_per_octave <= 48, "bands_per_octave", "in 1..48", bands_per_octave);
  require(low_split_hz > min_freq_hz && low_split_hz < high_split_hz, "low_split_hz",
          "between min_freq_hz and high_split_hz", low_split_hz);
  require(high_split_hz < max_freq_hz, "high_split_hz", "below max_freq_hz", high_split_hz);
  require(finite_pos(log_gain), "log_gain", "positive", log_gain);
  require(flux_lag >= 1 && flux_lag <= 8, "flux_lag", "in 1..8", flux_lag);
  for (double w : {low_weight, mid_weight, high_weight, complex_weight})
    require(std::isfinite(w) && w >= 0.0, "feature weights", "finite and >= 0", w);
  require(low_weight + mid_weight + high_weight + complex_weight > 0.0, "feature weights", "not all zero", 0);
  require(finite_pos(normalise_window_s), "normalise_window_s", "positive", normalise_window_s);
  require(std::isfinite(latency_s) && std::abs(latency_s) < 0.5, "latency_s", "within +-0.5 s", latency_s);
  require(finite_pos(min_bpm) && min_bpm >= 10.0, "min_bpm", ">= 10", min_bpm);
  require(std::isfinite(max_bpm) && max_bpm > 1.5 * min_bpm, "max_bpm", "above 1.5 * min_bpm", max_bpm);
  require(60.0 * frame_rate_hz() / max_bpm >= 4.0, "max_bpm", "at most 15 * frames per second", max_bpm);
  require(tempo_states_per_octave >= 4 && tempo_states_per_octave <= 240, "tempo_states_per_octave", "in 4..240",
          tempo_states_per_octave);
  require(std::isfinite(tempogram_window_s) && tempogram_window_s >= 2.0 * 60.0 / min_bpm, "tempogram_window_s",
          "at least two periods of min_bpm", tempogram_window_s);
  require(finite_pos(tempogram_step_s) && tempogram_step_s <= tempogram_window_s, "tempogram_step_s",
          "in (0, tempogram_window_s]", tempogram_step_s);
  require(finite_pos(prior_bpm), "prior_bpm", "positive", prior_bpm);
  require(finite_pos(prior_octaves), "prior_octaves", "positive", prior_octaves);
  require(finite_pos(tempo_drift_octaves), "tempo_drift_octaves", "positive", tempo_drift_octaves);
  require(std::isfinite(tempo_jump_log_penalty) && tempo_jump_log_penalty >= 0.0, "tempo_jump_log_penalty",
          "finite and >= 0", tempo_jump_log_penalty);
  require(finite_pos(period_band) && period_band <= 1.0, "period_band", "in (0, 1]", period_band);
  require(std::isfinite(tempo_tightness) && tempo_tightness >= 0.0, "tempo_tightness", "finite and >= 0",
          tempo_tightness);
  require(std::isfinite(timing_tightness) && timing_tightness >= 0.0, "timing_tightness", "finite and >= 0",
          timing_tightness);

  require(onset.flux_max_bands >= 0 && onset.flux_max_bands <= 8, "onset.flux_max_bands", "in 0..8",
          onset.flux_max_bands);
  require(finite_pos(onset.normalise_floor), "onset.normalise_floor", "positive", onset.normalise_floor);
  require(finite_pos(onset.mean_window_s), "onset.mean_window_s", "positive", onset.mean_window_s);

  require(tempo.harmonics >= 1 && tempo.harmonics <= 16, "tempo.harmonics", "in 1..16", tempo.harmonics);
  require(finite_pos(tempo.max_lag_fraction) && tempo.max_lag_fraction <= 1.0, "tempo.max_lag_fraction", "in (0, 1]",
          tempo.max_lag_fraction);
  require(finite_pos(tempo.path_band_octaves), "tempo.path_band_octaves", "positive", tempo.path_band_octaves);
  require(non_negative(tempo.observation_weight), "tempo.observation_weight", "finite and >= 0",
          tempo.observation_weight);

  // The beat decoder's backpointer is one signed byte per (frame, period).
  require(non_negative(track.max_period_change) && track.max_period_change <= 0.5, "track.max_period_change",
          "in [0, 0.5]", track.max_period_change);
  require(track.refine_frames >= 0 && track.refine_frames <= 50, "track.refine_frames", "in 0..50",
          track.refine_frames);
  require(non_negative(track.silence_flux), "track.silence_flux", "finite and >= 0", track.silence_flux);
  require(track.min_onsets >= 1 && track.min_onsets <= 1000, "track.min_onsets", "in 1..1000", track.min_onsets);
  require(track.curve_intervals >= 2, "track.curve_intervals", ">= 2", track.curve_intervals);

  // level_stats divides by the counts of even and odd beats.
  require(level.min_beats >= 2, "level.min_beats", ">= 2", level.min_beats);
  require(level.beat_accent_frames >= 0 && level.beat_accent_frames <= 50, "level.beat_accent_frames", "in 0..50",
          level.beat_accent_frames);
  require(level.between_accent_frames >= 0 && level.between_accent_frames <= 50, "level.between_accent_frames",
          "in 0..50", level.between_accent_frames);
  require(non_negative(level.onbeat_accent), "level.onbeat_accent", "finite and >= 0", level.onbeat_accent);
  require(non_negative(level.onbeat_min) && level.onbeat_min <= 1.0, "level.onbeat_min", "in [0, 1]",
          level.onbeat_min);
  const std::pair<const char*, double> thresholds[] = {
      {"level.swing_mid_min", level.swing_mid_min},     {"level.swing_ternary_min", level.swing_ternary_min},
      {"level.swing_ratio", level.swing_ratio},         {"level.mid_double", level.mid_double},
      {"level.bass_mid_min", level.bass_mid_min},       {"level.bass_low_mid", level.bass_low_mid},
      {"level.bass_halve_min_bpm", level.bass_halve_min_bpm}, {"level.low_alt_min", level.low_alt_min},
      {"level.mh_alt_min", level.mh_alt_min},           {"level.backbeat_halve_min_bpm", level.backbeat_halve_min_bpm},
      {"level.backbeat_min", level.backbeat_min}};
  for (const auto& [field, v] : thresholds) require(non_negative(v), field, "finite and >= 0", v);
  require(level.max_moves >= 0 && level.max_moves <= 8, "level.max_moves", "in 0..8", level.max_moves);
  require(non_negative(level.move_margin) && level.move_margin < 1.0, "level.move_margin", "in [0, 1)",
          level.move_margin);

  require(meter.min_beats >= 1, "meter.min_beats", ">= 1", meter.min_beats);
  require(meter.accent_frames >= 0 && meter.accent_frames <= 50, "meter.accent_frames", "in 0..50",
          meter.accent_frames);
}

}  // namespace robodance::beat
