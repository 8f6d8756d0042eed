// The learned method live: the beat DBN's forward filter, and the tracker
// that runs spectrogram -> causal network -> filter one hop at a time and
// announces each beat shortly before it is due.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "dbn_model.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/beat/block_tracker.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

// --- the filter -------------------------------------------------------------

struct BeatDbnFilter::Impl {
  BeatDbnConfig cfg;
  detail::DbnModel m;
  std::vector<double> alpha, last, trans, prior;
  std::int64_t frames = 0;
  std::size_t best_tempo = 0;
  int best_pos = 0;
  double confidence = 0.0;

  explicit Impl(const BeatDbnConfig& c) : cfg(c), m(c) {
    const std::size_t n = m.interval.size();
    alpha.assign(m.offset.back(), 1.0 / double(m.offset.back()));
    last.resize(n);
    trans.resize(n * n);
    for (std::size_t k = 0; k < n * n; ++k) trans[k] = std::exp(m.log_trans[k]);
    for (double p : m.prior) prior.push_back(std::exp(p));
  }

  void push(float activation) {
    const std::size_t n = m.interval.size();
    const double a = std::clamp(double(activation), 1e-6, 1.0 - 1e-6);
    const double at = a, off = (1.0 - a) / (cfg.observation_lambda - 1.0);
    if (frames > 0) {
      for (std::size_t i = 0; i < n; ++i) last[i] = alpha[m.offset[i + 1] - 1];
      for (std::size_t i = 0; i < n; ++i) {
        double* s = alpha.data() + m.offset[i];
        std::copy_backward(s, s + m.interval[i] - 1, s + m.interval[i]);
      }
      for (std::size_t j = 0; j < n; ++j) {
        double sum = 0.0;
        for (std::size_t i = 0; i < n; ++i) sum += last[i] * trans[i * n + j];
        alpha[m.offset[j]] = sum;
      }
    }
    double total = 0.0, best = -1.0;
    std::vector<double>& mass = last;  // reused: per-tempo posterior mass
    for (std::size_t i = 0; i < n; ++i) {
      double* s = alpha.data() + m.offset[i];
      double tempo_mass = 0.0;
      for (int p = 0; p < m.interval[i]; ++p) {
        s[p] *= (m.at_beat(i, p) ? at : off) * prior[i];
        tempo_mass += s[p];
        if (s[p] > best) best = s[p], best_tempo = i, best_pos = p;
      }
      mass[i] = tempo_mass;
      total += tempo_mass;
    }
    if (!(total > 0.0) || !std::isfinite(total)) {  // underflow: start over
      std::fill(alpha.begin(), alpha.end(), 1.0 / double(alpha.size()));
      confidence = 0.0;
    } else {
      for (double& v : alpha) v /= total;
      double near = 0.0;
      const double t0 = m.interval[best_tempo];
      for (std::size_t i = 0; i < n; ++i)
        if (std::abs(m.interval[i] / t0 - 1.0) <= 0.04) near += mass[i] / total;
      confidence = near;
    }
    ++frames;
  }
};

