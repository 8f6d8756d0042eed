#include "robodance/beat/davies.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "robodance/beat/tempo.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {
namespace {

constexpr util::Checks check{"davies"};

constexpr double kNoBeat = -std::numeric_limits<double>::infinity();

}  // namespace

void DaviesConfig::validate() const {
  if (sample_rate < 1) check.fail("sample_rate", "> 0", sample_rate);
  if (hop < 1) check.fail("hop", ">= 1", hop);
  if (frame < hop || frame % 2 != 0) check.fail("frame", "even and >= hop", frame);
  if (window < 16) check.fail("window", ">= 16", window);
  if (step < 1 || step > window) check.fail("step", "in 1..window", step);
  if (harmonics < 1 || harmonics > 16) check.fail("harmonics", "in 1..16", harmonics);
  if (!(rayleigh_bpm > 0.0) || !std::isfinite(rayleigh_bpm)) check.fail("rayleigh_bpm", "> 0", rayleigh_bpm);
  if (!(min_bpm > 0.0) || !std::isfinite(min_bpm)) check.fail("min_bpm", "> 0", min_bpm);
  if (!(max_bpm > min_bpm) || !std::isfinite(max_bpm)) check.fail("max_bpm", "> min_bpm", max_bpm);
  if (period_of(max_bpm) < 2.0) check.fail("max_bpm", "a period of >= 2 onset samples", max_bpm);
  if (period_of(min_bpm) > window / 2.0) check.fail("min_bpm", "a period of at most half the window", min_bpm);
  if (!(threshold_window_s >= 0.0)) check.fail("threshold_window_s", ">= 0", threshold_window_s);
  if (!(context_sigma_s > 0.0)) check.fail("context_sigma_s", "> 0", context_sigma_s);
  if (consistent_frames < 1) check.fail("consistent_frames", ">= 1", consistent_frames);
  if (change_frames < 1) check.fail("change_frames", ">= 1", change_frames);
  if (!(change_drop > 0.0 && change_drop <= 1.0)) check.fail("change_drop", "in (0, 1]", change_drop);
  if (!(change_support >= 0.0 && change_support <= 1.0)) check.fail("change_support", "in [0, 1]", change_support);
  if (!(consistency_sigmas >= 0.0) || !std::isfinite(consistency_sigmas))
    check.fail("consistency_sigmas", "finite and >= 0", consistency_sigmas);
  if (!(change_sigmas >= 0.0) || !std::isfinite(change_sigmas)) check.fail("change_sigmas", "finite and >= 0", change_sigmas);
  if (!(phase_sigma > 0.0)) check.fail("phase_sigma", "> 0", phase_sigma);
  if (!(phase_prior_periods >= 0.0) || !std::isfinite(phase_prior_periods))
    check.fail("phase_prior_periods", "finite and >= 0", phase_prior_periods);
  if (meter_peak_lags < 0 || meter_peak_lags > 16) check.fail("meter_peak_lags", "in 0..16", meter_peak_lags);
  if (!(alignment_half_life_s > 0.0)) check.fail("alignment_half_life_s", "> 0", alignment_half_life_s);
  if (!(min_beat_gap >= 0.0 && min_beat_gap < 1.0)) check.fail("min_beat_gap", "in [0, 1)", min_beat_gap);
  if (!(silence_odf >= 0.0f)) check.fail("silence_odf", ">= 0", silence_odf);
  if (!std::isfinite(onset_latency_s) || std::abs(onset_latency_s) > 1.0)
    check.fail("onset_latency_s", "finite and within +-1 s", onset_latency_s);
  if (!std::isfinite(silence_db)) check.fail("silence_db", "finite", silence_db);
}

struct DaviesTracker::Impl {
  DaviesConfig cfg;
  // Derived from cfg, in onset samples.
  int min_lag = 0, max_lag = 0;   // candidate beat periods [min_lag, max_lag]
  double rayleigh_lag = 0.0;
  int threshold_half_width = 0;
  double sigma = 0.0;             // context period prior width and tempo-change unit

  // Audio front end (push_audio only).
  Stft stft;
  ComplexDomainOnset onset;

  // The last `window` onset values, a ring; `head` is where the next goes.
  std::vector<float> ring;
  int head = 0;
  int filled = 0;
  std::int64_t count = 0;           // onset samples pushed
  int since_analysis = 0;
  float last_value = 0.0f;

