// The live dancer on a thread of its own, for a backend whose moves take real
// time (a real robot: execute() returns at the move's end). Run on the
// session's thread, such a move would stall the audio path for 4 beats: no
// beat reported, the capture buffer filling, the next beat planned late.
// Here the session posts beats and tempo changes and goes on; the dancer's
// events (moves, learned tables, warnings) wait in an outbox until the
// session's thread hands them to the listeners, so listeners stay
// single-threaded.
#pragma once
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <variant>
#include <vector>

#include "robodance/dance/live.hpp"

namespace robodance::dance {

class LiveDancerThread {
 public:
  explicit LiveDancerThread(LiveDancer &dancer);
  /// Stops as finish() does, without handing on the events.
  ~LiveDancerThread();
  LiveDancerThread(const LiveDancerThread &) = delete;
  LiveDancerThread &operator=(const LiveDancerThread &) = delete;

  void post(const LiveBeat &beat);
  void post(const LiveTempo &tempo);
  /// Hands the events so far to `listeners` on the calling thread. Rethrows,
  /// once, what the dancer threw (a backend fault); the thread has then
  /// stopped.
  void drain(const std::vector<LiveListener *> &listeners);
  /// The end of the stream: beats not started yet are dropped (the music is
  /// over or broke; the robot holds where its last move ends), the move in
  /// flight is waited for, then the learning in the background; every event
  /// goes to `listeners`. Rethrows like drain().
  void finish(const std::vector<LiveListener *> &listeners);

 private:
  struct Warning {
    Seconds at_s;
    std::string message;
  };
  using Event = std::variant<LiveMove, LiveLearned, Warning>;
  using Message = std::variant<LiveBeat, LiveTempo>;

  // Collects what the dancer reports, on the dancer's thread.
  class Outbox final : public LiveListener {
   public:
    explicit Outbox(LiveDancerThread &t) : t_(t) {}
    void on_move(const LiveMove &m) override { t_.push_event(m); }
    void on_learned(const LiveLearned &l) override { t_.push_event(l); }
    void on_warning(Seconds at_s, const std::string &message) override { t_.push_event(Warning{at_s, message}); }

   private:
    LiveDancerThread &t_;
  };

  void run();
  void push_event(Event e);
  void stop();

  LiveDancer &dancer_;
  Outbox outbox_{*this};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Message> inbox_;
  std::vector<Event> events_;
  std::exception_ptr error_;  ///< what the dancer threw, until drained
  bool faulted_ = false;
  bool stopping_ = false;
  std::thread thread_;  // last: started once the rest exists
};

}  // namespace robodance::dance
