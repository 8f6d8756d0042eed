#include "robodance/beat/committee.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/block_tracker.hpp"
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
  const auto net = BeatNetwork::load_default();
  const auto causal_net = BeatNetwork::load_default_causal();
  MultifeatureConfig mf;
  mf.sample_rate = cfg.sample_rate;
  std::vector<std::unique_ptr<BlockTracker>> members;
  members.push_back(learned_block_tracker(*net, LearnedConfig{}));
  members.push_back(learned_causal_block_tracker(causal_net, LearnedTrackerConfig{}));
  members.push_back(multifeature_block_tracker(mf));

  // One decode for the members that take the same rate (with the shipped
  // networks, all three): the file is read once, not three times.
  CommitteeResult r;
  r.names = {"learned", "learned causal", "multifeature"};
  r.members.resize(members.size());
  std::vector<int> rates;
  for (const auto& m : members)
    if (std::find(rates.begin(), rates.end(), m->sample_rate()) == rates.end()) rates.push_back(m->sample_rate());
  for (std::size_t k = 0; k < rates.size(); ++k) {
    audio::StreamConfig s;
    s.sample_rate = rates[k];
    const double passes = double(rates.size());
    if (on_progress)
      s.on_progress = [&on_progress, k, passes](double read_s, double duration_s) {
        on_progress((double(k) * duration_s + read_s) / passes, duration_s);
      };
    audio::MonoStream stream(path, s);
    std::vector<BlockTracker*> these;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < members.size(); ++i)
      if (members[i]->sample_rate() == rates[k]) these.push_back(members[i].get()), index.push_back(i);
    std::vector<Beats> got = track_blocks(stream, these);
    for (std::size_t j = 0; j < got.size(); ++j) r.members[index[j]] = std::move(got[j]);
  }
  std::vector<std::vector<Seconds>> times;
  for (const Beats& b : r.members) times.push_back(b.times_s);
  r.chosen = most_agreed(times, cfg.agreement);
  return r;
}

}  // namespace robodance::beat
