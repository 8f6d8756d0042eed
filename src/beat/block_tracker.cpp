#include "robodance/beat/block_tracker.hpp"

#include <algorithm>
#include <atomic>
#include <deque>
#include <exception>
#include <semaphore>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/hop_cutter.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {

void BlockTracker::push_spectrum(std::span<const std::complex<float>>) {
  throw std::logic_error("block tracker: push_spectrum() on a tracker without spectrum()");
}

namespace {

// The stream cut into hops and each hop's STFT frame handed to on_frame;
// returns the last samples, short of a hop.
template <class OnFrame>
std::vector<float> frames_of(audio::MonoStream& stream, const StftConfig& cfg, OnFrame&& on_frame) {
  Stft stft(cfg);
  audio::HopCutter cut(std::size_t(cfg.hop));
  for (auto block = stream.next(); !block.empty(); block = stream.next())
    cut.push(block, [&](std::span<const float> hop) { on_frame(stft.push(hop)); });
  return {cut.pending().begin(), cut.pending().end()};
}

std::vector<Beats> finish_all(std::span<BlockTracker* const> trackers, std::span<const float> tail) {
  std::vector<Beats> out;
  out.reserve(trackers.size());
  for (BlockTracker* t : trackers) {
    t->push(tail);  // short of a hop: counted, not framed
    out.push_back(t->finish());
  }
  return out;
}

// Each tracker in a thread of its own, fed the decoder's frames a batch at
// a time: while they take one batch the decoder fills the other. A
// tracker's own work is done in the same order as alone, so its beats are
// the same bit for bit. Returns false (having started nothing that still
// runs) when the threads cannot be made.
class Workers {
 public:
  Workers(std::span<BlockTracker* const> trackers, std::size_t bins) : trackers_(trackers), bins_(bins) {
    for (auto& b : batch_) b.frames.resize(kBatch * bins);
    errors_.resize(trackers.size());
    out_.resize(trackers.size());
    for (std::size_t i = 0; i < trackers.size(); ++i) go_.emplace_back(0);
  }
  ~Workers() { stop(true); }

  bool start() {
    try {
      for (std::size_t i = 0; i < trackers_.size(); ++i) threads_.emplace_back([this, i] { run(i); });
    } catch (const std::system_error&) {
      stop(true);
      return false;
    }
    return true;
  }

  void add(std::span<const std::complex<float>> frame) {
    if (failed_.load(std::memory_order_relaxed)) fail();  // no point decoding on
    Batch& b = batch_[filling_];
    std::copy(frame.begin(), frame.end(), b.frames.begin() + long(b.count * bins_));
    if (++b.count == kBatch) publish();
  }

  std::vector<Beats> finish(std::vector<float> tail) {
    if (failed_.load(std::memory_order_relaxed)) fail();
    if (batch_[filling_].count > 0) publish();
    wait_taken();
    tail_ = std::move(tail);
    stop(false);
    rethrow();
    return std::move(out_);
  }

 private:
  static constexpr std::size_t kBatch = 64;  ///< frames per hand-over
  struct Batch {
    std::vector<std::complex<float>> frames;
    std::size_t count = 0;
  };

  // A tracker failed: the others stop where they are, and its error is the answer.
  [[noreturn]] void fail() {
    stop(true);
    rethrow();
    throw std::logic_error("block tracker: a failure without an error");
  }
  void rethrow() const {
    for (const auto& e : errors_)
      if (e) std::rethrow_exception(e);
  }
  void wait_taken() {
    if (!published_) return;
    for (std::size_t i = 0; i < trackers_.size(); ++i) taken_.acquire();
    published_ = false;
  }
  void publish() {
    wait_taken();  // the workers are done with the other batch
    for (auto& g : go_) g.release();
    published_ = true;
    filling_ ^= 1;
    batch_[filling_].count = 0;
  }
  void stop(bool abort) {
    if (threads_.empty()) return;
    if (abort) wait_taken();
    aborted_ = abort;
    stopping_ = true;
    for (std::size_t i = 0; i < threads_.size(); ++i) go_[i].release();
    for (auto& t : threads_) t.join();
    threads_.clear();
  }
  void take(std::size_t i, const Batch& b) {
    try {
      for (std::size_t f = 0; f < b.count; ++f)
        trackers_[i]->push_spectrum(std::span(b.frames).subspan(f * bins_, bins_));
    } catch (...) {
      errors_[i] = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
    }
  }
  void run(std::size_t i) {
    for (int k = 0;; k ^= 1) {
      go_[i].acquire();
      if (stopping_) break;
      if (!errors_[i]) take(i, batch_[k]);  // after an error, only keep step with the others
      taken_.release();
    }
    if (aborted_ || errors_[i]) return;
    try {
      trackers_[i]->push(tail_);
      out_[i] = trackers_[i]->finish();
    } catch (...) {
      errors_[i] = std::current_exception();
    }
  }

  std::span<BlockTracker* const> trackers_;
  std::size_t bins_;
  Batch batch_[2];
  int filling_ = 0;
  bool published_ = false;
  // The semaphores order everything else: a worker reads a batch, tail_ and
  // the flags only after acquiring go_, the main thread refills a batch only
  // after every worker released taken_.
  std::deque<std::binary_semaphore> go_;
  std::counting_semaphore<> taken_{0};
  bool stopping_ = false, aborted_ = false;
  // Set by a worker whose tracker threw, read by the main thread between
  // frames; errors_ itself is read only after the workers are joined.
  std::atomic<bool> failed_{false};
  std::vector<float> tail_;
  std::vector<std::exception_ptr> errors_;
  std::vector<Beats> out_;
  std::vector<std::thread> threads_;
};

}  // namespace

std::vector<Beats> track_blocks(audio::MonoStream& stream, std::span<BlockTracker* const> trackers,
                                bool parallel) {
  for (const BlockTracker* t : trackers)
    if (t->sample_rate() != stream.sample_rate())
      throw Error(stream.info().path, "stream at " + std::to_string(stream.sample_rate()) + " Hz, a tracker needs " +
                                          std::to_string(t->sample_rate()) + " Hz");
  // A header's length is only believed up to an hour: a wrong one must not
  // reserve gigabytes.
  if (const Seconds d = stream.info().duration_s(); d > 0.0)
    for (BlockTracker* t : trackers) t->expect(std::min(d, 3600.0));
  const auto shared = trackers.size() > 1 ? trackers.front()->spectrum() : std::nullopt;
  const bool share = shared && std::all_of(trackers.begin(), trackers.end(),
                                           [&](const BlockTracker* t) { return t->spectrum() == shared; });
  if (!share) {
    for (auto block = stream.next(); !block.empty(); block = stream.next())
      for (BlockTracker* t : trackers) t->push(block);
    return finish_all(trackers, {});
  }
  if (parallel) {
    Workers w(trackers, std::size_t(shared->bins()));
    if (w.start()) {
      auto tail = frames_of(stream, *shared, [&](std::span<const std::complex<float>> frame) { w.add(frame); });
      return w.finish(std::move(tail));
    }
  }
  const auto tail = frames_of(stream, *shared, [&](std::span<const std::complex<float>> frame) {
    for (BlockTracker* t : trackers) t->push_spectrum(frame);
  });
  return finish_all(trackers, tail);
}

Beats track_blocks(audio::MonoStream& stream, BlockTracker& tracker) {
  BlockTracker* const one[] = {&tracker};
  return std::move(track_blocks(stream, one)[0]);
}

}  // namespace robodance::beat
