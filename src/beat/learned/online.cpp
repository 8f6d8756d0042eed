// The learned method live: the beat DBN's forward filter, and the tracker
// that runs spectrogram -> causal network -> filter one hop at a time and
// announces each beat shortly before it is due.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "dbn_model.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/audio/hop_cutter.hpp"
#include "robodance/beat/block_tracker.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

// --- the filter -------------------------------------------------------------

namespace {
using Pair = detail::Doubles2;

// Multiplies s[0..len) by w, keeping a running maximum and mass in four
// pairs of lanes: one pair's maxpd and addpd wait on the last, so fewer
// lanes leave the loop waiting on latency. The maximum is exact in any
// order; the mass is summed in another order than a plain loop's, so the
// confidence (a ratio of masses) may differ from one in the last bits.
struct Lanes {
  Pair m[4] = {}, t[4] = {};
  double max() const {
    const Pair a = m[0] < m[1] ? m[1] : m[0], b = m[2] < m[3] ? m[3] : m[2], c = a < b ? b : a;
    return std::max(c[0], c[1]);
  }
  double sum() const {
    const Pair c = (t[0] + t[1]) + (t[2] + t[3]);
    return c[0] + c[1];
  }
};

void weigh_run(double* __restrict s, int len, double w, Lanes& lanes) {
  const Pair wv = {w, w};
  Lanes l = lanes;
  int k = 0;
  for (; k + 8 <= len; k += 8)
    for (int q = 0; q < 4; ++q) {
      Pair v;
      std::memcpy(&v, s + k + 2 * q, sizeof v);
      v *= wv;
      std::memcpy(s + k + 2 * q, &v, sizeof v);
      l.m[q] = l.m[q] < v ? v : l.m[q];
      l.t[q] += v;
    }
  for (; k < len; ++k) {
    const double v = s[k] * w;
    s[k] = v;
    const Pair one = {v, 0.0};
    l.m[0] = l.m[0] < one ? one : l.m[0];
    l.t[0] += one;
  }
  lanes = l;
}
}  // namespace

struct BeatDbnFilter::Impl {
  BeatDbnConfig cfg;
  detail::DbnModel m;
  // Each tempo's probabilities are a ring, as in the Viterbi decoder:
  // position p sits at slot (head + p) mod T_i, so a frame's step along the
  // beat is one index change per tempo instead of moving every state.
  std::vector<double> alpha, last, fresh, prior, mass;
  // The possible tempo changes only, row by row: row i holds the
  // probabilities of moving to tempi m.to_lo[i]..m.to_hi[i]-1, from
  // row_at[i] (all of it then stays in the first-level cache with alpha).
  std::vector<double> band;
  std::vector<std::size_t> row_at;
  std::vector<int> head;
  // alpha is kept at an unknown power of two times the posterior: scaling
  // by a power of two is exact, so the path of the numbers does not depend
  // on how the total was summed; only the confidence (a ratio) does.
  double scale_next = 1.0;
  std::int64_t frames = 0;
  std::size_t best_tempo = 0;
  int best_pos = 0;
  double confidence = 0.0;

  std::vector<int> region_slot;      ///< scratch: one tempo's beat-region slots
  std::vector<double> region_value;  ///< and their states

  explicit Impl(const BeatDbnConfig& c) : cfg(c), m(c) {
    const std::size_t n = m.interval.size();
    const std::size_t widest = std::size_t(*std::max_element(m.region.begin(), m.region.end()));
    region_slot.resize(widest);
    region_value.resize(widest);
    alpha.assign(m.offset.back(), 1.0 / double(m.offset.back()));
    last.resize(n);
    fresh.resize(n);
    mass.resize(n);
    head.assign(n, 0);
    for (double p : m.prior) prior.push_back(std::exp(p));
    for (std::size_t i = 0; i < n; ++i) {
      row_at.push_back(band.size() - m.to_lo[i]);
      for (std::size_t j = m.to_lo[i]; j < m.to_hi[i]; ++j) band.push_back(std::exp(m.log_trans[i * n + j]));
    }
  }

