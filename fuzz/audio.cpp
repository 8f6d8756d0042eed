// The two audio inputs: a file of any format libsndfile reads, and the stream
// `robodance live` reads from stdin. Both take a file descriptor or a path,
// so the input goes into a memfd (memory, never the disk) and the parser gets
// /proc/self/fd/N or the fd itself: the code under test is the production
// path, sf_open and the pipe reader included.
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

#include "harness.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"

namespace robodance::fuzz {
namespace {

class MemFile {
 public:
  explicit MemFile(Bytes data) : fd_(::memfd_create("robodance-fuzz", MFD_CLOEXEC)) {
    // A failure here is the harness's, not the parser's: not an Error.
    if (fd_ < 0) throw std::runtime_error(std::string("memfd_create: ") + std::strerror(errno));
    for (std::size_t done = 0; done < data.size();) {
      const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
      if (n <= 0) throw std::runtime_error(std::string("memfd write: ") + std::strerror(errno));
      done += std::size_t(n);
    }
    ::lseek(fd_, 0, SEEK_SET);
  }
  ~MemFile() { ::close(fd_); }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  int fd() const { return fd_; }
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

 private:
  int fd_;
};

// Keeps the samples observable, so no read is optimised away.
volatile float g_sink = 0.0f;

}  // namespace

bool audio_decoder(Bytes data) {
  quiet_warnings();
  const MemFile file(data);
  return accepts([&] {
    audio::MonoStream in(file.path(), {.sample_rate = 44100, .block_frames = 1024});
    for (auto block = in.next(); !block.empty(); block = in.next()) g_sink = g_sink + block.front() + block.back();
  });
}

// Byte 0 chooses what `robodance live` was told: bit 0 raw PCM (else a WAV
// stream); for raw, bit 1 f32le (else s16le), bits 2-4 channels - 1, bits 5-6
// the rate (8, 22.05, 44.1, 192 kHz). The rest is the stream.
bool live_pipe(Bytes data) {
  quiet_warnings();
  const std::uint8_t mode = data.empty() ? 0 : data[0];
  const MemFile file(data.empty() ? data : data.subspan(1));
  std::optional<audio::RawFormat> raw;
  if (mode & 1) {
    constexpr int kRates[4] = {8000, 22050, 44100, 192000};
    raw = audio::RawFormat{.encoding = (mode & 2) ? audio::RawEncoding::f32le : audio::RawEncoding::s16le,
                           .sample_rate = kRates[(mode >> 5) & 3],
                           .channels = 1 + ((mode >> 2) & 7)};
  }
  return accepts([&] {
    auto in = audio::open_pipe(file.fd(), "stdin", raw, {.sample_rate = 44100, .block_frames = 512, .timeout_s = 1.0});
    for (auto block = in->next(); !block.empty(); block = in->next()) g_sink = g_sink + block.front() + block.back();
  });
}

}  // namespace robodance::fuzz
