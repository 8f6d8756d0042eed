#include "spool.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "robodance/error.hpp"
#include "robodance/util/interrupt.hpp"

namespace robodance::audio::detail {

bool needs_spool(const std::string& path) {
  if (path == "-") return true;
  struct stat sb {};
  return ::stat(path.c_str(), &sb) == 0 && S_ISFIFO(sb.st_mode);
}

namespace {

std::string temp_dir() {
  const char* t = std::getenv("TMPDIR");
  return t && *t ? t : "/tmp";
}

std::string why() { return std::strerror(errno); }

std::string size_text(std::uint64_t bytes) {
  return bytes >= (std::uint64_t(1) << 30) ? std::to_string(bytes >> 30) + " GiB" : std::to_string(bytes >> 20) + " MiB";
}

// An unlinked file from its first moment: a crash leaves nothing behind.
int anonymous_file(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd >= 0 || (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL)) return fd;
  // a file system without O_TMPFILE: a named file, unlinked at once
  std::string name = dir + "/robodance-pipe-XXXXXX";
  const int named = ::mkostemp(name.data(), O_CLOEXEC);
  if (named >= 0) ::unlink(name.c_str());
  return named;
}

}  // namespace

Spool::Spool(const std::string& path, const std::string& name,
             const std::function<void(const std::string&)>& check_head, std::uint64_t max_bytes) {
  const bool stdin_ = path == "-";
  const int in = stdin_ ? STDIN_FILENO : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) throw Error(name, "cannot open (" + why() + ")");
  const std::string dir = temp_dir();
  fd_ = anonymous_file(dir);
  if (fd_ < 0) {
    const std::string reason = why();
    if (!stdin_) ::close(in);
    throw Error(name, "cannot keep the pipe's audio in a temporary file in " + dir + " (" + reason + ")");
  }
  path_ = "/proc/self/fd/" + std::to_string(fd_);
  try {
    std::vector<char> buf(std::size_t(1) << 16);
    bool judged = false;
    for (;;) {
      const ssize_t n = ::read(in, buf.data(), buf.size());
      if (n < 0 && errno == EINTR) {
        if (util::interrupted()) throw Error(name, "interrupted while reading the pipe");
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {  // a non-blocking standard input
        pollfd p{in, POLLIN, 0};
        ::poll(&p, 1, -1);
        continue;
      }
      if (n < 0) throw Error(name, "read error (" + why() + ")");
      if (n == 0) break;
      if (bytes_ + std::uint64_t(n) > max_bytes)
        throw Error(name, "more than " + size_text(max_bytes) + " on a pipe: save it to a file and give the file");
      for (ssize_t done = 0; done < n;) {
        const ssize_t w = ::write(fd_, buf.data() + done, std::size_t(n - done));
        if (w < 0 && errno == EINTR) continue;
        if (w < 0) throw Error(name, "cannot keep the pipe's audio in " + dir + " (" + why() + ")");
        done += w;
      }
      bytes_ += std::uint64_t(n);
      if (!judged && bytes_ >= kSpoolHeadBytes) {
        judged = true;
        check_head(path_);
      }
    }
    if (bytes_ == 0) throw Error(name, "empty (nothing came through the pipe)");
    if (!judged) check_head(path_);
  } catch (...) {
    if (!stdin_) ::close(in);
    ::close(fd_);
    throw;
  }
  if (!stdin_) ::close(in);
}

Spool::~Spool() { ::close(fd_); }

}  // namespace robodance::audio::detail
