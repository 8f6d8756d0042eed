// Tests for src/util/read_file.cpp: a whole small file, read once, whatever
// the path is (a file, a symlink, a pipe); a folder, a missing file, a file
// over the cap and an endless device are one-line errors naming the path.
#include "robodance/util/read_file.hpp"

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::util {
namespace {
using test::TempDir;

std::string error_of(const std::string& path, std::size_t max_bytes) {
  try {
    read_file(path, "pose file", max_bytes);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ReadFile, GivesTheBytesOfAFileAndOfALinkToIt) {
  TempDir d;
  const std::string file = d.file("p.txt"), link = d.file("link.txt");
  const std::string bytes("a: 1\n\0b: 2\n", 11);
  std::ofstream(file, std::ios::binary) << bytes;
  std::filesystem::create_symlink(file, link);
  EXPECT_EQ(read_file(file, "pose file", 11), bytes);  // exactly at the cap
  EXPECT_EQ(read_file(link, "pose file", 1 << 20), bytes);
  std::ofstream(d.file("empty.txt")).flush();
  EXPECT_EQ(read_file(d.file("empty.txt"), "pose file", 10), "");
}

TEST(ReadFile, NamesTheProblemAndThePath) {
  TempDir d;
  EXPECT_EQ(error_of(d.path().string(), 100), d.path().string() + ": is a directory, not a pose file");
  EXPECT_EQ(error_of(d.file("absent.txt"), 100),
            d.file("absent.txt") + ": cannot open the pose file (No such file or directory)");
  std::ofstream(d.file("big.txt")) << std::string(3000, 'x');
  EXPECT_EQ(error_of(d.file("big.txt"), 2048), d.file("big.txt") + ": more than 2 KiB: not a pose file");
  EXPECT_EQ(error_of(d.file("big.txt"), 2999), d.file("big.txt") + ": more than 2999 bytes: not a pose file");
  // A sparse file far beyond the cap is refused without reading all of it.
  const std::string huge = d.file("huge.txt");
  std::ofstream(huge).flush();
  std::filesystem::resize_file(huge, std::uintmax_t(1) << 32);
  EXPECT_EQ(error_of(huge, std::size_t(1) << 20), huge + ": more than 1 MiB: not a pose file");
}

// A pipe's bytes can be read once: all of them come in the one read.
TEST(ReadFile, ReadsANamedPipeWhole) {
  TempDir d;
  const std::string fifo = d.file("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string bytes(200000, 'p');  // more than a pipe's buffer
  std::thread writer([&] { std::ofstream(fifo, std::ios::binary) << bytes; });
  std::string got;
  EXPECT_NO_THROW(got = read_file(fifo, "pose file", 1 << 20));
  writer.join();
  EXPECT_EQ(got, bytes);
}

// A pipe has no size to look at first: it too stops at the cap. (Under the
// pipe's buffer, so the writer is done before the reader gives up.)
TEST(ReadFile, APipeStopsAtTheCap) {
  TempDir d;
  const std::string fifo = d.file("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] { std::ofstream(fifo, std::ios::binary) << std::string(3000, 'p'); });
  const std::string error = error_of(fifo, 2048);
  writer.join();
  EXPECT_EQ(error, fifo + ": more than 2 KiB: not a pose file");
}

// /dev/zero given as an input would be read for ever: it stops at the cap.
// The nodes are made in a temp folder, never the real /dev.
TEST(ReadFile, AnEndlessDeviceStopsAtTheCap) {
  if (::geteuid() != 0) GTEST_SKIP() << "mknod needs root";
  TempDir d;
  const std::string zero = d.file("zero"), urandom = d.file("urandom");
  ASSERT_EQ(::mknod(zero.c_str(), S_IFCHR | 0666, makedev(1, 5)), 0);
  ASSERT_EQ(::mknod(urandom.c_str(), S_IFCHR | 0666, makedev(1, 9)), 0);
  EXPECT_EQ(error_of(zero, 1 << 20), zero + ": more than 1 MiB: not a pose file");
  EXPECT_EQ(error_of(urandom, 1 << 20), urandom + ": more than 1 MiB: not a pose file");
}

}  // namespace
}  // namespace robodance::util
