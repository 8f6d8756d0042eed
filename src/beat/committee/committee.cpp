#include "robodance/beat/committee.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

void AgreementConfig::validate() const {
  if (!(window_s > 0.0 && window_s <= 1.0)) util::field_error("beat committee", "window_s", "in (0, 1] s", window_s);
  if (!(skip_s >= 0.0 && std::isfinite(skip_s))) util::field_error("beat committee", "skip_s", ">= 0 s", skip_s);
}

double beat_agreement(std::span<const Seconds> a, std::span<const Seconds> b, const AgreementConfig& cfg) {
  cfg.validate();
  const auto after = [&](std::span<const Seconds> x) {
    return x.subspan(std::size_t(std::lower_bound(x.begin(), x.end(), cfg.skip_s) - x.begin()));
  };
  a = after(a);
  b = after(b);
  if (a.empty() || b.empty()) return 0.0;
  // Greedy in time order: with the window well under half a beat period two
  // beats of one tracker never compete for the same beat of the other, so
  // this is the one-to-one matching mir_eval finds.
  std::size_t i = 0, j = 0, matched = 0;
  while (i < a.size() && j < b.size()) {
    const double d = a[i] - b[j];
    if (std::abs(d) <= cfg.window_s) ++matched, ++i, ++j;
    else if (d < 0) ++i;
    else ++j;
  }
  return 2.0 * double(matched) / double(a.size() + b.size());
}

std::size_t most_agreed(const std::vector<std::vector<Seconds>>& candidates, const AgreementConfig& cfg) {
  if (candidates.empty()) throw std::invalid_argument("most_agreed: no candidates");
  const std::size_t n = candidates.size();
  std::vector<double> sum(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double f = beat_agreement(candidates[i], candidates[j], cfg);
      sum[i] += f;
      sum[j] += f;
    }
  // Equal sums (the same mean) keep the earlier candidate: strictly greater wins.
  std::size_t best = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (sum[i] > sum[best]) best = i;
  return best;
}

CommitteeResult track_committee(const std::string& path, const CommitteeConfig& cfg,
                                const std::function<void(double, double)>& on_progress) {
  cfg.agreement.validate();
  CommitteeResult r;
  // Progress runs over the three passes, a third each.
  const auto pass = [&](int k) {
    audio::StreamConfig s;
    if (on_progress)
      s.on_progress = [&on_progress, k](double read_s, double duration_s) {
        on_progress((k * duration_s + read_s) / 3.0, duration_s);
      };
    return s;
  };
  {
    const auto net = BeatNetwork::load_default();
    audio::StreamConfig s = pass(0);
    s.sample_rate = net->features().sample_rate;
    audio::MonoStream stream(path, s);
    r.members.push_back(track_learned(stream, *net));
    r.names.emplace_back("learned");
  }
  {
    const auto net = BeatNetwork::load_default_causal();
    audio::StreamConfig s = pass(1);
    s.sample_rate = net->features().sample_rate;
    audio::MonoStream stream(path, s);
    r.members.push_back(track_learned_causal(stream, net));
    r.names.emplace_back("learned causal");
  }
  {
    audio::StreamConfig s = pass(2);
    s.sample_rate = cfg.sample_rate;
    audio::MonoStream stream(path, s);
    MultifeatureConfig m;
    m.sample_rate = cfg.sample_rate;
    r.members.push_back(track_multifeature(stream, m));
    r.names.emplace_back("multifeature");
  }
  std::vector<std::vector<Seconds>> times;
  for (const Beats& b : r.members) times.push_back(b.times_s);
  r.chosen = most_agreed(times, cfg.agreement);
  return r;
}

}  // namespace robodance::beat
