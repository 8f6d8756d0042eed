/// \file sndfile_fixture.hpp
/// Shared by the audio tests: signals with known answers, files in every
/// format written with libsndfile itself (independent of robodance's own
/// writer) or converted by the ffmpeg command, a FIFO fed from a thread, and
/// the measurements the tests compare (frequency, amplitude).
#pragma once
#include <fcntl.h>
#include <sndfile.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "support/test_support.hpp"

namespace robodance::test {

/// amp * sin(2 pi f t), t = n / rate, n in [0, seconds * rate).
inline std::vector<float> sine(double freq_hz, double amp, double seconds, int rate) {
  std::vector<float> x(static_cast<std::size_t>(std::lround(seconds * rate)));
  for (std::size_t n = 0; n < x.size(); ++n)
    x[n] = static_cast<float>(amp * std::sin(2.0 * std::numbers::pi * freq_hz * double(n) / rate));
  return x;
}

/// Interleaves per-channel signals of equal length.
inline std::vector<float> interleave(const std::vector<std::vector<float>>& ch) {
  std::vector<float> out(ch.size() * ch.at(0).size());
  for (std::size_t c = 0; c < ch.size(); ++c)
    for (std::size_t n = 0; n < ch[c].size(); ++n) out[n * ch.size() + c] = ch[c][n];
  return out;
}

/// Whether this libsndfile can write `format` (e.g. MP3 needs LAME).
inline bool sf_can_write(int format, int rate, int channels) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = channels;
  info.format = format;
  return sf_format_check(&info) == SF_TRUE;
}

/// Writes interleaved samples with libsndfile in any format it can write.
inline void sf_write_file(const std::string& path, std::span<const float> interleaved, int rate, int channels,
                          int format) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = channels;
  info.format = format;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!f) throw std::runtime_error(path + ": sf_open for writing failed: " + sf_strerror(nullptr));
  const sf_count_t frames = static_cast<sf_count_t>(interleaved.size() / static_cast<std::size_t>(channels));
  const sf_count_t done = sf_writef_float(f, interleaved.data(), frames);
  sf_close(f);
  if (done != frames) throw std::runtime_error(path + ": short write");
}

/// Mono samples as libsndfile (LAME) writes an MP3, with its Xing/Info and
/// LAME tags (the exact length); `bitrate_mode` SF_BITRATE_MODE_*.
inline std::string write_mp3(const std::string& path, std::span<const float> mono, int rate, int bitrate_mode) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = 1;
  info.format = SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!f) throw std::runtime_error(path + ": " + sf_strerror(nullptr));
  sf_command(f, SFC_SET_BITRATE_MODE, &bitrate_mode, sizeof bitrate_mode);
  sf_writef_float(f, mono.data(), sf_count_t(mono.size()));
  sf_close(f);
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Every frame robodance's Decoder reads from `path`, interleaved; its Info
/// into *info when given.
inline std::vector<float> decode_all(const std::string& path, audio::Info* info = nullptr) {
  audio::Decoder dec(path);
  if (info) *info = dec.info();
  std::vector<float> all, block;
  while (dec.read(block, 4096) > 0) all.insert(all.end(), block.begin(), block.end());
  return all;
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline bool have_ffmpeg() {
  static const bool have = run_command("command -v ffmpeg").status == 0;
  return have;
}

/// Runs `ffmpeg ARGS`; "" when it succeeds, else its status and stderr.
inline std::string ffmpeg(const std::string& args) {
  const auto r = run_command("ffmpeg -loglevel error -nostdin -y " + args);
  return r.status == 0 ? "" : "ffmpeg " + args + " failed (" + std::to_string(r.status) + "): " + r.err;
}

/// ffmpeg -i IN OPTIONS OUT (codec options); "" when it succeeds.
inline std::string ffmpeg_convert(const std::string& in, const std::string& options, const std::string& out) {
  return ffmpeg("-i '" + in + "' " + options + " '" + out + "'");
}

/// Writes `bytes` into a FIFO from a thread of its own (the reader opens the
/// other end), counting what the reader took before it stopped.
class FifoWriter {
 public:
  FifoWriter(const std::string& fifo, std::string bytes) : bytes_(std::move(bytes)) {
    std::signal(SIGPIPE, SIG_IGN);  // a reader that stops early: EPIPE, not the test's end
    thread_ = std::thread([this, fifo] {
      // Non-blocking until a reader comes (ENXIO before), for at most 60 s:
      // code that never opens the pipe fails the test, it does not hang it.
      int fd = -1;
      for (int tries = 0; fd < 0 && tries < 6000; ++tries) {
        fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (fd < 0) return;
      ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
      while (written_ < bytes_.size()) {
        const ssize_t n = ::write(fd, bytes_.data() + written_, std::min<std::size_t>(bytes_.size() - written_, 65536));
        if (n <= 0) break;
        written_ += std::size_t(n);
      }
      ::close(fd);
    });
  }
  ~FifoWriter() { join(); }
  FifoWriter(const FifoWriter&) = delete;
  FifoWriter& operator=(const FifoWriter&) = delete;
  /// Waits for the writer; the bytes the reader took.
  std::size_t join() {
    if (thread_.joinable()) thread_.join();
    return written_;
  }

 private:
  std::string bytes_;
  std::atomic<std::size_t> written_{0};
  std::thread thread_;
};

inline std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(rng() & 0xFF);
  return s;
}

/// Frequency from the zero crossings of x[begin, end): upward crossings are
/// located by linear interpolation, f = (crossings - 1) / (last - first).
/// Precise to ~1e-4 relative for a clean sine over many periods.
inline double crossing_frequency_hz(std::span<const float> x, int rate, std::size_t begin, std::size_t end) {
  double first = -1.0, last = -1.0;
  int count = 0;
  for (std::size_t n = begin + 1; n < end && n < x.size(); ++n) {
    if (x[n - 1] < 0.0f && x[n] >= 0.0f) {
      const double t = double(n - 1) + double(-x[n - 1]) / double(x[n] - x[n - 1]);
      if (first < 0) first = t;
      last = t;
      ++count;
    }
  }
  if (count < 2) return 0.0;
  return (count - 1) / ((last - first) / rate);
}

/// sqrt(2) * RMS of x[begin, end): the amplitude of a sine.
inline double sine_amplitude(std::span<const float> x, std::size_t begin, std::size_t end) {
  double sum = 0.0;
  std::size_t n = begin;
  for (; n < end && n < x.size(); ++n) sum += double(x[n]) * x[n];
  return n > begin ? std::sqrt(2.0 * sum / double(n - begin)) : 0.0;
}

inline double max_abs(std::span<const float> x) {
  double m = 0.0;
  for (float v : x) m = std::max(m, double(std::abs(v)));
  return m;
}

}  // namespace robodance::test

#define REQUIRE_FFMPEG() \
  if (!::robodance::test::have_ffmpeg()) GTEST_SKIP() << "the ffmpeg command is absent (Debian: apt install ffmpeg)"