  // Scratch for one analysis (sized once).
  std::vector<float> frame, thresholded, acf, comb, rayleigh, gaussian, recency, phase_score;
  std::vector<float> older_acf, newer_acf, flat, older_comb, newer_comb;  // fast_change: the window's halves

  // Model state.
  TrackerState state = TrackerState::general;
  bool halves_valid = false;         // fast_change: analyse_halves ran for this analysis
  double context_subdivision = 0.0;  // fast_change: see change_level
  double context_period = 0.0;
  std::vector<double> general_history;  // the last consistent_frames general periods, oldest first
  int history_size = 0;
  bool seeded_now = false;           // this analysis set a new hypothesis
  int votes3 = 0, votes4 = 0;
  double last_beat = kNoBeat;        // onset index of the last beat returned
  double covered_until = -1.0;       // beats up to this onset index have been predicted
  std::int64_t analyses = 0;
  Analysis analysis;
  std::vector<TrackedBeat> out;

  explicit Impl(const DaviesConfig& c)
      : cfg((c.validate(), c)), stft(c.stft()), onset(OnsetConfig{.bins = c.stft().bins(), .rectified = c.rectified_onset}) {
    min_lag = std::max(1, static_cast<int>(std::floor(cfg.period_of(cfg.max_bpm))));
    max_lag = static_cast<int>(std::ceil(cfg.period_of(cfg.min_bpm)));
    rayleigh_lag = cfg.period_of(cfg.rayleigh_bpm);
    threshold_half_width = static_cast<int>(std::lround(0.5 * cfg.threshold_window_s * cfg.odf_rate_hz()));
    sigma = cfg.context_sigma_s * cfg.odf_rate_hz();
    ring.assign(cfg.window, 0.0f);
    frame.assign(cfg.window, 0.0f);
    thresholded.assign(cfg.window, 0.0f);
    acf.assign(cfg.window, 0.0f);
    comb.assign(max_lag + 2, 0.0f);
    rayleigh.assign(max_lag + 2, 0.0f);
    gaussian.assign(max_lag + 2, 0.0f);
    recency.assign(cfg.window, 0.0f);
    phase_score.assign(max_lag + 2, 0.0f);
    older_acf.assign(cfg.window, 0.0f);
    newer_acf.assign(cfg.window, 0.0f);
    flat.assign(max_lag + 2, 1.0f);
    newer_comb.assign(max_lag + 2, 0.0f);
    older_comb.assign(max_lag + 2, 0.0f);
    rayleigh_weighting(rayleigh_lag, rayleigh);
    recency_weighting(cfg.alignment_half_life_s * cfg.odf_rate_hz(), recency);
    general_history.assign(std::max(cfg.consistent_frames, cfg.change_frames), 0.0);
    // At most one beat per min_lag in a step, plus the backfill of finish().
    out.reserve(cfg.window / min_lag + 4);
  }

  void reset() {
    stft.reset();
    onset.reset();
    std::fill(ring.begin(), ring.end(), 0.0f);
    head = filled = since_analysis = 0;
    count = 0;
    last_value = 0.0f;
    state = TrackerState::general;
    context_period = 0.0;
    history_size = 0;
    halves_valid = false;
    votes3 = votes4 = 0;
    last_beat = kNoBeat;
    covered_until = -1.0;
    analyses = 0;
    analysis = Analysis{};
    out.clear();
  }

