// LiveSession: the causal tracker on a live stream, its beats reported once
// and in order, tempo changes, and the dancer fed with every beat.
#include <cmath>
#include <exception>
#include <optional>

#include "live_dancer_thread.hpp"
#include "robodance/audio/hop_cutter.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance {

void LiveSessionConfig::validate() const {
  tracker.validate();
  if (network) learned.validate();
  util::require(tempo_change_ratio > 0.0 && tempo_change_ratio < 1.0, "live session", "tempo_change_ratio", "in (0, 1)",
                tempo_change_ratio);
}

struct LiveSession::Impl {
  LiveSessionConfig cfg;
  std::optional<beat::DaviesTracker> davies;
  std::optional<beat::LearnedTracker> learned;
  int rate;
  std::vector<LiveListener*> listeners;
  LiveDancer* dancer = nullptr;
  std::unique_ptr<LiveDancerThread> dancer_thread;  // set_dancer(.., true)
  audio::HopCutter cut;          // the stream into the tracker's hops
  std::int64_t analyses_seen = 0;
  std::int64_t beats = 0;
  Seconds last_beat_s = -1e300;
  Bpm reported_bpm = 0.0;
  bool finished = false;

  explicit Impl(LiveSessionConfig c)
      : cfg((c.validate(), c)), cut(std::size_t(cfg.network ? cfg.network->features().hop : cfg.tracker.hop)) {
    if (cfg.network) {
      learned.emplace(cfg.network, cfg.learned);
      rate = learned->sample_rate();
    } else {
      davies.emplace(cfg.tracker);
      rate = cfg.tracker.sample_rate;
    }
  }

  // During a hop's handling: the time at that hop's end.
  Seconds now_s() const { return double(cut.samples_pushed()) / rate; }

  std::span<const beat::TrackedBeat> push_hop(std::span<const float> hop) {
    return davies ? davies->push_audio(hop) : learned->push_audio(hop);
  }

  void handle(std::span<const beat::TrackedBeat> predicted) {
    check_tempo();
    for (const beat::TrackedBeat& b : predicted) {
      // The tracker predicts each stretch of the stream once; guard the order
      // anyway, a listener scheduling moves relies on it.
      if (!(b.time_s > last_beat_s)) continue;
      last_beat_s = b.time_s;
      ++beats;
      const LiveBeat beat{b.time_s, b.bpm, b.confidence, now_s()};
      for (LiveListener* l : listeners) l->on_beat(beat);
      if (dancer_thread) dancer_thread->post(beat);
      else if (dancer) dancer->on_beat(beat, listeners);
    }
  }

  void check_tempo() {
    beat::Analysis a;
    if (davies) {
      if (davies->analyses() == analyses_seen) return;
      analyses_seen = davies->analyses();
      a = davies->last_analysis();
    } else {
      // The filter's tempo is read twice a second, as often as the paper's analyses.
      const std::int64_t every = std::int64_t(rate / 2 / learned->hop());
      if (learned->frames() / every == analyses_seen) return;
      analyses_seen = learned->frames() / every;
      a.time_s = now_s();
      a.bpm = learned->bpm();
      a.meter = 4;
      a.state = learned->following() ? beat::TrackerState::context : beat::TrackerState::general;
    }
    if (a.state != beat::TrackerState::context || !(a.bpm > 0.0)) return;
    if (reported_bpm > 0.0 && std::abs(a.bpm - reported_bpm) <= cfg.tempo_change_ratio * reported_bpm) return;
    const LiveTempo t{a.time_s, reported_bpm, a.bpm, a.state, a.meter};
    reported_bpm = a.bpm;
    for (LiveListener* l : listeners) l->on_tempo(t);
    if (dancer_thread) dancer_thread->post(t);
    else if (dancer) dancer->on_tempo(t, listeners);
  }
};

LiveSession::LiveSession(LiveSessionConfig cfg) : impl_(std::make_unique<Impl>(cfg)) {}
LiveSession::~LiveSession() = default;

void LiveSession::add_listener(LiveListener* listener) {
  if (listener) impl_->listeners.push_back(listener);
}
void LiveSession::set_dancer(LiveDancer* dancer, bool own_thread) {
  impl_->dancer_thread.reset();
  impl_->dancer = dancer;
  if (dancer && own_thread) impl_->dancer_thread = std::make_unique<LiveDancerThread>(*dancer);
}

void LiveSession::push(std::span<const float> mono) {
  Impl& s = *impl_;
  if (s.finished) throw Error("live session", "push after finish");
  s.cut.push(mono, [&](std::span<const float> hop) { s.handle(s.push_hop(hop)); });
  if (s.dancer_thread) s.dancer_thread->drain(s.listeners);
}

void LiveSession::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  s.finished = true;
  s.handle(s.davies ? s.davies->finish() : s.learned->finish());
  // Every move and learned event reaches the log before its end line, even
  // when the dancer's backend faulted (rethrown after the end line).
  std::exception_ptr error;
  try {
    if (s.dancer_thread) s.dancer_thread->finish(s.listeners);
    else if (s.dancer) s.dancer->wait_for_learning(s.listeners);
  } catch (const std::exception& e) {
    error = std::current_exception();
    for (LiveListener* l : s.listeners) l->on_warning(s.now_s(), e.what());
  }
  for (LiveListener* l : s.listeners) l->on_end(s.now_s());
  if (error) std::rethrow_exception(error);
}

void LiveSession::warn(const std::string& message) {
  for (LiveListener* l : impl_->listeners) l->on_warning(impl_->now_s(), message);
}

Seconds LiveSession::time_s() const { return impl_->now_s(); }
int LiveSession::sample_rate() const { return impl_->rate; }
const char* LiveSession::tracker_name() const { return impl_->davies ? "paper" : "learned"; }
std::int64_t LiveSession::beats() const { return impl_->beats; }
Bpm LiveSession::bpm() const { return impl_->reported_bpm; }

}  // namespace robodance::dance
