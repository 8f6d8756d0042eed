#include "robodance/util/read_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include "robodance/error.hpp"

namespace robodance::util {
namespace {

std::string size_text(std::size_t bytes) {
  constexpr std::size_t kMiB = std::size_t(1) << 20, kKiB = std::size_t(1) << 10;
  if (bytes >= kMiB && bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  if (bytes >= kKiB && bytes % kKiB == 0) return std::to_string(bytes / kKiB) + " KiB";
  return std::to_string(bytes) + " bytes";
}

struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string read_file(const std::string& path, std::string_view what, std::size_t max_bytes) {
  const std::string kind(what);
  // A folder opens for reading on Linux and then fails with EISDIR: say so first.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) throw Error(path, "is a directory, not a " + kind);
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) {
    const int why = errno;  // before any allocation may change it
    throw Error(path, "cannot open the " + kind + " (" + std::strerror(why) + ")");
  }
  const auto too_big = [&] { return Error(path, "more than " + size_text(max_bytes) + ": not a " + kind); };
  std::string out;
  if (::fstat(f.fd, &st) == 0 && S_ISREG(st.st_mode)) {
    if (std::uintmax_t(st.st_size) > max_bytes) throw too_big();
    out.reserve(std::size_t(st.st_size));
  }
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int why = errno;
      throw Error(path, std::string("read error (") + std::strerror(why) + ")");
    }
    if (n == 0) break;
    if (out.size() + std::size_t(n) > max_bytes) throw too_big();  // a device or pipe that never ends
    out.append(buf, std::size_t(n));
  }
  return out;
}

}  // namespace robodance::util
