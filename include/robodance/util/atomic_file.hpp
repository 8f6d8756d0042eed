/// \file atomic_file.hpp
/// Writing a file so that a crash, a full disk or an error never leaves the
/// user's existing file half-written: write a temp file beside it, then rename.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace robodance::util {

/// A temp file in the target's directory that becomes `target` on commit().
/// Destroyed without commit() (an exception on the way), it removes itself.
///
/// Only a regular file (or a new path) is replaced by a rename. A target
/// that is a device, a named pipe or a socket (`/dev/null`, a FIFO another
/// program reads, a terminal), `/dev/stdout` and the other `/dev/fd` and
/// `/proc/self/fd` names, and `-` (standard output) are written directly:
/// renaming over them would destroy them (as root, `/dev/null` itself). A
/// symbolic link is followed: its final target is replaced, the link stays.
/// A regular file replaced keeps its owner, group and permission bits; one
/// this process may not write (read-only to it) is refused, not replaced.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);  ///< throws Error("TARGET: cannot write here (...)")
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Where to write (e.g. hand it to a library that takes a file name): the
  /// target itself when it is written directly.
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  /// True when the target is written in place (not a regular file).
  bool direct() const { return direct_; }
  /// Renames the temp file over the target (nothing for a direct target).
  /// Throws Error on failure.
  void commit();

 private:
  std::filesystem::path target_;   // as the user named it
  std::filesystem::path replace_;  // the regular file the rename replaces (a link's final target)
  std::filesystem::path temp_;
  bool direct_ = false;
  bool committed_ = false;
};

/// Throws the Error AtomicFile(target) would (a missing or read-only
/// folder, a directory), leaving nothing behind: a long job checks its
/// outputs before it starts, not after an hour of work.
void check_writable(const std::filesystem::path& target);

/// Throws Error("OUTPUT: is also an input (INPUT)") when an output names the
/// file an input does, through another name or a link (writing it would
/// destroy what is being read), and Error("OUTPUT: named for two outputs")
/// when two outputs do (one would be lost). Devices, pipes and standard
/// output are written in place, not replaced, so they may repeat. Empty
/// names are skipped.
void check_distinct(const std::vector<std::filesystem::path>& inputs,
                    const std::vector<std::filesystem::path>& outputs);

/// Writes `content` to `path` atomically.
void write_text_atomic(const std::filesystem::path& path, std::string_view content);

}  // namespace robodance::util
