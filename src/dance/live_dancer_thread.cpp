#include "live_dancer_thread.hpp"

namespace robodance::dance {

LiveDancerThread::LiveDancerThread(LiveDancer &dancer) : dancer_(dancer), thread_([this] { run(); }) {}

LiveDancerThread::~LiveDancerThread() { stop(); }

void LiveDancerThread::post(const LiveBeat &beat) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ || faulted_) return;
    inbox_.emplace_back(beat);
  }
  wake_.notify_one();
}

void LiveDancerThread::post(const LiveTempo &tempo) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ || faulted_) return;
    inbox_.emplace_back(tempo);
  }
  wake_.notify_one();
}

void LiveDancerThread::push_event(Event e) {
  std::lock_guard<std::mutex> lock(mutex_);
  events_.push_back(std::move(e));
}

void LiveDancerThread::run() {
  const std::vector<LiveListener *> to{&outbox_};
  for (;;) {
    Message m;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !inbox_.empty(); });
      if (inbox_.empty()) return;  // stopping, nothing left
      m = std::move(inbox_.front());
      inbox_.pop_front();
    }
    try {
      if (const auto *beat = std::get_if<LiveBeat>(&m))
        dancer_.on_beat(*beat, to);
      else
        dancer_.on_tempo(std::get<LiveTempo>(m), to);
    } catch (...) {
      // A faulted backend takes no further moves: the dance ends here.
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      faulted_ = true;
      inbox_.clear();
      return;
    }
  }
}

void LiveDancerThread::drain(const std::vector<LiveListener *> &listeners) {
  std::vector<Event> events;
  std::exception_ptr error;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (events_.empty() && !error_) return;
    events.swap(events_);
    std::swap(error, error_);  // rethrown once; faulted_ keeps the inbox shut
  }
  for (const Event &e : events) {
    if (const auto *m = std::get_if<LiveMove>(&e))
      for (LiveListener *l : listeners) l->on_move(*m);
    else if (const auto *learned = std::get_if<LiveLearned>(&e))
      for (LiveListener *l : listeners) l->on_learned(*learned);
    else
      for (LiveListener *l : listeners) l->on_warning(std::get<Warning>(e).at_s, std::get<Warning>(e).message);
  }
  if (error) std::rethrow_exception(error);
}

void LiveDancerThread::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    inbox_.clear();
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void LiveDancerThread::finish(const std::vector<LiveListener *> &listeners) {
  stop();
  // The thread has ended: the dancer is this thread's again. The learning
  // is waited for even after a fault, so that its events reach the log too.
  std::exception_ptr error;
  try {
    drain(listeners);
  } catch (...) {
    error = std::current_exception();
  }
  dancer_.wait_for_learning(listeners);
  if (error) std::rethrow_exception(error);
}

}  // namespace robodance::dance
