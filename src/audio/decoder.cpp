#include "robodance/audio/decoder.hpp"

#include <fcntl.h>
#include <sndfile.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "quiet_stderr.hpp"
#include "riff_check.hpp"
#include "robodance/error.hpp"
#include "robodance/util/warning.hpp"

namespace robodance::audio {
namespace {
namespace fs = std::filesystem;

std::string format_name(int format) {
  switch (format & SF_FORMAT_TYPEMASK) {
    case SF_FORMAT_WAV:
    case SF_FORMAT_WAVEX: return "wav";
    case SF_FORMAT_RF64: return "rf64";
    case SF_FORMAT_W64: return "w64";
    case SF_FORMAT_FLAC: return "flac";
    case SF_FORMAT_OGG: return "ogg";
    case SF_FORMAT_MPEG: return "mp3";
    case SF_FORMAT_AIFF: return "aiff";
    case SF_FORMAT_AU: return "au";
    case SF_FORMAT_CAF: return "caf";
    default: break;
  }
  SF_FORMAT_INFO fi{};
  fi.format = format & SF_FORMAT_TYPEMASK;
  if (sf_command(nullptr, SFC_GET_FORMAT_INFO, &fi, sizeof fi) == 0 && fi.extension) return fi.extension;
  return "other";
}

std::string encoding_name(int format) {
  switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8: return "pcm_s8";
    case SF_FORMAT_PCM_U8: return "pcm_u8";
    case SF_FORMAT_PCM_16: return "pcm16";
    case SF_FORMAT_PCM_24: return "pcm24";
    case SF_FORMAT_PCM_32: return "pcm32";
    case SF_FORMAT_FLOAT: return "float";
    case SF_FORMAT_DOUBLE: return "double";
    case SF_FORMAT_VORBIS: return "vorbis";
    case SF_FORMAT_OPUS: return "opus";
    case SF_FORMAT_MPEG_LAYER_I: return "mp1";
    case SF_FORMAT_MPEG_LAYER_II: return "mp2";
    case SF_FORMAT_MPEG_LAYER_III: return "mp3";
    case SF_FORMAT_ULAW: return "ulaw";
    case SF_FORMAT_ALAW: return "alaw";
    default: return "other";
  }
}

// Checks that sf_open's reason would get wrong: libsndfile reports a missing
// file, a folder and an empty file all as "Format not recognised".
void check_is_readable_file(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw Error(path, "no such file");
  if (fs::is_directory(st)) throw Error(path, "is a directory");
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
  } else {
    throw Error(path, std::string("cannot open (") + std::strerror(errno) + ")");
  }
  if (fs::is_regular_file(st) && fs::file_size(path, ec) == 0 && !ec) throw Error(path, "empty file");
}

// Headers libsndfile would loop on (riff_check.hpp). Only a regular file is
// looked at: reading a pipe or a device here would take bytes sf_open needs.
void check_chunk_layout(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;  // sf_open gives the reason
  struct stat sb {};
  std::optional<std::string> fault;
  if (::fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode)) {
    const detail::ReadAt read_at = [fd](std::uint64_t offset, std::span<std::uint8_t> out) {
      std::size_t done = 0;
      while (done < out.size()) {
        const ssize_t n = ::pread(fd, out.data() + done, out.size() - done, off_t(offset + done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        done += std::size_t(n);
      }
      return done;
    };
    fault = detail::riff_fault(read_at, std::uint64_t(sb.st_size));
  }
  ::close(fd);
  if (fault) throw Error(path, *fault);
}
}  // namespace

std::vector<std::string> supported_extensions() {
  std::vector<std::string> ext;
  int count = 0;
  sf_command(nullptr, SFC_GET_FORMAT_MAJOR_COUNT, &count, sizeof count);
  for (int k = 0; k < count; ++k) {
    SF_FORMAT_INFO fi{};
    fi.format = k;
    if (sf_command(nullptr, SFC_GET_FORMAT_MAJOR, &fi, sizeof fi) != 0 || !fi.extension) continue;
    ext.emplace_back(fi.extension);
    // libsndfile names one extension per container; music comes with others.
    const int major = fi.format & SF_FORMAT_TYPEMASK;
    if (major == SF_FORMAT_OGG) ext.insert(ext.end(), {"ogg", "opus"});
    if (major == SF_FORMAT_MPEG) ext.insert(ext.end(), {"mp3", "mp2", "mp1"});
    if (major == SF_FORMAT_AIFF) ext.emplace_back("aif");
  }
  std::sort(ext.begin(), ext.end());
  ext.erase(std::unique(ext.begin(), ext.end()), ext.end());
  return ext;
}

