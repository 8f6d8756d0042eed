#include "ffmpeg_pipe.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "robodance/error.hpp"

extern char** environ;

namespace robodance::render {
namespace {

const char* const kWhat = "video";

std::filesystem::path make_log_path() {
  std::string pattern = (std::filesystem::temp_directory_path() / "robodance-ffmpeg-XXXXXX").string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = mkstemp(buf.data());
  if (fd < 0) throw Error(kWhat, "cannot create a temp file for ffmpeg's messages");
  ::close(fd);
  return buf.data();
}

}  // namespace

FfmpegPipe::FfmpegPipe(const std::string& program, const std::vector<std::string>& args) : log_(make_log_path()) {
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    std::filesystem::remove(log_);
    throw Error(kWhat, std::string("cannot make a pipe to ffmpeg: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, sv[1], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, log_.c_str(), O_WRONLY | O_TRUNC, 0600);
  std::vector<std::string> all{program};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  // A process group of its own: the terminal's Ctrl-C reaches robodance,
  // which stops the render and this child in order (no half-written mp4).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const int rc = posix_spawnp(&pid_, program.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  ::close(sv[1]);
  if (rc != 0) {
    ::close(sv[0]);
    std::filesystem::remove(log_);
    pid_ = -1;
    if (rc == ENOENT) throw Error(kWhat, program + " not found (install ffmpeg: apt install ffmpeg)");
    throw Error(kWhat, "cannot start " + program + ": " + std::strerror(rc));
  }
  fd_ = sv[0];
}

FfmpegPipe::~FfmpegPipe() {
  if (fd_ >= 0) ::close(fd_);
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  std::error_code ec;
  std::filesystem::remove(log_, ec);
}

std::string FfmpegPipe::last_message() const {
  std::ifstream in(log_);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  while (!last.empty() && (last.back() == '\r' || last.back() == ' ')) last.pop_back();
  return last.empty() ? "no message" : last;
}

void FfmpegPipe::fail(const std::string& why) {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  int status = 0;
  if (pid_ > 0) {
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  throw Error(kWhat, "ffmpeg failed (" + why + "): " + last_message());
}

void FfmpegPipe::write(const unsigned char* data, std::size_t n) {
  while (n > 0) {
    const ssize_t k = ::send(fd_, data, n, MSG_NOSIGNAL);
    if (k < 0) {
      if (errno == EINTR) continue;
      fail("it stopped reading frames");
    }
    data += k;
    n -= std::size_t(k);
  }
}

void FfmpegPipe::finish() {
  ::close(fd_);
  fd_ = -1;
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ostringstream why;
    if (WIFEXITED(status))
      why << "exit status " << WEXITSTATUS(status);
    else
      why << "killed by signal " << WTERMSIG(status);
    throw Error(kWhat, "ffmpeg failed (" + why.str() + "): " + last_message());
  }
}

}  // namespace robodance::render