  void push(float activation) {
    const std::size_t n = m.interval.size();
    const double a = std::clamp(double(activation), 1e-6, 1.0 - 1e-6);
    const double at = a, off = (1.0 - a) / (cfg.observation_lambda - 1.0);
    if (frames > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        const int len = m.interval[i];
        head[i] = (head[i] + len - 1) % len;  // the old last position's slot becomes position 0
        last[i] = alpha[m.offset[i] + std::size_t(head[i])];
      }
      // Row by row: each fresh[j] still sums over i in ascending order, but
      // the inner loop runs over j, independent sums that vectorise.
      std::fill(fresh.begin(), fresh.end(), 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        const double li = last[i];
        const double* __restrict row = band.data() + row_at[i];  // indexed by j
        double* __restrict f = fresh.data();
        for (std::size_t j = m.to_lo[i]; j < m.to_hi[i]; ++j) f[j] += li * row[j];
      }
      for (std::size_t j = 0; j < n; ++j) alpha[m.offset[j] + std::size_t(head[j])] = fresh[j];
    }
    double total = 0.0, best = -1.0;
    const std::size_t was_tempo = best_tempo;
    const int was_pos = best_pos;
    for (std::size_t i = 0; i < n; ++i) {
      const int len = m.interval[i], after = m.after[i], before = m.before[i];
      const double w_off = off * prior[i] * scale_next, w_at = at * prior[i] * scale_next;
      // One pass over the ring in memory order at the off-beat weight, with
      // the beat region's states (a few, around slot head) taken out first
      // and weighed after: each state is still multiplied once by its own
      // weight, and the pass is one loop, not up to four short ones.
      double* s = alpha.data() + m.offset[i];
      int* slot = region_slot.data();
      double* keep = region_value.data();
      const int region = before + after;
      for (int r = 0; r < region; ++r) {
        const int sl = head[i] + r - before;
        slot[r] = sl < 0 ? sl + len : (sl >= len ? sl - len : sl);
        keep[r] = s[slot[r]];
        s[slot[r]] = 0.0;  // adds nothing to the pass's maximum or mass (all states are >= 0)
      }
      Lanes lanes;
      weigh_run(s, len, w_off, lanes);
      for (int r = 0; r < region; ++r) {
        const double v = keep[r] * w_at;
        s[slot[r]] = v;
        const Pair one = {v, 0.0};
        lanes.m[0] = lanes.m[0] < one ? one : lanes.m[0];
        lanes.t[0] += one;
      }
      const double peak = lanes.max();
      mass[i] = lanes.sum();
      total += mass[i];
      if (peak > best) best = peak, best_tempo = i;
    }
    // The first position of the best tempo holding the maximum.
    const int len = m.interval[best_tempo];
    const double* s = alpha.data() + m.offset[best_tempo];
    best_pos = 0;
    for (int p = 0, slot = head[best_tempo]; p < len; ++p, slot = slot + 1 == len ? 0 : slot + 1)
      if (s[slot] == best) {
        best_pos = p;
        break;
      }
    if (!(total > 0.0) || !std::isfinite(total)) {  // underflow (or a NaN activation): start over
      best_tempo = was_tempo, best_pos = was_pos;  // and say what was said before
      std::fill(alpha.begin(), alpha.end(), 1.0 / double(alpha.size()));
      std::fill(head.begin(), head.end(), 0);
      scale_next = 1.0;
      confidence = 0.0;
    } else {
      int e = 0;
      std::frexp(total, &e);
      // At most 2^1000: a subnormal total (an extreme tempo prior) must not
      // make the scale infinite.
      scale_next = std::ldexp(1.0, -std::max(e, -1000));
      double near = 0.0;
      const double t0 = m.interval[best_tempo];
      for (std::size_t i = 0; i < n; ++i)
        if (std::abs(m.interval[i] / t0 - 1.0) <= 0.04) near += mass[i];
      confidence = near / total;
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
  if (!(min_onsets >= 1 && min_onsets <= 1000)) check.fail("min_onsets", "in 1..1000", min_onsets);
  if (!(onset_activation >= 0.0f && onset_activation < 1.0f)) check.fail("onset_activation", "in [0, 1)", onset_activation);
  if (!(onset_window_s > 0.0 && onset_window_s <= 600.0)) check.fail("onset_window_s", "in (0, 600] s", onset_window_s);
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
  float last_activation = 0.0f, before_last = 0.0f;
  bool following = false;
  std::vector<Seconds> onsets;  ///< ring: the last min_onsets onsets' times
  std::size_t next_onset = 0;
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
        offset_s(net->features().frame_offset_s()),
        onsets(std::size_t(cfg.min_onsets), -1e300) {
    out.reserve(4);
  }

  std::span<const TrackedBeat> push(std::span<const float> hop) { return push_frame(spec.push(hop)); }
  std::span<const TrackedBeat> push_spectrum(std::span<const std::complex<float>> X) {
    return push_frame(spec.push_spectrum(X));
  }

  // One spectrogram frame, a hop of audio after the last.
  std::span<const TrackedBeat> push_frame(std::span<const float> frame) {
    out.clear();
    samples += net->features().hop;
    const auto act = stream.push(frame);
    // The last frame's onset, seen now that its next frame is here.
    if (is_activation_onset(before_last, last_activation, act.beat, cfg.onset_activation)) {
      onsets[next_onset] = double(samples - net->features().hop) / net->features().sample_rate;
      next_onset = (next_onset + 1) % onsets.size();
    }
    before_last = last_activation;
    last_activation = act.beat;
    filter.push(act.beat);
    const std::int64_t t = filter.frames() - 1;
    const Seconds now = double(samples) / net->features().sample_rate;
    if (act.beat >= cfg.dbn.threshold && !frame.empty() && *std::max_element(frame.begin(), frame.end()) >= cfg.silence_band)
      last_heard = now;
    // onsets[next_onset]: the oldest of the last min_onsets.
    following = now >= cfg.warmup_s && now - last_heard <= cfg.quiet_s && now - onsets[next_onset] <= cfg.onset_window_s &&
                filter.confidence() >= cfg.min_confidence && act.beat == act.beat;
    if (!following) return out;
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
std::span<const TrackedBeat> LearnedTracker::push_spectrum(std::span<const std::complex<float>> frame) {
  return impl_->push_spectrum(frame);  // LogSpectrogram checks the size
}
StftConfig LearnedTracker::stft() const { return impl_->spec.stft(); }
std::span<const TrackedBeat> LearnedTracker::finish() {
  impl_->out.clear();
  return impl_->out;
}
Bpm LearnedTracker::bpm() const { return impl_->filter.frames() ? impl_->filter.bpm() : 0.0; }
double LearnedTracker::confidence() const { return impl_->filter.confidence(); }
bool LearnedTracker::following() const { return impl_->following; }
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
      : tracker_(std::move(net), cfg), hop_(std::size_t(tracker_.hop())), cut_(hop_) {}
  int sample_rate() const override { return tracker_.sample_rate(); }
  void push(std::span<const float> samples) override {
    samples_ += samples.size();
    cut_.push(samples, [&](std::span<const float> hop) {
      for (const TrackedBeat& b : tracker_.push_audio(hop)) times_.push_back(b.time_s);
    });
  }
  std::optional<StftConfig> spectrum() const override { return tracker_.stft(); }
  void push_spectrum(std::span<const std::complex<float>> frame) override {
    samples_ += hop_;
    for (const TrackedBeat& b : tracker_.push_spectrum(frame)) times_.push_back(b.time_s);
  }
  Beats finish() override { return collect(tracker_, times_, double(samples_) / tracker_.sample_rate()); }

 private:
  LearnedTracker tracker_;
  std::size_t hop_;
  audio::HopCutter cut_;
  std::vector<Seconds> times_;
  std::size_t samples_ = 0;
};
}  // namespace

std::unique_ptr<BlockTracker> learned_causal_block_tracker(std::shared_ptr<const BeatNetwork> net,
                                                           const LearnedTrackerConfig& cfg) {
  return std::make_unique<CausalBlocks>(std::move(net), cfg);
}

}  // namespace robodance::beat