struct Decoder::Impl {
  Info info;
  SNDFILE* file = nullptr;

  explicit Impl(const std::string& path) {
    info.path = path;
    check_is_readable_file(path);
    check_chunk_layout(path);
    SF_INFO sfi{};
    std::string reason;
    {
      // libmpg123 (inside libsndfile) prints "Note: Illegal Audio-MPEG-Header"
      // while probing a file that is not MP3; the user gets one line of ours.
      detail::QuietStderr quiet;
      file = sf_open(path.c_str(), SFM_READ, &sfi);
      // libsndfile's last open error, read under the same lock, so it is this file's.
      if (!file) reason = sf_strerror(nullptr);
    }
    if (!file) {
      // Its MPEG probe ends in "File does not exist or is not a regular
      // file", wrong for a file we have just opened: say what it means.
      if (reason.find("does not exist") != std::string::npos) reason = "no format it reads recognises the data";
      throw Error(path, "not an audio file libsndfile can read (" + reason + ")");
    }
    info.sample_rate = sfi.samplerate;
    info.channels = sfi.channels;
    info.frames = std::max<sf_count_t>(sfi.frames, 0);
    info.format = format_name(sfi.format);
    info.encoding = encoding_name(sfi.format);
    if (info.channels < 1) fail("no channels");
    if (info.sample_rate < kMinSampleRate || info.sample_rate > kMaxSampleRate)
      fail("sample rate " + std::to_string(info.sample_rate) + " Hz is outside 8..192 kHz");
    check_truncation();
    if (info.frames == 0) fail("no audio frames");
  }

  // A WAV or AIFF whose header promises more audio than the file holds:
  // libsndfile reads what is there and notes it in its log ("data : 882000
  // (should be 399956)"). Say so, and analyse what is there.
  void check_truncation() {
    char log[4096] = {};
    sf_command(file, SFC_GET_LOG_INFO, log, sizeof log);
    std::istringstream lines(log);
    for (std::string l; std::getline(lines, l);) {
      if (l.rfind("data : ", 0) != 0 && l.rfind("SSND : ", 0) != 0) continue;
      long long promised = 0, held = 0;
      if (std::sscanf(l.c_str() + 7, "%lld (should be %lld)", &promised, &held) != 2 || !(promised > held)) continue;
      const double rate = info.sample_rate > 0 ? info.sample_rate : 1;
      const double found_s = double(info.frames) / rate;
      const double promised_s = held > 0 ? found_s * double(promised) / double(held) : 0.0;
      if (info.frames == 0) fail("truncated: the header promises audio, the file holds none");
      char msg[160];
      std::snprintf(msg, sizeof msg, "truncated: the header promises %.1f s of audio, the file holds %.1f s; analysing that",
                    promised_s, found_s);
      util::warn(info.path + ": " + msg);
      return;
    }
  }
  ~Impl() {
    if (file) sf_close(file);
  }
  [[noreturn]] void fail(const std::string& problem) {
    sf_close(file);
    file = nullptr;
    throw Error(info.path, problem);
  }

  std::size_t read(float* out, std::size_t frames) {
    if (frames == 0) return 0;
    const sf_count_t got = sf_readf_float(file, out, static_cast<sf_count_t>(frames));
    if (got < 0 || (got == 0 && sf_error(file) != SF_ERR_NO_ERROR))
      throw Error(info.path, std::string("read error (") + sf_strerror(file) + ")");
    return static_cast<std::size_t>(got);
  }
};

Decoder::Decoder(const std::string& path) : impl_(std::make_unique<Impl>(path)) {}
Decoder::~Decoder() = default;
Decoder::Decoder(Decoder&&) noexcept = default;
Decoder& Decoder::operator=(Decoder&&) noexcept = default;

const Info& Decoder::info() const { return impl_->info; }

std::size_t Decoder::read(std::vector<float>& interleaved, std::size_t max_frames) {
  const std::size_t ch = static_cast<std::size_t>(impl_->info.channels);
  interleaved.resize(max_frames * ch);
  const std::size_t got = impl_->read(interleaved.data(), max_frames);
  interleaved.resize(got * ch);
  return got;
}

std::size_t Decoder::read(std::span<float> interleaved) {
  return impl_->read(interleaved.data(), interleaved.size() / static_cast<std::size_t>(impl_->info.channels));
}

}  // namespace robodance::audio
