// LiveDancer: each move starts on a predicted beat and lasts beats_per_move
// beats at that beat's tempo, the pose chosen from its tempo band's Q table.
#include <algorithm>
#include <chrono>
#include <deque>
#include <future>
#include <numeric>

#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"

namespace robodance::dance {

struct LiveDancer::Impl {
  struct Learned {
    learn::LearningResult result;
    double took_ms = 0.0;
  };
  struct Job {
    int band = -1;
    Seconds at_s = 0.0;
    std::future<Learned> result;
  };

  robot::Backend& backend;
  robot::PoseSet poses;
  LiveDanceConfig cfg;
  BandLearner learner;
  std::vector<std::optional<learn::QTable>> tables;
  robot::PathMemo memo;  // answers for cfg.learning.command.collision
  const robot::CommandConfig& gate() const { return cfg.learning.command; }
  int state = 0;             // pose the arms are at (Q-learning state)
  Seconds deadline_s = 0.0;  // of the last move started
  int moves = 0;
  int learned = 0;
  bool precomputed = false;
  std::vector<int> order;    // scratch: actions by Q

  Impl(robot::Backend& b, robot::PoseSet p, LiveDanceConfig c, BandLearner l)
      : backend(b), poses(std::move(p)), cfg((c.validate(), c)), learner(std::move(l)), memo(b.model(), cfg.learning.command.collision) {
    if (poses.size() < 2) throw Error("live dance", "need at least 2 poses");
    tables.resize(std::size_t(cfg.bands.count()));
    queued.assign(tables.size(), 0);
    requested_at.assign(tables.size(), 0.0);
    if (!learner) {
      // The learner's path memo is shared by every band: the same pose pairs.
      auto shared_memo = std::make_shared<robot::PathMemo>(backend.model(), cfg.learning.command.collision);
      learner = [model = backend.model(), ps = poses, lc = cfg.learning, margin = cfg.move_margin_s,
                 shared_memo](Bpm bpm) {
        // The tempo at which beats_per_move beats last the move less the margin.
        const double move_s = lc.beats_per_move * 60.0 / bpm - margin;
        return learn_band_kinematic(model, ps, lc.beats_per_move * 60.0 / move_s, lc, shared_memo.get());
      };
    }
    state = std::max(0, poses.index_of(cfg.start_pose));
    backend.go_to(poses.poses[std::size_t(state)].q);  // clock 0 = stream time 0
    backend.set_recording(cfg.record_hz);
    order.resize(std::size_t(poses.size()));
  }

  void store(int band, learn::LearningResult r, double took_ms, Seconds at_s,
             const std::vector<LiveListener*>& listeners) {
    r.table.check_matches(poses, "live dance: band learner");
    tables[std::size_t(band)] = std::move(r.table);
    ++learned;
    const LiveLearned ev{band,    cfg.bands.lower(band), cfg.bands.upper(band), int(r.rewards.size()),
                         r.rewards.empty() ? 0.0 : r.mean_reward(), took_ms, at_s};
    for (LiveListener* l : listeners) l->on_learned(ev);
  }

  // At the band's fastest tempo: what fits in 4 beats there fits in the whole band.
  Learned run_learner(int band) {
    const auto t0 = std::chrono::steady_clock::now();
    learn::LearningResult r = learner(cfg.bands.upper(band));
    return {std::move(r), std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()};
  }

  // Learns `band` now, on this thread.
  learn::QTable& table(int band, const std::vector<LiveListener*>& listeners, Seconds at_s) {
    auto& t = tables[std::size_t(band)];
    if (t) return *t;
    wait_running(listeners);  // the learner (and its path memo) runs one band at a time
    if (t) return *t;
    Learned l = run_learner(band);
    store(band, std::move(l.result), l.took_ms, at_s, listeners);
    return *t;
  }

  // ---- Learning in the background: one band at a time, in request order.
  void request(int band, Seconds at_s) {
    if (tables[std::size_t(band)] || queued[std::size_t(band)]) return;
    queued[std::size_t(band)] = 1;
    requested_at[std::size_t(band)] = at_s;
    pending.push_back({band, at_s});
    start_next();
  }
  void start_next() {
    if (running || pending.empty()) return;
    const auto [band, at_s] = pending.front();
    pending.pop_front();
    running.emplace(Job{band, at_s, std::async(std::launch::async, [this, b = band] { return run_learner(b); })});
  }
  void finish_running(const std::vector<LiveListener*>& listeners) {
    Job job = std::move(*running);
    running.reset();
    queued[std::size_t(job.band)] = 0;
    Learned l = job.result.get();  // a learner's exception reaches the caller here
    if (!tables[std::size_t(job.band)]) store(job.band, std::move(l.result), l.took_ms, job.at_s, listeners);
    start_next();
  }
  void collect(const std::vector<LiveListener*>& listeners) {
    while (running && running->result.wait_for(std::chrono::seconds(0)) == std::future_status::ready)
      finish_running(listeners);
  }
  void wait_running(const std::vector<LiveListener*>& listeners) {
    if (running) finish_running(listeners);
  }

