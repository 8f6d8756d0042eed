// Music on a pipe (a FIFO here, standard input in the CLI tests) decodes as
// the same music in a file: through the spool (src/audio/spool.hpp), FLAC
// and Ogg Vorbis too, which libsndfile reads only from a file it can seek.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "audio/sndfile_fixture.hpp"
#include "robodance/audio/decoder.hpp"
#include "spool.hpp"
#include "support/test_support.hpp"

namespace robodance {
namespace {

constexpr int kRate = 44100;

// Writes `bytes` into the FIFO from a thread of its own (the reader opens the
// other end), counting what the reader took before it stopped.
class FifoWriter {
 public:
  FifoWriter(const std::string& fifo, std::string bytes) : bytes_(std::move(bytes)) {
    std::signal(SIGPIPE, SIG_IGN);  // a reader that stops early: EPIPE, not the test's end
    thread_ = std::thread([this, fifo] {
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_CLOEXEC);
      if (fd < 0) return;
      while (written_ < bytes_.size()) {
        const ssize_t n = ::write(fd, bytes_.data() + written_, std::min<std::size_t>(bytes_.size() - written_, 65536));
        if (n <= 0) break;
        written_ += std::size_t(n);
      }
      ::close(fd);
    });
  }
  ~FifoWriter() { join(); }
  std::size_t join() {
    if (thread_.joinable()) thread_.join();
    return written_;
  }

 private:
  std::string bytes_;
  std::atomic<std::size_t> written_{0};
  std::thread thread_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string make_fifo(const test::TempDir& d) {
  const std::string fifo = d.file("music.fifo");
  if (::mkfifo(fifo.c_str(), 0600) != 0) throw std::runtime_error("mkfifo failed");
  return fifo;
}

std::vector<float> decode_all(const std::string& path, audio::Info* info = nullptr) {
  audio::Decoder dec(path);
  if (info) *info = dec.info();
  std::vector<float> all, block;
  while (dec.read(block, 4096) > 0) all.insert(all.end(), block.begin(), block.end());
  return all;
}

struct Encoded {
  const char* name;
  int format;
};

class PipeInput : public ::testing::TestWithParam<Encoded> {};

TEST_P(PipeInput, ReadsAsTheSameMusicInAFile) {
  const Encoded e = GetParam();
  if (!test::sf_can_write(e.format, kRate, 2)) GTEST_SKIP() << "this libsndfile cannot write " << e.name;
  test::TempDir d;
  const std::string file = d.file(std::string("music.") + e.name);
  test::sf_write_file(file,
                      test::interleave({test::sine(440.0, 0.5, 3.0, kRate), test::sine(660.0, 0.3, 3.0, kRate)}), kRate,
                      2, e.format);
  audio::Info from_file, from_pipe;
  const auto want = decode_all(file, &from_file);
  ASSERT_EQ(want.size(), std::size_t(3 * kRate * 2));

  const std::string fifo = make_fifo(d);
  FifoWriter writer(fifo, slurp(file));
  const auto got = decode_all(fifo, &from_pipe);
  EXPECT_EQ(got, want);  // bit for bit
  EXPECT_EQ(from_pipe.frames, from_file.frames);  // the length is known, as in the file
  EXPECT_EQ(from_pipe.format, from_file.format);
  EXPECT_EQ(from_pipe.path, fifo);  // messages name the pipe, not the spool
}

INSTANTIATE_TEST_SUITE_P(Formats, PipeInput,
                         ::testing::Values(Encoded{"wav", SF_FORMAT_WAV | SF_FORMAT_PCM_16},
                                           Encoded{"flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16},
                                           Encoded{"ogg", SF_FORMAT_OGG | SF_FORMAT_VORBIS}),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(PipeInputErrors, GarbageIsRefusedAfterItsFirstMegabyteNotReadToTheEnd) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  const std::size_t total = std::size_t(16) << 20;
  FifoWriter writer(fifo, test::random_bytes(total, 7));
  EXPECT_EQ(test::error_of([&] { audio::Decoder dec(fifo); }),
            fifo + ": not an audio file libsndfile can read (Format not recognised.)");
  // The head is judged at 1 MiB: what went in is that and what the pipe and
  // one read block held, far from the 16 MiB on offer.
  EXPECT_LT(writer.join(), std::size_t(2) << 20);
}

TEST(PipeInputErrors, AnEmptyPipeSaysSo) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  FifoWriter writer(fifo, "");
  EXPECT_EQ(test::error_of([&] { audio::Decoder dec(fifo); }), fifo + ": empty (nothing came through the pipe)");
}

TEST(Spool, StopsAtItsCap) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  FifoWriter writer(fifo, std::string(std::size_t(3) << 20, 'x'));
  int judged = 0;
  EXPECT_EQ(test::error_of([&] { audio::detail::Spool s(fifo, "song", [&](const std::string&) { ++judged; }, 2 << 20); }),
            "song: more than 2 MiB on a pipe: save it to a file and give the file");
  EXPECT_EQ(judged, 1);  // at 1 MiB
  EXPECT_LT(writer.join(), std::size_t(3) << 20);
}

TEST(Spool, ItsPathReadsTheWholeInputFromTheStartEachTimeAndLeavesNoFile) {
  test::TempDir d, tmp;
  const std::string fifo = make_fifo(d);
  const std::string bytes = test::random_bytes(300000, 3);
  FifoWriter writer(fifo, bytes);
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  ::setenv("TMPDIR", tmp.path().c_str(), 1);
  std::string judged_on;
  {
    audio::detail::Spool s(fifo, "song", [&](const std::string& p) { judged_on = slurp(p); });
    EXPECT_EQ(s.bytes(), bytes.size());
    EXPECT_EQ(judged_on, bytes);  // shorter than the head: judged on all of it
    EXPECT_EQ(slurp(s.path()), bytes);
    EXPECT_EQ(slurp(s.path()), bytes);  // opened anew: from the start again (the decoder's resync reopens)
    EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));  // unlinked from the start
  }
  if (old) ::setenv("TMPDIR", saved.c_str(), 1); else ::unsetenv("TMPDIR");
}

TEST(Spool, AFolderItCannotWriteToIsNamed) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  FifoWriter writer(fifo, "RIFF");
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  const std::string missing = d.file("no-such-folder");
  ::setenv("TMPDIR", missing.c_str(), 1);
  EXPECT_EQ(test::error_of([&] { audio::detail::Spool s(fifo, "song", [](const std::string&) {}); }),
            "song: cannot keep the pipe's audio in a temporary file in " + missing + " (No such file or directory)");
  if (old) ::setenv("TMPDIR", saved.c_str(), 1); else ::unsetenv("TMPDIR");
}

}  // namespace
}  // namespace robodance
