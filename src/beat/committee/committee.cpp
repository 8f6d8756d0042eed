#include "robodance/beat/committee.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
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

namespace {
// Times at the millisecond the beat files are written with (util::fixed):
// the vote is then the one bench/committee_choice.py computes from the
// printed beats, and a beat computed as 4.9999999 s is at 5 s, as printed,
// not skipped as before the start.
std::vector<std::int64_t> millis_from(std::span<const Seconds> x, Seconds skip_s) {
  std::vector<std::int64_t> out;
  const auto skip_ms = std::llround(skip_s * 1000.0);
  for (Seconds t : x)
    if (const auto ms = std::llround(t * 1000.0); ms >= skip_ms) out.push_back(ms);
  return out;
}
}  // namespace

double beat_agreement(std::span<const Seconds> a_s, std::span<const Seconds> b_s, const AgreementConfig& cfg) {
  cfg.validate();
  const auto a = millis_from(a_s, cfg.skip_s), b = millis_from(b_s, cfg.skip_s);
  if (a.empty() || b.empty()) return 0.0;
  // Greedy in time order: for two ascending lists this is a largest
  // one-to-one matching, the one mir_eval finds. Whole milliseconds, so the
  // window's edge is exact: 5.000 and 5.070 match at +-70 ms, as mir_eval has it.
  const auto w = std::llround(cfg.window_s * 1000.0);
  std::size_t i = 0, j = 0, matched = 0;
  while (i < a.size() && j < b.size()) {
    const auto d = a[i] - b[j];
    if (std::llabs(d) <= w) ++matched, ++i, ++j;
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
  Activations offline;
  members.push_back(learned_block_tracker(net, LearnedConfig{}, &offline));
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
    std::vector<Beats> got = track_blocks(stream, these, cfg.parallel);
    for (std::size_t j = 0; j < got.size(); ++j) r.members[index[j]] = std::move(got[j]);
  }
  std::vector<std::vector<Seconds>> times;
  for (const Beats& b : r.members) times.push_back(b.times_s);
  r.chosen = most_agreed(times, cfg.agreement);
  r.kept = r.members[r.chosen];
  r.kept.kept_tracker = r.names[r.chosen];
  if (r.chosen != 0) add_bars(offline, r.kept);
  return r;
}

}  // namespace robodance::beat