  // The table a move at `band` uses: its own once learned; while it is being
  // learned, the nearest band that is (the dance goes on at the new tempo,
  // with moves chosen for a neighbouring one); -1 while none is learned yet
  // (the dance starts once the first table is ready: the audio never waits).
  int usable_band(int band, const std::vector<LiveListener*>& listeners, Seconds at_s) {
    collect(listeners);
    if (tables[std::size_t(band)]) return band;
    if (!cfg.learn_in_background) {
      table(band, listeners, at_s);
      return band;
    }
    request(band, at_s);
    // A stream faster than real time (a pipe, a file at --speed 0) outruns the
    // learning: past the lag, wait for the band (at real speed it is ready long before).
    if (at_s - requested_at[std::size_t(band)] > cfg.max_learning_lag_s) {
      while (!tables[std::size_t(band)]) {
        if (!running) start_next();
        finish_running(listeners);
      }
      return band;
    }
    const int n = int(tables.size());
    for (int k = 1; k < n; ++k)
      for (int c : {band - k, band + k})
        if (c >= 0 && c < n && tables[std::size_t(c)]) return c;
    return -1;
  }

  std::deque<std::pair<int, Seconds>> pending;
  std::vector<char> queued;       // per band: pending or running
  std::vector<Seconds> requested_at;  // per band: stream time its learning was asked for
  // Last: destroyed first, so a learning still running ends before what it uses.
  std::optional<Job> running;
};

LiveDancer::LiveDancer(robot::Backend& backend, robot::PoseSet poses, LiveDanceConfig cfg, BandLearner learner)
    : impl_(std::make_unique<Impl>(backend, std::move(poses), cfg, std::move(learner))) {}
LiveDancer::~LiveDancer() = default;

void LiveDancer::on_tempo(const LiveTempo& tempo, const std::vector<LiveListener*>& listeners) {
  Impl& d = *impl_;
  d.collect(listeners);
  if (d.cfg.learn_in_background && tempo.bpm > 0.0) d.request(d.cfg.bands.band_of(tempo.bpm), tempo.at_s);
}

void LiveDancer::wait_for_learning(const std::vector<LiveListener*>& listeners) {
  Impl& d = *impl_;
  while (d.running || !d.pending.empty()) {
    if (!d.running) d.start_next();
    d.finish_running(listeners);
  }
}

double LiveDancer::learn_all(const std::vector<LiveListener*>& listeners, Seconds at_s) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int b = 0; b < impl_->cfg.bands.count(); ++b) impl_->table(b, listeners, at_s);
  impl_->precomputed = true;
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::optional<LiveMove> LiveDancer::on_beat(const LiveBeat& beat, const std::vector<LiveListener*>& listeners) {
  Impl& d = *impl_;
  if (d.cfg.precompute && !d.precomputed) learn_all(listeners, beat.known_at_s);
  d.collect(listeners);
  // Before the first band is learned, the tracker's first beats (from 1.5 s
  // on) name the tempo to learn, so the first move at context_s seldom waits.
  if (d.cfg.learn_in_background && d.learned == 0 && !d.running && d.pending.empty() && beat.bpm > 0.0)
    d.request(d.cfg.bands.band_of(beat.bpm), beat.known_at_s);
  if (beat.time_s < d.cfg.context_s || !(beat.bpm > 0.0)) return std::nullopt;
  // A beat known only once it has passed (the stream's last predictions)
  // cannot start a move on time.
  if (beat.time_s < beat.known_at_s) return std::nullopt;
  const Seconds period = 60.0 / beat.bpm;
  if (d.moves > 0 && beat.time_s < d.deadline_s - 0.5 * period) return std::nullopt;

  // The backend cannot start before the previous deadline; a beat slightly
  // earlier (the tempo sped up) starts the move there, due on the beat grid.
  // A beat a little later (the prediction moved by a few ms, or the tempo
  // slowed) starts it there too, a hair longer: a hold of a few ms between
  // two moves would be a goal of its own to a real robot, too short to be
  // sent on time. Only a gap of more than kMaxJoin beats is held, and a
  // deadline already past when the beat is announced (a slow tempo slowing
  // further) is never a start: the move would begin before it was made.
  constexpr double kMaxJoin = 0.25;
  const bool join = d.moves > 0 && beat.time_s <= d.deadline_s + kMaxJoin * period && d.deadline_s >= beat.known_at_s;
  const Seconds start_s = join ? d.deadline_s : std::max(beat.time_s, d.deadline_s);
  const Seconds duration_s = beat.time_s + d.cfg.learning.beats_per_move * period - start_s;
  const int band = d.usable_band(d.cfg.bands.band_of(beat.bpm), listeners, beat.known_at_s);
  if (band < 0) return std::nullopt;
  learn::QTable& q = *d.tables[std::size_t(band)];

  // Between the previous deadline and this start the arms hold where they
  // are, commanded as a move to where they are: every command is then
  // checked from the exact position the arms have at its stamp.
  std::vector<robot::JointSample> hold_trace;
  if (d.moves > 0 && start_s > d.deadline_s + 1e-9) {
    const robot::JointVector here = d.backend.observe();
    try {
      learn::MoveRecord hold = learn::play_move(d.backend, here, here, d.deadline_s, start_s - d.deadline_s, d.gate(), d.memo);
      if (hold.refused()) throw Error("the arms rest in contact", hold.refused_by->first + " / " + hold.refused_by->second);
      hold_trace = std::move(hold.result.trace);
      d.deadline_s = start_s;
    } catch (const Error& e) {
      for (LiveListener* l : listeners) l->on_warning(beat.known_at_s, std::string("live dance: cannot hold: ") + e.what());
      return std::nullopt;
    }
  }

  const int s = d.state;
  std::iota(d.order.begin(), d.order.end(), 0);
  std::stable_sort(d.order.begin(), d.order.end(), [&](int a, int b) { return q.value(s, a) > q.value(s, b); });
  const robot::JointVector from = d.backend.observe();
  // Moves that fit in the time the backend gives the arms come first: the
  // table may still prefer a move it never tried (Q starts at +10), and on a
  // real robot a move that cannot arrive leaves the arms moving when the next
  // one is planned. One that cannot arrive is tried only when none can.
  const Seconds usable_s = duration_s - d.cfg.move_margin_s;
  std::stable_partition(d.order.begin(), d.order.end(), [&](int a) {
    return usable_s > 0.0 && robot::fits_in(d.backend.model(), from, d.poses.poses[std::size_t(a)].q, usable_s, d.gate());
  });
  for (int a : d.order) {
    if (a == s) continue;
    // The same gate the tables were learned behind: the user's margins. Only
    // a colliding path is a refusal (the next best pose); any other fault of
    // the gate or the backend stops the dance.
    learn::MoveRecord rec =
        learn::play_move(d.backend, from, d.poses.poses[std::size_t(a)].q, start_s, duration_s, d.gate(), d.memo);
    if (rec.refused()) continue;
    const robot::MoveCommand& cmd = *rec.command;
    robot::MoveResult& res = rec.result;
    LiveMove m;
    m.index = d.moves++;
    m.beat_s = beat.time_s;
    m.start_s = start_s;
    m.duration_s = duration_s;
    m.bpm = beat.bpm;
    m.band = band;
    m.from = s;
    m.to = a;
    m.from_pose = d.poses.poses[std::size_t(s)].name;
    m.to_pose = d.poses.poses[std::size_t(a)].name;
    m.reached = res.reached;
    m.reward = rec.reward;
    m.scheduled_at_s = beat.known_at_s;
    m.target = cmd.target;
    m.trace = std::move(hold_trace);  // the hold before it, then the move
    m.trace.insert(m.trace.end(), res.trace.begin(), res.trace.end());
    m.fault = res.fault;
    const int next = d.poses.nearest(res.q_end);
    if (d.cfg.learn_online) learn::q_update(q, s, a, m.reward, next, d.cfg.learning.alpha, d.cfg.learning.gamma);
    d.state = next;
    d.deadline_s = start_s + duration_s;
    for (LiveListener* l : listeners) l->on_move(m);
    return m;
  }
  for (LiveListener* l : listeners)
    l->on_warning(beat.known_at_s, "live dance: no pose can be reached safely from " +
                                       d.poses.poses[std::size_t(s)].name + "; holding");
  return std::nullopt;
}

const robot::PoseSet& LiveDancer::poses() const { return impl_->poses; }
const LiveDanceConfig& LiveDancer::config() const { return impl_->cfg; }
int LiveDancer::moves() const { return impl_->moves; }
int LiveDancer::bands_learned() const { return impl_->learned; }
const learn::QTable& LiveDancer::table(int band) { return impl_->table(band, {}, 0.0); }
Seconds LiveDancer::next_deadline_s() const { return impl_->deadline_s; }

}  // namespace robodance::dance
