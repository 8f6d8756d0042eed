#include "quiet_stderr.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>

namespace robodance::audio::detail {
namespace {
std::mutex& stderr_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

QuietStderr::QuietStderr(int into) : lock_(stderr_mutex()) {
  std::fflush(stderr);
  saved_ = ::dup(2);
  const int sink = into >= 0 ? into : ::open("/dev/null", O_WRONLY);
  if (saved_ >= 0 && sink >= 0) ::dup2(sink, 2);
  if (sink >= 0 && sink != into) ::close(sink);
}

QuietStderr::~QuietStderr() {
  if (saved_ < 0) return;
  std::fflush(stderr);
  ::dup2(saved_, 2);
  ::close(saved_);
}

}  // namespace robodance::audio::detail
