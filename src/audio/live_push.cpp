// PushSource: a single-producer single-consumer ring of fixed slots. The
// producer (a PortAudio callback) must never wait or allocate, so it only
// copies into a free slot and publishes it; when no slot is free it drops the
// block and remembers how much it dropped, which the next slot carries so the
// consumer can put silence in its place.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <semaphore>

#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"

namespace robodance::audio {

struct PushSource::Ring {
  std::size_t slots = 0;
  std::size_t block_frames = 0;
  std::size_t channels = 0;
  std::vector<float> data;                ///< slots x block_frames x channels
  std::vector<std::size_t> frames;        ///< frames held by each slot
  std::vector<std::int64_t> lost_before;  ///< frames dropped just before each slot's
  std::atomic<std::uint64_t> write{0};    ///< slots published (producer)
  std::atomic<std::uint64_t> read{0};     ///< slots taken (consumer)
  std::counting_semaphore<> filled{0};    ///< one token per published slot, plus one at the end
  std::atomic<bool> closed{false}, failed{false}, cancelled{false};
  std::atomic<std::int64_t> overruns{0};
  std::int64_t pending_lost = 0;          ///< producer's: dropped since the last published slot
  bool end_seen = false;                  ///< consumer's
  std::mutex m;                           ///< push_wait's sleep and the failure message only
  std::condition_variable room;
  std::string error;
};

PushSource::PushSource(LiveFormat format, LiveConfig cfg) : LiveSource(std::move(format), cfg) {
  if (format_.kind.empty()) format_.kind = "push";
  ring_ = std::make_unique<Ring>();
  Ring& r = *ring_;
  r.block_frames = cfg_.block_frames;
  r.channels = std::size_t(format_.channels);
  const double slots = std::ceil(cfg_.buffer_s * format_.sample_rate / double(cfg_.block_frames));
  r.slots = std::max<std::size_t>(4, std::size_t(slots));
  r.data.resize(r.slots * r.block_frames * r.channels);
  r.frames.resize(r.slots);
  r.lost_before.resize(r.slots);
}

PushSource::~PushSource() = default;

bool PushSource::push_slot(const float* src, std::size_t n, bool wait) {
  Ring& r = *ring_;
  if (r.closed.load(std::memory_order_relaxed) || r.cancelled.load(std::memory_order_relaxed)) return false;
  const std::uint64_t w = r.write.load(std::memory_order_relaxed);
  if (w - r.read.load(std::memory_order_acquire) >= r.slots) {
    if (!wait) {
      r.pending_lost += std::int64_t(n);
      r.overruns.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    std::unique_lock lock(r.m);
    r.room.wait(lock, [&] {
      return w - r.read.load(std::memory_order_acquire) < r.slots || r.cancelled.load(std::memory_order_relaxed);
    });
    if (r.cancelled.load(std::memory_order_relaxed)) return false;
  }
  const std::size_t slot = std::size_t(w % r.slots);
  std::memcpy(r.data.data() + slot * r.block_frames * r.channels, src, n * r.channels * sizeof(float));
  r.frames[slot] = n;
  r.lost_before[slot] = r.pending_lost;
  r.pending_lost = 0;
  r.write.store(w + 1, std::memory_order_release);
  r.filled.release();
  return true;
}

bool PushSource::push(std::span<const float> interleaved) {
  const Ring& r = *ring_;
  const std::size_t total = interleaved.size() / r.channels;
  bool all = true;
  for (std::size_t f = 0; f < total; f += r.block_frames)
    all = push_slot(interleaved.data() + f * r.channels, std::min(r.block_frames, total - f), false) && all;
  return all;
}

bool PushSource::push_wait(std::span<const float> interleaved) {
  const Ring& r = *ring_;
  const std::size_t total = interleaved.size() / r.channels;
  for (std::size_t f = 0; f < total; f += r.block_frames)
    if (!push_slot(interleaved.data() + f * r.channels, std::min(r.block_frames, total - f), true)) return false;
  return true;
}

void PushSource::close() {
  if (ring_->closed.exchange(true)) return;
  ring_->filled.release();
}

void PushSource::fail(const std::string& problem) {
  {
    std::lock_guard lock(ring_->m);
    ring_->error = problem;
  }
  ring_->failed.store(true, std::memory_order_release);
  close();
}

void PushSource::cancel() {
  ring_->cancelled.store(true);
  { std::lock_guard lock(ring_->m); }
  ring_->room.notify_all();
}

std::string PushSource::stalled_reason() const {
  char msg[96];
  std::snprintf(msg, sizeof msg, "input stopped: no audio for %.1f s", cfg_.timeout_s);
  return msg;
}

std::size_t PushSource::read_source(std::span<float> interleaved, std::int64_t& lost_before) {
  Ring& r = *ring_;
  lost_before = 0;
  if (r.end_seen) return 0;
  // Waits in slices, asking producer_gone() between them: a device whose
  // stream died delivers nothing more, and saying so at once beats saying
  // "no audio" timeout_s later. Audio still in the ring is taken first.
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(cfg_.timeout_s));
  constexpr auto kGonePoll = std::chrono::milliseconds(100);
  for (;;) {
    const auto left = deadline - Clock::now();
    if (left <= Clock::duration::zero()) throw Error(format_.name, stalled_reason());
    if (r.filled.try_acquire_for(std::min<Clock::duration>(left, kGonePoll))) break;
    if (producer_gone()) {
      if (r.filled.try_acquire()) break;  // a last block published as the producer went
      throw Error(format_.name, stalled_reason());
    }
  }
  const std::uint64_t rd = r.read.load(std::memory_order_relaxed);
  if (rd == r.write.load(std::memory_order_acquire)) {  // the end token: nothing more will come
    r.end_seen = true;
    if (r.failed.load(std::memory_order_acquire)) {
      std::lock_guard lock(r.m);
      throw Error(format_.name, r.error);
    }
    return 0;
  }
  const std::size_t slot = std::size_t(rd % r.slots);
  const std::size_t n = r.frames[slot];
  std::memcpy(interleaved.data(), r.data.data() + slot * r.block_frames * r.channels, n * r.channels * sizeof(float));
  lost_before = r.lost_before[slot];
  r.read.store(rd + 1, std::memory_order_release);
  { std::lock_guard lock(r.m); }  // a push_wait() between its test and its sleep sees the slot freed
  r.room.notify_one();
  return n;
}

void PushSource::add_stats(LiveStats& s) const {
  s.overruns = ring_->overruns.load(std::memory_order_relaxed);
  s.device_overflows = device_overflows_.load(std::memory_order_relaxed);
}

}  // namespace robodance::audio