BeatDbnFilter::BeatDbnFilter(const BeatDbnConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
BeatDbnFilter::~BeatDbnFilter() = default;
BeatDbnFilter::BeatDbnFilter(BeatDbnFilter&&) noexcept = default;
BeatDbnFilter& BeatDbnFilter::operator=(BeatDbnFilter&&) noexcept = default;
void BeatDbnFilter::push(float a) { impl_->push(a); }
std::int64_t BeatDbnFilter::frames() const { return impl_->frames; }
double BeatDbnFilter::beat_period() const { return impl_->m.interval[impl_->best_tempo]; }
Bpm BeatDbnFilter::bpm() const { return impl_->m.bpm(impl_->best_tempo, impl_->cfg.frame_rate_hz); }
double BeatDbnFilter::confidence() const { return impl_->confidence; }
int BeatDbnFilter::frames_to_next_beat() const { return impl_->m.interval[impl_->best_tempo] - impl_->best_pos; }

// --- the tracker ------------------------------------------------------------

void LearnedTrackerConfig::validate() const {
  dbn.validate();
  constexpr util::Checks check{"learned tracker"};
  if (!(announce_ahead_s >= 0.0 && announce_ahead_s <= 2.0)) check.fail("announce_ahead_s", "in 0..2 s", announce_ahead_s);
  if (!(warmup_s >= 0.0 && warmup_s <= 60.0)) check.fail("warmup_s", "in 0..60 s", warmup_s);
  if (!(min_confidence >= 0.0 && min_confidence <= 1.0)) check.fail("min_confidence", "in 0..1", min_confidence);
  if (!(min_beat_gap > 0.0 && min_beat_gap < 1.0)) check.fail("min_beat_gap", "in (0, 1)", min_beat_gap);
  if (!(quiet_s > 0.0 && quiet_s <= 60.0)) check.fail("quiet_s", "in (0, 60] s", quiet_s);
}

struct LearnedTracker::Impl {
  std::shared_ptr<const BeatNetwork> net;
  LearnedTrackerConfig cfg;
  LogSpectrogram spec;
  BeatNetworkStream stream;
  BeatDbnFilter filter;
  double fps, offset_s;
  std::int64_t samples = 0;
  Seconds last_announced = -1e300;
  Seconds last_heard = -1e300;  ///< the last frame whose activation reached dbn.threshold
  float last_activation = 0.0f;
  std::vector<TrackedBeat> out;

  static LearnedTrackerConfig with_rate(LearnedTrackerConfig c, double fps) {
    c.dbn.frame_rate_hz = fps;
    return c;
  }
  Impl(std::shared_ptr<const BeatNetwork> n, const LearnedTrackerConfig& c)
      : net(std::move(n)),
        cfg(with_rate(c, net->features().frame_rate_hz())),
        spec(net->features()),
        stream(net),
        filter((cfg.validate(), cfg.dbn)),
        fps(net->features().frame_rate_hz()),
        offset_s(net->features().frame_offset_s()) {
    out.reserve(4);
  }

  std::span<const TrackedBeat> push(std::span<const float> hop) {
    out.clear();
    const auto frame = spec.push(hop);
    samples += std::int64_t(hop.size());
    const auto act = stream.push(frame);
    last_activation = act.beat;
    filter.push(act.beat);
    const std::int64_t t = filter.frames() - 1;
    const Seconds now = double(samples) / net->features().sample_rate;
    if (act.beat >= cfg.dbn.threshold && !frame.empty() && *std::max_element(frame.begin(), frame.end()) >= cfg.silence_band)
      last_heard = now;
    if (now < cfg.warmup_s || now - last_heard > cfg.quiet_s || filter.confidence() < cfg.min_confidence ||
        act.beat != act.beat)
      return out;
    const double next = double(t + filter.frames_to_next_beat());
    const Seconds when = next / fps + offset_s;
    const double period_s = filter.beat_period() / fps;
    if (when - now <= cfg.announce_ahead_s && when > now && when - last_announced >= cfg.min_beat_gap * period_s) {
      last_announced = when;
      out.push_back({when, next, filter.bpm(), filter.confidence()});
    }
    return out;
  }
};

LearnedTracker::LearnedTracker(std::shared_ptr<const BeatNetwork> net, LearnedTrackerConfig cfg)
    : impl_(std::make_unique<Impl>(std::move(net), cfg)) {}
LearnedTracker::~LearnedTracker() = default;
LearnedTracker::LearnedTracker(LearnedTracker&&) noexcept = default;
LearnedTracker& LearnedTracker::operator=(LearnedTracker&&) noexcept = default;
int LearnedTracker::hop() const { return impl_->net->features().hop; }
int LearnedTracker::sample_rate() const { return impl_->net->features().sample_rate; }
std::span<const TrackedBeat> LearnedTracker::push_audio(std::span<const float> hop) {
  util::check_size("learned tracker", "push needs exactly", std::size_t(this->hop()), hop.size(), "samples");
  return impl_->push(hop);
}
std::span<const TrackedBeat> LearnedTracker::finish() {
  impl_->out.clear();
  return impl_->out;
}
Bpm LearnedTracker::bpm() const { return impl_->filter.frames() ? impl_->filter.bpm() : 0.0; }
double LearnedTracker::confidence() const { return impl_->filter.confidence(); }
std::int64_t LearnedTracker::frames() const { return impl_->filter.frames(); }
float LearnedTracker::last_beat_activation() const { return impl_->last_activation; }

namespace {
Beats collect(LearnedTracker& tracker, const std::vector<Seconds>& times, Seconds duration_s) {
  Beats b;
  b.duration_s = duration_s;
  for (Seconds t : times)
    if (t <= duration_s) b.times_s.push_back(t);
  if (b.times_s.size() >= 2) {
    std::vector<double> ibi;
    for (std::size_t k = 1; k < b.times_s.size(); ++k) ibi.push_back(b.times_s[k] - b.times_s[k - 1]);
    std::nth_element(ibi.begin(), ibi.begin() + long(ibi.size() / 2), ibi.end());
    b.bpm = 60.0 / ibi[ibi.size() / 2];
  } else {
    b.bpm = tracker.bpm();
  }
  b.silent = b.times_s.empty();
  return b;
}
}  // namespace

Beats track_learned_causal(std::span<const float> samples, std::shared_ptr<const BeatNetwork> net,
                           const LearnedTrackerConfig& cfg) {
  LearnedTracker tracker(net, cfg);
  const std::size_t hop = std::size_t(tracker.hop());
  std::vector<Seconds> times;
  for (std::size_t i = 0; i + hop <= samples.size(); i += hop)
    for (const TrackedBeat& b : tracker.push_audio(samples.subspan(i, hop))) times.push_back(b.time_s);
  return collect(tracker, times, double(samples.size()) / tracker.sample_rate());
}

Beats track_learned_causal(audio::MonoStream& stream, std::shared_ptr<const BeatNetwork> net,
                           const LearnedTrackerConfig& cfg) {
  const auto tracker = learned_causal_block_tracker(std::move(net), cfg);
  if (stream.sample_rate() != tracker->sample_rate())
    throw Error("learned tracker", "stream at " + std::to_string(stream.sample_rate()) + " Hz, the network needs " +
                                       std::to_string(tracker->sample_rate()));
  return track_blocks(stream, *tracker);
}

namespace {
class CausalBlocks final : public BlockTracker {
 public:
  CausalBlocks(std::shared_ptr<const BeatNetwork> net, const LearnedTrackerConfig& cfg)
      : tracker_(std::move(net), cfg), hop_(std::size_t(tracker_.hop())) {}
  int sample_rate() const override { return tracker_.sample_rate(); }
  void push(std::span<const float> samples) override {
    samples_ += samples.size();
    pending_.insert(pending_.end(), samples.begin(), samples.end());
    std::size_t used = 0;
    for (; used + hop_ <= pending_.size(); used += hop_)
      for (const TrackedBeat& b : tracker_.push_audio(std::span<const float>(pending_).subspan(used, hop_)))
        times_.push_back(b.time_s);
    pending_.erase(pending_.begin(), pending_.begin() + long(used));
  }
  Beats finish() override { return collect(tracker_, times_, double(samples_) / tracker_.sample_rate()); }

 private:
  LearnedTracker tracker_;
  std::size_t hop_;
  std::vector<float> pending_;  ///< less than a hop, kept for the next block
  std::vector<Seconds> times_;
  std::size_t samples_ = 0;
};
}  // namespace

std::unique_ptr<BlockTracker> learned_causal_block_tracker(std::shared_ptr<const BeatNetwork> net,
                                                           const LearnedTrackerConfig& cfg) {
  return std::make_unique<CausalBlocks>(std::move(net), cfg);
}

}  // namespace robodance::beat