  void remember_general(double period) {
    std::rotate(general_history.begin(), general_history.begin() + 1, general_history.end());
    general_history.back() = period;
    history_size = std::min(history_size + 1, static_cast<int>(general_history.size()));
  }
  // The last `frames` general periods agree, within consistency_sigmas (each read as
  // `change_level` does when `folded`).
  bool general_consistent(int frames, bool folded = false) const {
    if (history_size < frames) return false;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (auto it = general_history.end() - frames; it != general_history.end(); ++it) {
      const double p = folded ? change_level(*it) : *it;
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    return hi - lo <= cfg.consistency_sigmas * sigma;
  }
  // ... and all differ from the context period by more than change_sigmas.
  bool general_disagrees_with_context(int frames) const {
    if (history_size < frames) return false;
    return std::all_of(general_history.end() - frames, general_history.end(),
                       [&](double p) { return std::abs(change_level(p) - context_period) > cfg.change_sigmas * sigma; });
  }
  static double value_at(std::span<const float> x, double position) {
    const int i = static_cast<int>(std::floor(position));
    if (i < 0 || i + 1 >= static_cast<int>(x.size())) return 0.0;
    const double f = position - i;
    return (1.0 - f) * x[i] + f * x[i + 1];
  }
  // How strongly a pulse of period p is subdivided in two: ACF at p/2 over
  // ACF at p. A metrical level keeps it across a tempo step (the same
  // instruments play the same parts of the bar), other levels do not.
  static double subdivision(std::span<const float> a, double p) {
    const double at = value_at(a, p);
    return at > 0.0 ? value_at(a, 0.5 * p) / at : 0.0;
  }
  // Newest and oldest halves of the window (fast_change): their ACFs,
  // normalised by lag 0, and comb filter banks (flat weights).
  void analyse_halves(int n) {
    const int half = n / 2;
    for (auto [first, acf_out, comb_out] : {std::tuple{0, &older_acf, &older_comb},
                                            std::tuple{n - half, &newer_acf, &newer_comb}}) {
      std::vector<float>& h = *acf_out;
      unbiased_autocorrelation(std::span<const float>(thresholded.data() + first, half), std::span(h).first(half));
      const float norm = h[0] > 0.0f ? h[0] : 1.0f;
      for (int l = 0; l < half; ++l) h[l] /= norm;
      std::fill(h.begin() + half, h.end(), 0.0f);
      comb_filter_bank(std::span<const float>(h.data(), half), cfg.harmonics, flat, *comb_out);
    }
    context_subdivision = subdivision(older_acf, context_period);
    halves_valid = true;
  }
  // With fast_change, the metrical level (p/2, p or 2p) a new period p is
  // read at: the Rayleigh prior may prefer another level of the new tempo
  // than the context's, and a change must not switch level. The octave
  // nearest the context period in ratio, except that a slower reading (2p)
  // that is itself a change needs the signal's support: its subdivision in
  // the newest half must be nearer the context's (in the oldest half) than
  // p's. The ratio alone cannot tell 96 -> 144 BPM (72 at double tempo)
  // from 90 -> 140 (a true step).
  double change_level(double p) const {
    if (!cfg.fast_change || !(context_period > 0.0)) return p;
    double best = p;
    for (const double c : {0.5 * p, 2.0 * p})
      if (c >= min_lag && c <= max_lag &&
          std::abs(std::log(c / context_period)) < std::abs(std::log(best / context_period)))
        best = c;
    if (best > p && std::abs(best - context_period) > cfg.change_sigmas * sigma && halves_valid &&
        std::abs(subdivision(newer_acf, best) - context_subdivision) >=
            std::abs(subdivision(newer_acf, p) - context_subdivision))
      return p;
    return best;
  }
  // fast_change (see DaviesConfig): the period to switch to, or 0 to keep
  // the context. `paper_rule` is the paper's rule's new period (0: none).
  double tempo_change(double paper_rule) {
    for (std::size_t l = 0; l < comb.size(); ++l) comb[l] = newer_comb[l] * rayleigh[l];
    double share = 0.0;
    const double raw = pick_period(share);
    const double newer = raw > 0.0 ? change_level(raw) : 0.0;
    const double old_newer = value_at(newer_comb, context_period);
    const double old_older = value_at(older_comb, context_period);
    if (newer > 0.0 && std::abs(newer - context_period) > cfg.change_sigmas * sigma &&
        value_at(newer_acf, newer) >= cfg.change_support && value_at(newer_comb, newer) > old_newer &&
        old_newer < cfg.change_drop * old_older)
      return newer;
    if (paper_rule > 0.0 && value_at(newer_comb, paper_rule) > old_newer) return paper_rule;
    return 0.0;
  }

  void seed_context(double period, int n) {
    state = TrackerState::context;
    context_period = period;
    votes3 = votes4 = 0;
    seeded_now = true;
    (meter_from_acf(std::span(acf).first(n), period, cfg.meter_peak_lags) == 3 ? votes3 : votes4)++;
  }

  // Comb filter bank argmax over the candidate lags, interpolated; returns
  // 0 when the comb is flat (no periodicity at all). `share` gets the
  // peak's share of the output summed over the candidates.
  double pick_period(double& share) const {
    const int idx = argmax(comb, min_lag, max_lag + 1);
    double sum = 0.0;
    for (int l = min_lag; l <= max_lag; ++l) sum += comb[l];
    if (!(comb[idx] > 0.0f) || !(sum > 0.0)) {
      share = 0.0;
      return 0.0;
    }
    share = comb[idx] / sum;
    return quadratic_peak_position(comb, idx);
  }

  // One analysis of the window ending at the newest sample. `final` (end of
  // stream): beats go to the uncovered past instead of the next step.
  void analyse(bool final) {
    out.clear();
    ++analyses;
    since_analysis = 0;
    const int n = filled;
    const std::int64_t newest = count - 1;
    for (int i = 0; i < n; ++i) frame[i] = ring[(head - n + i + cfg.window) % cfg.window];

    Analysis a;
    a.odf_index = newest;
    a.time_s = cfg.time_of(double(newest));
    const int recent = std::min(cfg.step, n);
    bool any_recent = false;
    for (int i = n - recent; i < n; ++i) any_recent = any_recent || frame[i] > cfg.silence_odf;
    if (!any_recent) {
      bool any = false;
      for (int i = 0; i < n; ++i) any = any || frame[i] > cfg.silence_odf;
      if (!any) {  // a whole window of silence: whatever comes next is a new piece
        state = TrackerState::general;
        history_size = 0;
      }
      a.state = state;
      a.silent = true;
      a.meter = state == TrackerState::context ? current_meter() : 0;
      covered_until = std::max(covered_until, double(newest + (final ? 0 : cfg.step)));
      analysis = a;
      return;
    }

    const std::span<const float> odf(frame.data(), n);
    const std::span<float> thr(thresholded.data(), n);
    adaptive_threshold(odf, threshold_half_width, thr);
    unbiased_autocorrelation(thr, std::span(acf).first(n));
    const std::span<const float> acf_n(acf.data(), n);

    // General state: Rayleigh prior, always computed (it detects tempo changes).
    comb_filter_bank(acf_n, cfg.harmonics, rayleigh, comb);
    double share = 0.0;
    const double general = pick_period(share);
    a.general_period = general;
    if (general > 0.0) remember_general(general);

    double period = general;
    seeded_now = false;
    if (state == TrackerState::general) {
      if (general > 0.0 && general_consistent(cfg.consistent_frames)) seed_context(general, n);
    } else {
      // The halves need a full window (before it, the first hypothesis is new anyway).
      halves_valid = false;
      if (cfg.fast_change && n == cfg.window) analyse_halves(n);
      const bool paper_rule = general > 0.0 && general_disagrees_with_context(cfg.change_frames) &&
                              general_consistent(cfg.change_frames, true);
      const double changed = paper_rule ? change_level(general) : 0.0;
      const double to = halves_valid ? tempo_change(changed) : changed;
      if (to > 0.0) seed_context(to, n);  // a tempo change: the old hypothesis is dropped
    }
    if (state == TrackerState::context) {
      gaussian_weighting(context_period, sigma, gaussian);
      comb_filter_bank(acf_n, current_meter(), gaussian, comb);
      const double p = pick_period(share);
      if (p > 0.0) context_period = p;
      (meter_from_acf(acf_n, context_period, cfg.meter_peak_lags) == 3 ? votes3 : votes4)++;
      period = context_period;
      a.meter = current_meter();
    }
    a.state = state;
    a.confidence = share;
    if (!(period > 0.0)) {  // onsets but no periodicity (a single hit)
      covered_until = std::max(covered_until, double(newest + (final ? 0 : cfg.step)));
      analysis = a;
      return;
    }
    a.beat_period = period;
    a.bpm = cfg.bpm_of(period);

    // Beat alignment: phase = samples back from the newest sample to the last beat.
    const int phases = impulse_train_alignment(thr, period, recency, phase_score);
    // A new hypothesis (the first, or after a tempo change) chooses its phase
    // freely: the beat the prior would predict belongs to the old tempo, and
    // a prior of 0.125 period around it kept the phase wrong for several
    // analyses after a change.
    const bool prior = !seeded_now && state == TrackerState::context && last_beat != kNoBeat &&
                       double(newest) - last_beat < cfg.phase_prior_periods * period;
    if (prior) {
      const double predicted = std::fmod(double(newest) - last_beat, period);
      const double width = cfg.phase_sigma * period;
      for (int phi = 0; phi < phases; ++phi) {
        double d = std::abs(phi - predicted);
        d = std::min(d, period - d);
        phase_score[phi] *= static_cast<float>(std::exp(-0.5 * (d / width) * (d / width)));
      }
    }
    const int best = argmax(phase_score, 0, phases);
    const double phase = quadratic_peak_position(std::span(phase_score).first(phases), best);
    const double anchor = double(newest) - phase;  // the most recent beat in the window

    double from = final ? covered_until : double(newest);
    const double to = final ? double(newest) : double(newest + cfg.step);
    from = std::max(from, covered_until);
    double b = anchor + std::ceil((from - anchor) / period + 1e-9) * period;
    if (b <= from) b += period;
    for (; b <= to + 1e-9; b += period) {
      if (last_beat != kNoBeat && b - last_beat < cfg.min_beat_gap * period) continue;
      if (b < 0.0) continue;
      out.push_back(TrackedBeat{cfg.time_of(b), b, a.bpm, a.confidence});
      last_beat = b;
    }
    covered_until = std::max(covered_until, to);
    a.beats_predicted = static_cast<int>(out.size());
    analysis = a;
  }

  int current_meter() const { return votes3 > votes4 ? 3 : 4; }

  std::span<const TrackedBeat> push(float value) {
    if (!std::isfinite(value) || value < 0.0f)
      check.fail("onset values", "finite and >= 0", value);
    out.clear();
    last_value = value;
    ring[head] = value;
    head = (head + 1) % cfg.window;
    filled = std::min(filled + 1, cfg.window);
    ++count;
    if (++since_analysis >= cfg.step) analyse(false);
    return out;
  }
};

DaviesTracker::DaviesTracker(DaviesConfig cfg) : impl_(std::make_unique<Impl>(cfg)) {}
DaviesTracker::~DaviesTracker() = default;
DaviesTracker::DaviesTracker(DaviesTracker&&) noexcept = default;
DaviesTracker& DaviesTracker::operator=(DaviesTracker&&) noexcept = default;

const DaviesConfig& DaviesTracker::config() const { return impl_->cfg; }
std::int64_t DaviesTracker::odf_samples() const { return impl_->count; }
std::int64_t DaviesTracker::analyses() const { return impl_->analyses; }
const Analysis& DaviesTracker::last_analysis() const { return impl_->analysis; }
float DaviesTracker::last_onset_value() const { return impl_->last_value; }
void DaviesTracker::reset() { impl_->reset(); }

std::span<const TrackedBeat> DaviesTracker::push_odf(float onset_value) { return impl_->push(onset_value); }

std::span<const TrackedBeat> DaviesTracker::push_audio(std::span<const float> hop) {
  Impl& s = *impl_;
  if (static_cast<int>(hop.size()) != s.cfg.hop)
    util::size_error("davies", "push_audio needs exactly", std::size_t(s.cfg.hop), hop.size(), "samples");
  const std::span<const std::complex<float>> spectrum = s.stft.push(hop);
  float value = s.onset.push(spectrum);
  // The level of the whole frame (the onset value describes all of it, not
  // just the newest hop), by Parseval from the spectrum of the Hann-windowed
  // frame; 0.375 is the Hann window's mean square.
  const int n = s.cfg.frame, last = n / 2;
  double energy = std::norm(spectrum[0]) + std::norm(spectrum[last]);
  for (int k = 1; k < last; ++k) energy += 2.0 * std::norm(spectrum[k]);
  const double mean_square = energy / (double(n) * n) / 0.375;
  if (10.0 * std::log10(mean_square + 1e-30) < s.cfg.silence_db) value = 0.0f;
  return s.push(value);
}

std::span<const TrackedBeat> DaviesTracker::finish() {
  Impl& s = *impl_;
  s.out.clear();
  if (s.count > 0 && (s.since_analysis > 0 || s.analyses == 0)) s.analyse(true);
  return s.out;
}

}  // namespace robodance::beat
