// A pipe read once into an anonymous temporary file. libsndfile reads FLAC
// and Ogg only from a file it can seek (on a pipe: "flac decoder lost sync",
// libsndfile issue 280), the decoder's resync reopens a damaged file by its
// path, and FFmpeg's MP4 demuxer seeks to the index: a spooled pipe is a
// regular file to all of them, so music on a pipe reads as the same music in
// a file.
#pragma once
#include <cstdint>
#include <functional>
#include <string>

namespace robodance::audio::detail {

/// What a pipe may hold: 4 GiB is a WAV's own limit (6.7 h of CD audio).
inline constexpr std::uint64_t kMaxSpoolBytes = std::uint64_t(4) << 30;
/// How much is read before the start is judged: every container puts what
/// names it in its first bytes.
inline constexpr std::uint64_t kSpoolHeadBytes = std::uint64_t(1) << 20;

/// Whether `path` must be spooled to be decoded: standard input ("-"), a
/// FIFO, or a path leading to one (/dev/stdin on a pipe, <(...)).
bool needs_spool(const std::string& path);

class Spool {
 public:
  /// Reads `path` ("-": standard input, fd 0, left open) to its end into a
  /// temporary file in $TMPDIR (else /tmp), unlinked from the start so that
  /// nothing is left behind whatever happens. After the first
  /// kSpoolHeadBytes (or the whole input, if shorter) `check_head` is called
  /// with path() of what has been read so far; it throws to stop reading an
  /// input that is not audio (a garbage pipe is not read to the cap).
  /// Throws Error(name, problem): "cannot open (...)", "more than 4 GiB on a
  /// pipe: save it to a file", "empty (nothing on the pipe)", and the
  /// temporary file's own failures naming its folder.
  Spool(const std::string& path, const std::string& name, const std::function<void(const std::string&)>& check_head,
        std::uint64_t max_bytes = kMaxSpoolBytes);
  ~Spool();
  Spool(const Spool&) = delete;
  Spool& operator=(const Spool&) = delete;

  /// /proc/self/fd/N: opened anew, it reads the spool from its start.
  const std::string& path() const { return path_; }
  std::uint64_t bytes() const { return bytes_; }

 private:
  int fd_ = -1;
  std::string path_;
  std::uint64_t bytes_ = 0;
};

}  // namespace robodance::audio::detail
