// The global tempo and its metrical level: the one decision a periodicity
// measure cannot make alone (a beat and its eighths are both periodic).
#include <algorithm>
#include <cmath>

#include "detail.hpp"

namespace robodance::beat::detail {

std::size_t choose_global_state(const Tempogram& tg, std::span<const float> /*odf*/, double /*frame_rate_hz*/,
                                const MultifeatureConfig& cfg) {
  const std::size_t states = tg.bpm.size();
  std::vector<double> mean(states, 0.0);
  for (std::size_t w = 0; w < tg.windows; ++w) {
    const auto row = tg.row(w);
    for (std::size_t s = 0; s < states; ++s) mean[s] += row[s];
  }
  std::size_t best = 0;
  double best_score = -1.0;
  for (std::size_t s = 0; s < states; ++s) {
    const double oct = std::log2(tg.bpm[s] / cfg.prior_bpm) / cfg.prior_octaves;
    const double score = mean[s] * std::exp(-0.5 * oct * oct);
    if (score > best_score) best_score = score, best = s;
  }
  return best;
}

}  // namespace robodance::beat::detail
