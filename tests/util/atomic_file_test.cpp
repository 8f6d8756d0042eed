// Tests for util/atomic_file.cpp: the user's file is replaced whole or not at all.
#include "robodance/util/atomic_file.hpp"

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using robodance::util::AtomicFile;
using robodance::util::write_text_atomic;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

TEST(AtomicFile, ReplacesContentWhole) {
  robodance::test::TempDir dir;
  const fs::path p = dir.file("out.txt");
  write_text_atomic(p, "first");
  write_text_atomic(p, "second");
  EXPECT_EQ(slurp(p), "second");
  // No temp files are left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
}

TEST(AtomicFile, AbandonedWriteKeepsTheOldFile) {
  robodance::test::TempDir dir;
  const fs::path p = dir.file("keep.txt");
  write_text_atomic(p, "precious");
  {
    AtomicFile f(p);
    std::ofstream(f.temp_path()) << "half-writ";
    // destroyed without commit(): as when an exception unwinds
  }
  EXPECT_EQ(slurp(p), "precious");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
}

TEST(AtomicFile, MissingDirectoryNamesTheFile) {
  robodance::test::TempDir dir;
  const std::string p = dir.file("no/such/dir/x.json");
  try {
    write_text_atomic(p, "x");
    FAIL() << "expected an error";
  } catch (const robodance::Error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(AtomicFile, DirectoryAsTargetIsRefused) {
  robodance::test::TempDir dir;
  EXPECT_THROW(write_text_atomic(dir.path(), "x"), robodance::Error);
}

TEST(AtomicFile, NewFileGetsTheUsualPermissions) {
  ::umask(022);  // ctest runs each test in its own process, before the umask is first read
  robodance::test::TempDir dir;
  const fs::path p = dir.file("perm.txt");
  write_text_atomic(p, "x");
  // Not mkstemp's private 0600: group and others may read, as with any new file (umask 022 in tests).
  const auto perms = fs::status(p).permissions();
  EXPECT_NE(perms & fs::perms::owner_read, fs::perms::none);
  EXPECT_NE(perms & fs::perms::others_read, fs::perms::none);
}

// Targets that are not regular files are written in place, never renamed
// over: as root a rename would replace a device node with a plain file.
namespace {
bool is_root() { return ::geteuid() == 0; }
}  // namespace

TEST(AtomicFile, ASymlinkIsFollowedAndKept) {
  robodance::test::TempDir dir;
  const fs::path real = dir.file("real.txt"), link = dir.file("link.txt");
  write_text_atomic(real, "old");
  fs::create_symlink("real.txt", link);
  write_text_atomic(link, "new");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(slurp(real), "new");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 2);  // no temp left
  // A link to a file not there yet creates the file, and the link stays.
  const fs::path dangling = dir.file("later.txt");
  fs::create_symlink("made.txt", dangling);
  write_text_atomic(dangling, "made");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dangling)));
  EXPECT_EQ(slurp(dir.file("made.txt")), "made");
}

TEST(AtomicFile, ANamedPipeGetsTheContentAndStaysAPipe) {
  robodance::test::TempDir dir;
  const fs::path fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = slurp(fifo); });
  write_text_atomic(fifo, "through the pipe");
  reader.join();
  EXPECT_EQ(got, "through the pipe");
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
}

TEST(AtomicFile, ADeviceNodeIsWrittenNotReplaced) {
  if (!is_root()) GTEST_SKIP() << "mknod needs root";
  robodance::test::TempDir dir;
  // Our own null and full devices (1,3 and 1,7) in a temp folder, never the real /dev.
  const fs::path null = dir.file("null"), full = dir.file("full");
  ASSERT_EQ(::mknod(null.c_str(), S_IFCHR | 0666, makedev(1, 3)), 0);
  ASSERT_EQ(::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)), 0);
  write_text_atomic(null, "gone");
  EXPECT_TRUE(fs::is_character_file(null));
  // A device that is full: a clear error naming it, and it is still the device.
  try {
    write_text_atomic(full, std::string(100000, 'x'));
    FAIL() << "a write to a full device succeeded";
  } catch (const robodance::Error& e) {
    EXPECT_NE(std::string(e.what()).find(full.string() + ": write failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space left"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_character_file(full));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 2);
}

TEST(AtomicFile, DashAndDevStdoutAreStandardOutputInPlace) {
  AtomicFile dash("-");
  EXPECT_TRUE(dash.direct());
  EXPECT_EQ(dash.temp_path(), "/dev/stdout");
  AtomicFile out("/dev/stdout");
  EXPECT_TRUE(out.direct());
  robodance::test::TempDir dir;
  AtomicFile plain(dir.file("plain.txt"));
  EXPECT_FALSE(plain.direct());
}

// A private file stays private, and a file another user owns stays theirs:
// replacing it is not a chance to change who may read it.
TEST(AtomicFile, AReplacedFileKeepsItsModeAndOwner) {
  robodance::test::TempDir dir;
  const fs::path p = dir.file("private.txt");
  write_text_atomic(p, "old");
  ASSERT_EQ(::chmod(p.c_str(), 0600), 0);
  const bool root = is_root();
  if (root) {
    ASSERT_EQ(::chown(p.c_str(), 1000, 1000), 0);
  }
  write_text_atomic(p, "new");
  struct stat st {};
  ASSERT_EQ(::stat(p.c_str(), &st), 0);
  EXPECT_EQ(slurp(p), "new");
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  if (root) {
    EXPECT_EQ(st.st_uid, 1000u);
    EXPECT_EQ(st.st_gid, 1000u);
  }
}

// A rename needs only the folder's permission; the file's own read-only
// mode must still be honoured (as root it is not: root may write any file).
TEST(AtomicFile, AReadOnlyFileIsRefusedAndKept) {
  robodance::test::TempDir dir;
  const fs::path p = dir.file("ro.txt");
  write_text_atomic(p, "keep");
  ASSERT_EQ(::chmod(p.c_str(), 0444), 0);
  auto attempt = [&]() -> int {  // 0: refused with the message, 1: replaced, 2: another error
    try {
      write_text_atomic(p, "lost");
      return 1;
    } catch (const robodance::Error& e) {
      return std::string(e.what()) == p.string() + ": cannot write here (the file is read-only)" ? 0 : 2;
    }
  };
  int outcome = -1;
  if (!is_root()) {
    outcome = attempt();
  } else {
    // As an unprivileged user who owns the folder but not the right to write the file.
    ASSERT_EQ(::chown(dir.path().c_str(), 65534, 65534), 0);
    ASSERT_EQ(::chown(p.c_str(), 65534, 65534), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(3);
      ::_exit(attempt());
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    outcome = WEXITSTATUS(status);
  }
  EXPECT_EQ(outcome, 0) << "1: replaced, 2: another message, 3: could not drop root";
  EXPECT_EQ(slurp(p), "keep");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
}
