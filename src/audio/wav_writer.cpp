#include <fcntl.h>
#include <sndfile.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"

namespace robodance::audio {
namespace {
namespace fs = std::filesystem;

// Closes the descriptor however write_wav ends.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};
}  // namespace

void write_wav(const std::string& path, std::span<const float> interleaved, int sample_rate, int channels,
               bool pcm16) {
  // Any positive rate: tests write deliberately odd files (a 4 Hz header).
  if (sample_rate < 1) throw Error(path, "cannot write a sample rate of " + std::to_string(sample_rate) + " Hz");
  if (channels < 1) throw Error(path, "cannot write " + std::to_string(channels) + " channels");
  if (interleaved.size() % static_cast<std::size_t>(channels) != 0)
    throw Error(path, std::to_string(interleaved.size()) + " samples are not a whole number of " +
                          std::to_string(channels) + "-channel frames");
  if (pcm16) {
    for (std::size_t i = 0; i < interleaved.size(); ++i)
      if (!std::isfinite(interleaved[i]))
        throw Error(path, "NaN or infinite sample " + std::to_string(i) + " cannot be stored as 16-bit PCM");
  }
  // A temp file renamed over a regular target; a device or pipe is written in place.
  util::AtomicFile file(path);
  Fd tmp{::open(file.temp_path().c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC)};
  if (tmp.fd < 0) throw Error(path, std::string("cannot open for writing (") + std::strerror(errno) + ")");
  SF_INFO info{};
  info.samplerate = sample_rate;
  info.channels = channels;
  info.format = SF_FORMAT_WAV | (pcm16 ? SF_FORMAT_PCM_16 : SF_FORMAT_FLOAT);
  SNDFILE* sf = sf_open_fd(tmp.fd, SFM_WRITE, &info, SF_FALSE);
  if (!sf) throw Error(path, std::string("cannot write WAV (") + sf_strerror(nullptr) + ")");
  // Out-of-range floats would wrap around in the integer conversion.
  if (pcm16) sf_command(sf, SFC_SET_CLIPPING, nullptr, SF_TRUE);
  const sf_count_t frames = static_cast<sf_count_t>(interleaved.size() / static_cast<std::size_t>(channels));
  const sf_count_t written = frames > 0 ? sf_writef_float(sf, interleaved.data(), frames) : 0;
  const std::string write_err = written != frames ? sf_strerror(sf) : "";
  const int close_err = sf_close(sf);
  if (written != frames) throw Error(path, "write failed (" + write_err + ")");
  if (close_err != 0) throw Error(path, std::string("write failed (") + sf_error_number(close_err) + ")");
  // On disk before the rename, so a crash leaves the old file or the new one.
  if (!file.direct() && ::fsync(tmp.fd) != 0) throw Error(path, std::string("write failed (") + std::strerror(errno) + ")");
  file.commit();
}

}  // namespace robodance::audio
