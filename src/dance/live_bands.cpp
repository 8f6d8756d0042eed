// Tempo bands and the default band learner: the paper's Q-learning
// (learn::learn) in a private kinematic simulator.
#include <cmath>

#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance {

void TempoBands::validate() const {
  constexpr util::Checks require{"tempo bands"};
  require(min_bpm > 0.0, "min_bpm", "> 0", min_bpm);
  if (!(max_bpm > min_bpm && std::isfinite(max_bpm)))
    require.fail("max_bpm", "finite and above min_bpm = " + util::check_value(min_bpm), max_bpm);
  require(ratio > 1.001 && ratio < 2.0, "ratio", "in (1.001, 2)", ratio);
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
  constexpr util::Checks require{"live dance"};
  require(context_s >= 0.0, "context_s", ">= 0", context_s);
  require(learning.beats_per_move >= 1 && learning.beats_per_move <= 16, "learning.beats_per_move", "in 1..16",
          learning.beats_per_move);
  bands.validate();
  require(learning.alpha > 0.0 && learning.alpha <= 1.0, "learning.alpha", "in (0, 1]", learning.alpha);
  require(learning.gamma >= 0.0 && learning.gamma < 1.0, "learning.gamma", "in [0, 1)", learning.gamma);
  require(record_hz >= 0.0 && record_hz <= 1000.0, "record_hz", "in [0, 1000]", record_hz);
  require(max_learning_lag_s >= 0.0, "max_learning_lag_s", ">= 0", max_learning_lag_s);
  // Below the fastest band's move, so that a shortened move stays positive.
  const Seconds half_move_s = 0.5 * learning.beats_per_move * 60.0 / bands.max_bpm;
  if (!(move_margin_s >= 0.0 && move_margin_s < half_move_s))
    require.fail("move_margin_s",
                 "in [0, " + util::check_value(half_move_s) + ") s (under half the fastest band's move)",
                 move_margin_s);
}

learn::LearningResult learn_band_kinematic(const robot::Model& model, const robot::PoseSet& poses, Bpm bpm,
                                           const learn::QLearningConfig& cfg, robot::PathMemo* memo) {
  if (!(bpm > 0.0)) throw Error("live dance", "cannot learn at a tempo of 0 BPM");
  robot::KinematicBackend sim(model);
  return learn::learn(sim, poses, 60.0 / bpm, cfg, {}, memo);
}

}  // namespace robodance::dance
