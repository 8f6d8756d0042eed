// Music on a pipe (a FIFO here, standard input in the CLI tests) decodes as
// the same music in a file: through the spool (src/audio/spool.hpp), FLAC
// and Ogg Vorbis too, which libsndfile reads only from a file it can seek.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <thread>

#include "audio/sndfile_fixture.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "spool.hpp"
#include "support/test_support.hpp"

namespace robodance {
namespace {

constexpr int kRate = 44100;

// TMPDIR set for a scope, put back however the test leaves it.
struct TmpdirIs {
  std::optional<std::string> old;
  explicit TmpdirIs(const std::string& dir) {
    if (const char* t = std::getenv("TMPDIR")) old = t;
    ::setenv("TMPDIR", dir.c_str(), 1);
  }
  ~TmpdirIs() {
    if (old) ::setenv("TMPDIR", old->c_str(), 1);
    else ::unsetenv("TMPDIR");
  }
};


std::string make_fifo(const test::TempDir& d) {
  const std::string fifo = d.file("music.fifo");
  if (::mkfifo(fifo.c_str(), 0600) != 0) throw std::runtime_error("mkfifo failed");
  return fifo;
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
  const auto want = test::decode_all(file, &from_file);
  ASSERT_EQ(want.size(), std::size_t(3 * kRate * 2));

  const std::string fifo = make_fifo(d);
  test::FifoWriter writer(fifo, test::read_bytes(file));
  const auto got = test::decode_all(fifo, &from_pipe);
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
  test::FifoWriter writer(fifo, test::random_bytes(total, 7));
  EXPECT_EQ(test::error_of([&] { audio::Decoder dec(fifo); }),
            fifo + ": not an audio file libsndfile can read (Format not recognised.)");
  // The head is judged at 1 MiB: what went in is that and what the pipe and
  // one read block held, far from the 16 MiB on offer.
  EXPECT_LT(writer.join(), std::size_t(2) << 20);
}

TEST(PipeInputErrors, AnEmptyPipeSaysSo) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  test::FifoWriter writer(fifo, "");
  EXPECT_EQ(test::error_of([&] { audio::Decoder dec(fifo); }), fifo + ": empty (nothing came through the pipe)");
}

TEST(Spool, StopsAtItsCap) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  test::FifoWriter writer(fifo, std::string(std::size_t(3) << 20, 'x'));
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
  test::FifoWriter writer(fifo, bytes);
  const TmpdirIs in_tmp(tmp.path().string());
  std::string judged_on;
  {
    audio::detail::Spool s(fifo, "song", [&](const std::string& p) { judged_on = test::read_bytes(p); });
    EXPECT_EQ(s.bytes(), bytes.size());
    EXPECT_EQ(judged_on, bytes);  // shorter than the head: judged on all of it
    EXPECT_EQ(test::read_bytes(s.path()), bytes);
    EXPECT_EQ(test::read_bytes(s.path()), bytes);  // opened anew: from the start again (the decoder's resync reopens)
    EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));  // unlinked from the start
  }
}

TEST(Spool, AFolderItCannotWriteToIsNamed) {
  test::TempDir d;
  const std::string fifo = make_fifo(d);
  test::FifoWriter writer(fifo, "RIFF");
  const std::string missing = d.file("no-such-folder");
  const TmpdirIs in_missing(missing);
  EXPECT_EQ(test::error_of([&] { audio::detail::Spool s(fifo, "song", [](const std::string&) {}); }),
            "song: cannot keep the pipe's audio in a temporary file in " + missing + " (No such file or directory)");
}

