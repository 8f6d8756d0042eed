// A file played into a PushSource at real speed by its own thread: the same
// path as a capture device (a block is handed over once its last sample has
// "played"), so the live session can be run and measured without hardware.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::audio {
namespace {

LiveFormat file_format(const Info& info) {
  return {info.path, "file", info.sample_rate, info.channels, info.encoding};
}

class FilePlayer final : public PushSource {
 public:
  FilePlayer(Decoder decoder, double speed, const LiveConfig& cfg)
      : PushSource(file_format(decoder.info()), cfg), decoder_(std::move(decoder)), speed_(speed) {
    buffer_.resize(cfg_.block_frames * std::size_t(format_.channels));
    thread_ = std::thread([this] { play(); });
  }
  ~FilePlayer() override {
    {
      const std::lock_guard<std::mutex> lock(wake_mutex_);
      stop_.store(true);
    }
    wake_.notify_all();
    cancel();
    thread_.join();
  }

 private:
  void play() {
    try {
      using clock = std::chrono::steady_clock;
      const auto start = clock::now();
      const double frames_per_s = double(format_.sample_rate) * speed_;
      std::int64_t played = 0;
      while (!stop_.load(std::memory_order_relaxed)) {
        const std::size_t n = decoder_.read(std::span<float>(buffer_));
        if (n == 0) break;
        played += std::int64_t(n);
        const std::span<const float> block(buffer_.data(), n * std::size_t(format_.channels));
        if (speed_ > 0.0) {
          // Woken by the destructor: at a slow --speed a block may be minutes
          // away, and the session must end as soon as it gives up.
          std::unique_lock<std::mutex> lock(wake_mutex_);
          if (wake_.wait_until(lock,
                               start + std::chrono::duration_cast<clock::duration>(
                                           std::chrono::duration<double>(double(played) / frames_per_s)),
                               [this] { return stop_.load(); }))
            break;
          lock.unlock();
          push(block);  // as a device: never waits, drops when the consumer is behind
        } else if (!push_wait(block)) {
          break;
        }
      }
      close();
    } catch (const std::exception& e) {
      // Decoder messages already start with the path.
      std::string what = e.what();
      const std::string prefix = format_.name + ": ";
      if (what.rfind(prefix, 0) == 0) what.erase(0, prefix.size());
      fail(what);
    }
  }

  Decoder decoder_;
  double speed_;
  std::vector<float> buffer_;
  std::atomic<bool> stop_{false};
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  std::thread thread_;
};

}  // namespace

std::unique_ptr<LiveSource> open_file_at_speed(const std::string& path, double speed, const LiveConfig& cfg) {
  if (!(speed >= 0.0) || speed > 1000.0)
    util::field_error(path, "playback speed", "0 (as fast as possible) or in (0, 1000]", speed);
  // A FIFO is played as it arrives, not spooled whole first.
  return std::make_unique<FilePlayer>(Decoder(path, PipeReading::stream), speed, cfg);
}

}  // namespace robodance::audio
