#include "robodance/util/atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "robodance/error.hpp"

namespace robodance::util {
namespace fs = std::filesystem;

namespace {
// Read from /proc rather than with umask(2), which can only be read by
// setting it: a race with other threads creating files.
mode_t process_umask() {
  static const mode_t mask = [] {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("Umask:", 0) == 0) return mode_t(std::stoul(line.substr(6), nullptr, 8));
    return mode_t(022);
  }();
  return mask;
}
}  // namespace

namespace {
// Names whose file is whatever a descriptor of this process is: a shell's
// `> out.txt` must keep its inode (a rename would write to an unlinked file).
bool names_a_descriptor(const fs::path& p) {
  const std::string s = p.lexically_normal().string();
  return s == "/dev/stdout" || s == "/dev/stderr" || s.rfind("/dev/fd/", 0) == 0 || s.rfind("/proc/self/fd/", 0) == 0;
}

// The final target of a chain of symbolic links (the path itself when it is none).
fs::path follow_links(fs::path p) {
  for (int hops = 0; hops < 40; ++hops) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(p, ec))) return p;
    const fs::path to = fs::read_symlink(p, ec);
    if (ec) return p;
    p = to.is_absolute() ? to : p.parent_path() / to;
  }
  throw Error(p.string(), "too many levels of symbolic links");
}
}  // namespace

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  if (target_ == "-") {
    target_ = "/dev/stdout";
    temp_ = replace_ = target_;
    direct_ = true;
    return;
  }
  struct stat st {};
  const bool exists = ::stat(target_.c_str(), &st) == 0;  // follows links
  if (exists && S_ISDIR(st.st_mode)) throw Error(target_.string(), "is a directory");
  if ((exists && !S_ISREG(st.st_mode)) || names_a_descriptor(target_)) {
    temp_ = replace_ = target_;
    direct_ = true;
    return;
  }
  replace_ = follow_links(target_);
  // A rename needs only the folder's permission, so it would replace a file
  // its owner made read-only; the shell's `>` and cp refuse, and so do we.
  if (exists && ::access(replace_.c_str(), W_OK) != 0 && errno == EACCES)
    throw Error(target_.string(), "cannot write here (the file is read-only)");
  fs::path dir = replace_.parent_path();
  if (dir.empty()) dir = ".";
  // mkstemp gives a unique name, so two writers never share a temp file;
  // its errno says why a folder will not do (missing, not a folder, read-only).
  std::string name(".");  // appended piecewise: `"." + string` trips GCC 12's false -Wrestrict
  name += replace_.filename().string();
  name += ".tmp-XXXXXX";
  std::string tmpl = (dir / name).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) throw Error(target_.string(), "cannot write in " + dir.string() + " (" + std::strerror(errno) + ")");
  if (exists) {
    // The file replaced keeps who owns it and who may read it (a private
    // 0600 file stays private). Giving a file away needs root, so a user
    // replacing another's group-writable file becomes its owner, as with
    // an editor's save.
    [[maybe_unused]] const int owned = ::fchown(fd, st.st_uid, st.st_gid);
    ::fchmod(fd, st.st_mode & 0777);
  } else {
    // mkstemp makes the file 0600; a new file gets the usual 0666 & ~umask.
    ::fchmod(fd, 0666 & ~process_umask());
  }
  ::close(fd);
  temp_ = tmpl;
}

void check_writable(const fs::path& target) {
  const AtomicFile probe(target);  // its temp file goes with it
}

AtomicFile::~AtomicFile() {
  if (!committed_ && !direct_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  if (direct_) {
    committed_ = true;
    return;
  }
  std::error_code ec;
  fs::rename(temp_, replace_, ec);
  if (ec) throw Error(target_.string(), "cannot replace the file (" + ec.message() + ")");
  committed_ = true;
}

namespace {
// What a path names for check_distinct(): an existing regular file by its
// inode (so a hard link or a symlink is the same file), a new one by its
// absolute path; nothing (empty) for what is written in place.
std::string file_identity(const fs::path& p) {
  if (p.empty() || p == "-" || names_a_descriptor(p)) return {};
  struct stat st {};
  if (::stat(p.c_str(), &st) == 0)
    return S_ISREG(st.st_mode) ? "inode " + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino) : std::string();
  std::error_code ec;
  const fs::path abs = fs::weakly_canonical(fs::absolute(follow_links(p), ec), ec);
  return ec ? "path " + fs::absolute(p).lexically_normal().string() : "path " + abs.string();
}
}  // namespace

void check_distinct(const std::vector<fs::path>& inputs, const std::vector<fs::path>& outputs) {
  // Each path's identity once: a stat (and a path resolution for a new file) apiece.
  std::vector<std::string> in_ids, out_ids;
  for (const fs::path& p : outputs) out_ids.push_back(file_identity(p));
  if (std::all_of(out_ids.begin(), out_ids.end(), [](const std::string& id) { return id.empty(); })) return;
  for (const fs::path& p : inputs) in_ids.push_back(file_identity(p));
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const std::string& id = out_ids[i];
    if (id.empty()) continue;
    for (std::size_t k = 0; k < inputs.size(); ++k)
      if (in_ids[k] == id) {
        const fs::path& in = inputs[k];
        throw Error(outputs[i].string(), in == outputs[i] ? std::string("is also an input: it would be overwritten")
                                                          : "the same file as the input " + in.string());
      }
    for (std::size_t j = 0; j < i; ++j)
      if (out_ids[j] == id)
        throw Error(outputs[i].string(), outputs[j] == outputs[i] ? std::string("named for two outputs")
                                                                  : "the same file as the output " + outputs[j].string());
  }
}

void write_text_atomic(const fs::path& path, std::string_view content) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path.string(), std::string("cannot open for writing (") + std::strerror(errno) + ")");
    out.write(content.data(), std::streamsize(content.size()));
    out.flush();
    if (!out) throw Error(path.string(), std::string("write failed (") + std::strerror(errno) + ")");
  }
  file.commit();
}

}  // namespace robodance::util