// The first MiB of a pipe may hold no audio at all: a WAV's JUNK chunk, an
// MP3's ID3 tag (a cover picture). Such a start is read whole and judged
// whole, as the file is.
std::string wav_with_junk(const test::TempDir& d, std::size_t junk_bytes) {
  const std::string plain = d.file("plain.wav");
  test::sf_write_file(plain, test::sine(440.0, 0.5, 1.0, kRate), kRate, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const std::string b = test::read_bytes(plain);
  const std::size_t fmt_end = 12 + 8 + 16;  // RIFF header, then "fmt " and its 16 bytes, as libsndfile writes them
  if (b.compare(12, 4, "fmt ") != 0) throw std::runtime_error("unexpected WAV layout");
  auto le32 = [](std::uint32_t v) { return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; };
  std::string out = b.substr(0, fmt_end) + "JUNK" + le32(std::uint32_t(junk_bytes)) + std::string(junk_bytes, '\0') +
                    b.substr(fmt_end);
  out.replace(4, 4, le32(std::uint32_t(out.size() - 8)));
  return out;
}

TEST(PipeInput, AStartWithoutAudioInItsFirstMegabyteIsReadWhole) {
  test::TempDir d;
  std::vector<std::string> inputs{wav_with_junk(d, std::size_t(2) << 20)};
  if (test::sf_can_write(SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III, kRate, 1)) {
    const std::string mp3 = d.file("plain.mp3");
    test::sf_write_file(mp3, test::sine(440.0, 0.5, 1.0, kRate), kRate, 1, SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III);
    // ID3v2.3 with 2 MiB of padding: a syncsafe size, 7 bits a byte
    const std::uint32_t n = 2u << 20;
    const std::string tag = std::string("ID3\x03\x00\x00", 6) + char((n >> 21) & 0x7F) + char((n >> 14) & 0x7F) +
                            char((n >> 7) & 0x7F) + char(n & 0x7F) + std::string(n, '\0');
    inputs.push_back(tag + test::read_bytes(mp3));
  }
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const std::string file = d.file("input" + std::to_string(i)), fifo = d.file("fifo" + std::to_string(i));
    test::write_bytes(file, inputs[i]);
    const auto want = test::decode_all(file);
    ASSERT_GT(want.size(), std::size_t(kRate / 2)) << i;
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    test::FifoWriter writer(fifo, inputs[i]);
    std::vector<float> got;
    EXPECT_EQ(test::error_of([&] { got = test::decode_all(fifo); }), "") << i;
    EXPECT_EQ(got, want) << i;
  }
}

// `live --input FIFO` plays the pipe as it arrives: its first block comes
// before the writer has written the rest (a spool would wait for the end).
TEST(PipeInput, LivePlaysAFifoAsItArrivesNotWhole) {
  test::TempDir d;
  const std::string wav = d.file("song.wav"), fifo = make_fifo(d);
  test::sf_write_file(wav, test::sine(440.0, 0.5, 4.0, kRate), kRate, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const std::string bytes = test::read_bytes(wav);
  std::atomic<bool> first_block{false}, rest_written{false};
  std::signal(SIGPIPE, SIG_IGN);
  std::thread writer([&] {
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_CLOEXEC);  // the player opens it below
    if (fd < 0) return;
    auto put = [fd](const char* p, std::size_t n) {
      for (std::size_t done = 0; done < n;) {
        const ssize_t w = ::write(fd, p + done, n - done);
        if (w <= 0) return;
        done += std::size_t(w);
      }
    };
    put(bytes.data(), bytes.size() / 4);
    for (int i = 0; i < 1000 && !first_block; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    rest_written = true;
    put(bytes.data() + bytes.size() / 4, bytes.size() - bytes.size() / 4);
    ::close(fd);
  });
  bool came_first = false;
  std::size_t samples = 0;
  {
    auto src = audio::open_file_at_speed(fifo, 0.0);
    for (auto block = src->next(); !block.empty(); block = src->next()) {
      if (samples == 0) {
        came_first = !rest_written;
        first_block = true;
      }
      samples += block.size();
    }
  }
  writer.join();
  EXPECT_TRUE(came_first);
  EXPECT_NEAR(double(samples) / kRate, 4.0, 0.05);
}

// A WAV whose LIST entry claims 4 GiB makes libsndfile 1.2.0 loop for ever
// (riff_check.hpp): on a pipe it is refused as the file is, not opened.
TEST(PipeInputErrors, AWavLibsndfileWouldLoopOnIsRefusedOnAPipeToo) {
  test::TempDir d;
  const std::string bad = test::read_bytes(std::string(ROBODANCE_SOURCE_DIR) + "/fuzz/regressions/audio_decoder/list_entry_size_wraps.wav");
  ASSERT_FALSE(bad.empty());
  const std::string fifo = make_fifo(d);
  test::FifoWriter writer(fifo, bad);
  const std::string e = test::error_of([&] { audio::Decoder dec(fifo); });
  EXPECT_EQ(e.rfind(fifo + ": malformed WAV: the LIST chunk", 0), 0u) << e;
}

}  // namespace
}  // namespace robodance
