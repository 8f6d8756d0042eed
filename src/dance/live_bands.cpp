// Tempo bands and the default band learner: the paper's Q-learning
// (learn::learn) in a private kinematic simulator.
#include <cmath>

#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/kinematic_backend.hpp"

namespace robodance::dance {

void TempoBands::validate() const {
  if (!(min_bpm > 0.0 && max_bpm > min_bpm && std::isfinite(max_bpm)))
    throw Error("tempo bands", "need 0 < min_bpm < max_bpm");
  if (!(ratio > 1.001 && ratio < 2.0)) throw Error("tempo bands", "ratio must be in (1.001, 2)");
}

int TempoBands::count() const {
  return std::max(1, int(std::ceil(std::log(max_bpm / min_bpm) / std::log(ratio) - 1e-9)));
}

int TempoBands::band_of(Bpm bpm) const {
  if (!(bpm > min_bpm)) return 0;
  return std::min(count() - 1, int(std::floor(std::log(bpm / min_bpm) / std::log(ratio))));
}

Bpm TempoBands::lower(int band) const { return min_bpm * std::pow(ratio, band); }
Bpm TempoBands::upper(int band) const { return min_bpm * std::pow(ratio, band + 1); }

void LiveDanceConfig::validate() const {
  auto bad = [](const std::string& m) { throw Error("live dance", m); };
  if (!(context_s >= 0.0)) bad("context_s must be >= 0");
  if (learning.beats_per_move < 1 || learning.beats_per_move > 16) bad("beats_per_move must be 1..16");
  bands.validate();
  if (!(learning.alpha > 0.0 && learning.alpha <= 1.0)) bad("alpha must be in (0, 1]");
  if (!(learning.gamma >= 0.0 && learning.gamma < 1.0)) bad("gamma must be in [0, 1)");
  if (!(record_hz >= 0.0 && record_hz <= 1000.0)) bad("record_hz must be in [0, 1000]");
  if (!(max_learning_lag_s >= 0.0)) bad("max_learning_lag_s must be >= 0");
  // Below the fastest band's move, so that a shortened move stays positive.
  if (!(move_margin_s >= 0.0 && move_margin_s < 0.5 * learning.beats_per_move * 60.0 / bands.max_bpm))
    bad("move_margin_s must be >= 0 and under half the fastest band's move");
}

learn::LearningResult learn_band_kinematic(const robot::Model& model, const robot::PoseSet& poses, Bpm bpm,
                                           const learn::QLearningConfig& cfg, robot::PathMemo* memo) {
  if (!(bpm > 0.0)) throw Error("live dance", "cannot learn at a tempo of 0 BPM");
  robot::KinematicBackend sim(model);
  return learn::learn(sim, poses, 60.0 / bpm, cfg, {}, memo);
}

}  // namespace robodance::dance
