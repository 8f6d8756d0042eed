#include "robodance/audio/decoder.hpp"

#include <fcntl.h>
#include <sndfile.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>

#include "av_decoder.hpp"
#include "mpeg_frames.hpp"
#include "mpeg_view.hpp"
#include "pipe_head.hpp"
#include "quiet_stderr.hpp"
#include "riff_check.hpp"
#include "spool.hpp"
#include "robodance/error.hpp"
#include "robodance/util/fixed.hpp"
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
void check_is_readable_file(const std::string& path, const std::string& name) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw Error(name, "no such file");
  if (fs::is_directory(st)) throw Error(name, "is a directory");
  // Opening a FIFO to try it would take its writer's first open and leave
  // the pipe without a reader (the writer's data lost); sf_open opens it once.
  if (fs::is_fifo(st)) return;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
  } else {
    throw Error(name, std::string("cannot open (") + std::strerror(errno) + ")");
  }
  if (fs::is_regular_file(st) && fs::file_size(path, ec) == 0 && !ec) throw Error(name, "empty file");
}

// Calls look(read_at, size) on the file's bytes when it is a regular file;
// nullopt otherwise. Only a regular file is looked at: reading a pipe or a
// device here would take bytes sf_open needs.
template <class Look>
auto look_at_regular_file(const std::string& path, Look look) -> std::optional<decltype(look(detail::ReadAt{}, 0))> {
  struct stat first {};
  if (::stat(path.c_str(), &first) != 0 || !S_ISREG(first.st_mode)) return std::nullopt;  // never open a FIFO here
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;  // sf_open gives the reason
  struct stat sb {};
  std::optional<decltype(look(detail::ReadAt{}, 0))> result;
  if (::fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode)) {
    const detail::ReadAt read_at = [fd](std::uint64_t offset, std::span<std::uint8_t> out) {
      return detail::pread_all(fd, offset, out);
    };
    result = look(read_at, std::uint64_t(sb.st_size));
  }
  ::close(fd);
  return result;
}

// Headers libsndfile would loop on (riff_check.hpp).
void check_chunk_layout(const std::string& path, const std::string& name) {
  const auto fault = look_at_regular_file(path, detail::riff_fault);
  if (fault && *fault) throw Error(name, **fault);
}

}  // namespace

std::string input_name(const std::string& path) { return path == "-" ? "stdin" : path; }
std::string input_file(const std::string& path) { return path == "-" ? "/proc/self/fd/0" : path; }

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
  // and FFmpeg's (av_decoder.hpp): M4A, WebM/Matroska, WMA, raw AAC/AC-3,
  // WavPack, Monkey's Audio, and the videos whose audio it reads
  ext.insert(ext.end(), {"m4a", "mp4", "aac", "webm", "mka", "mkv", "wma", "ac3", "wv", "ape", "mov"});
  std::sort(ext.begin(), ext.end());
  ext.erase(std::unique(ext.begin(), ext.end()), ext.end());
  return ext;
}

namespace {
// How far the decoder goes to read past damage, and what it calls too little.
// libmpg123 ends an MP3 at the first damaged frame header (libsndfile asks it
// to stop where the stream's parameters seem to change) and libFLAC at a frame
// that lost sync; neither goes on by itself, but a fresh handle sought past
// the damage does.
// Read errors in a row retried on the same handle: libmpg123 looks up to
// 1024 bytes further for a frame each time (its resync limit), so this gets
// past 16 KB of damage, 1-2 s of a typical MP3.
constexpr int kMaxReadRetries = 16;
// Where the file is reopened and sought to, past the point where decoding
// stopped: two MP3 frames at 44.1 kHz, so a damaged frame or two costs
// about 0.05 s of silence. Doubled after each try that finds no audio.
constexpr double kResyncStepS = 0.05;
// Tries in a row that find no audio before the rest is given up: the step
// reaches 0.05 * 2^7 = 6.4 s, 12.75 s past the stop in all.
constexpr int kMaxFruitlessResyncs = 8;
// Reopens in all: each reads the MP3 from the start to seek, and a file
// damaged throughout would otherwise be reopened frame by frame.
constexpr int kMaxResyncs = 64;
// Less audio missing than this counts as none (codec edges: the lossy
// formats' lengths agree with their decoders within 10 ms).
constexpr double kLengthToleranceS = 0.05;
// A file cut short holds good audio, only less of it: analysed unless under
// this fraction of what the header promises is there (0.8 s of a 30 s song
// gives a tempo, but not the song's).
constexpr double kMinHeldFraction = 0.1;
// A WAV or AIFF data size at least this (2 GiB less 64 KiB) in a file that
// holds less is a recording written as a stream, whose writer could not go
// back to fill in the size (0xFFFFFFFF, 0x7FFFFFFF): no promise to hold it
// to. libsndfile gives such a file the length it holds.
constexpr long long kStreamPlaceholderBytes = 0x7FFF0000LL;
// A file damaged throughout decodes in scraps between the skipped stretches:
// refused when more than this fraction of it is missing, as the beats of a
// patchwork are not the song's either.
constexpr double kMaxMissingFraction = 0.5;

// Views of an MP3's runs opened in all (mpeg_view.hpp): one a run, and one
// more for each frame damaged inside a run that the view stops at, up to
// this many of those.
constexpr int kMaxExtraViews = 64;

// Samples in an MPEG-1 Layer III frame, the most one damaged frame spoils.
constexpr std::size_t kMpegFrameFrames = 1152;

// What is kept of libmpg123's stderr from one read: a damaged frame costs a
// line or two; only whether it spoke matters, and other threads' lines.
constexpr off_t kMaxCaughtBytes = 1 << 16;

std::string seconds(std::int64_t frames, int rate) { return util::fixed(double(frames) / rate, 1); }

// libmpg123's lines ("Note: Illegal Audio-MPEG-Header ...", "[src/libmpg123/
// layer3.c:...] error: dequantization failed!"); anything else that reached
// stderr meanwhile came from another thread and is passed on.
bool is_mpg123_line(std::string_view l) {
  return l.starts_with("Note: ") || l.starts_with("Warning: ") ||
         (l.starts_with("[") && l.find("mpg123") != std::string_view::npos);
}
}  // namespace

struct Decoder::Impl {
  Info info;
  SNDFILE* file = nullptr;
  bool mpeg = false;
  bool regular = false;          // a regular file: it can be reopened and its size is known
  bool exact_length = false;     // info.frames is the file's length, not a guess (mpeg_frames.hpp)
  bool length_unknown = false;   // info.frames is 0 for "not known"
  int mpg123_said = -1;          // memfd that catches libmpg123's stderr while it decodes
  std::int64_t position = 0;     // frames handed out: decoded plus silence for what was skipped
  std::int64_t decoded = 0;      // of them, decoded from the file
  std::int64_t gap = 0;          // silence still to hand out before the file is read again
  std::optional<std::int64_t> damage_at;  // where the first damage was seen
  std::int64_t decoded_at_damage = 0;
  std::string read_error;        // libsndfile's reason for the last failed read
  int retries = 0, resyncs = 0;
  bool ended = false;
  // A damaged MP3 whose frames were mapped (mpeg_frames.hpp): from the run
  // after the damage on, each run is decoded on its own (mpeg_view.hpp) and
  // put at its place in the song, the frames the damage took as silence.
  std::optional<detail::MpegMap> map;
  bool map_tried = false;
  bool reading_runs = false;   // the file's handle is closed: the runs are read through views
  std::unique_ptr<detail::MpegView> view;
  std::int64_t cursor = 0;     // the next frame of the song (the map's count) to decode
  std::int64_t view_left = 0;  // samples the open view still owes
  int views = 0;
  std::unique_ptr<detail::Spool> spool;  // a pipe's bytes, when the input is one
  std::unique_ptr<detail::AvDecoder> av;  // FFmpeg, for what libsndfile does not read
  std::string source;                    // what is opened: the path, or the spool

  // Standard input ("-") or a pipe is read into a spool first (spool.hpp);
  // standard input redirected from a file is that file.
  std::string source_of(const std::string& path, PipeReading pipes) {
    if (pipes == PipeReading::stream) return path;
    if (path == "-") {
      if (::isatty(STDIN_FILENO))
        throw Error(info.path, "a terminal, not music: pipe or redirect the music in (robodance beats - < song.wav)");
      struct stat sb {};
      if (::fstat(STDIN_FILENO, &sb) == 0 && S_ISREG(sb.st_mode)) return input_file(path);
    } else if (!detail::needs_spool(path)) {
      return path;
    }
    spool = std::make_unique<detail::Spool>(path, info.path,
                                            [this](const std::string& partial) { detail::check_pipe_head(partial, info.path); });
    return spool->path();
  }

  Impl(const std::string& path, PipeReading pipes) {
    info.path = input_name(path);
    source = source_of(path, pipes);
    check_is_readable_file(source, info.path);
    check_chunk_layout(source, info.path);
    SF_INFO sfi{};
    std::string reason;
    {
      // libmpg123 (inside libsndfile) prints "Note: Illegal Audio-MPEG-Header"
      // while probing a file that is not MP3; the user gets one line of ours.
      detail::QuietStderr quiet;
      file = sf_open(source.c_str(), SFM_READ, &sfi);
      // libsndfile's last open error, read under the same lock, so it is this file's.
      if (!file) reason = sf_strerror(nullptr);
    }
    // Not a FIFO read as a stream: FFmpeg's probe would take bytes from it.
    if (std::error_code ec; !file && fs::is_regular_file(source, ec) && detail::av_recognises(source)) {
      open_av();
      return;
    }
    if (!file) {
      // Its MPEG probe ends in "File does not exist or is not a regular
      // file", wrong for a file we have just opened: say what it means.
      if (reason.find("does not exist") != std::string::npos) reason = "no format it reads recognises the data";
      throw Error(info.path, "not an audio file libsndfile can read (" + reason + ")");
    }
    info.sample_rate = sfi.samplerate;
    info.channels = sfi.channels;
    // SF_COUNT_MAX: libsndfile cannot tell (an Ogg whose last page is cut,
    // a stream on a pipe); callers size buffers by the length, so say 0.
    length_unknown = sfi.frames == SF_COUNT_MAX;
    info.frames = length_unknown ? 0 : std::max<sf_count_t>(sfi.frames, 0);
    info.format = format_name(sfi.format);
    info.encoding = encoding_name(sfi.format);
    if (info.channels < 1) fail("no channels");
    if (info.sample_rate < kMinSampleRate || info.sample_rate > kMaxSampleRate)
      fail("sample rate " + std::to_string(info.sample_rate) + " Hz is outside 8..192 kHz");
    check_truncation();
    if (info.frames == 0 && !length_unknown) fail("no audio frames");
    mpeg = (sfi.format & SF_FORMAT_TYPEMASK) == SF_FORMAT_MPEG;
    const auto exact = look_at_regular_file(
        source, [&](const detail::ReadAt& read_at, std::uint64_t size) { return !mpeg || detail::mpeg_length_is_exact(read_at, size); });
    regular = exact.has_value() && sfi.seekable;
    exact_length = regular && *exact;
    if (mpeg) mpg123_said = ::memfd_create("robodance-mpg123", MFD_CLOEXEC);  // -1: to /dev/null
  }

  // A WAV or AIFF whose header promises more audio than the file holds:
  // libsndfile reads what is there and notes it in its log ("data : 882000
  // (should be 399956)"). Say so, and analyse what is there.
  void check_truncation() {
    char log[4096] = {};
    sf_command(file, SFC_GET_LOG_INFO, log, sizeof log);
    std::istringstream lines(log);
    for (std::string l; std::getline(lines, l);) {
      l.erase(0, l.find_first_not_of(' '));  // AIFF's chunk lines are indented
      if (l.rfind("data : ", 0) != 0 && l.rfind("SSND : ", 0) != 0) continue;
      long long promised = 0, held = 0;
      if (std::sscanf(l.c_str() + 7, "%lld (should be %lld)", &promised, &held) != 2 || !(promised > held)) continue;
      const double rate = info.sample_rate > 0 ? info.sample_rate : 1;
      const double found_s = double(info.frames) / rate;
      const double promised_s = held > 0 ? found_s * double(promised) / double(held) : 0.0;
      if (info.frames == 0) fail("truncated: the header promises audio, the file holds none");
      char msg[160];
      // A size this large in a file this short is the placeholder of a WAV
      // written as a stream (no length known), not a promise.
      const bool placeholder = promised >= kStreamPlaceholderBytes;
      if (!placeholder && double(held) < kMinHeldFraction * double(promised)) {
        std::snprintf(msg, sizeof msg, "truncated: only %.1f s of the %.1f s of audio the header promises can be read",
                      found_s, promised_s);
        fail(msg);
      }
      std::snprintf(msg, sizeof msg, "truncated: the header promises %.1f s of audio, the file holds %.1f s; analysing that",
                    promised_s, found_s);
      util::warn(info.path + ": " + msg);
      return;
    }
  }
  ~Impl() {
    if (file) sf_close(file);
    if (mpg123_said >= 0) ::close(mpg123_said);
  }
  [[noreturn]] void fail(const std::string& problem) {
    if (file) sf_close(file);
    file = nullptr;
    throw Error(info.path, problem);
  }

  // What libsndfile does not read (M4A, WebM, WMA, a video's audio): FFmpeg,
  // which keeps the timeline itself (a rejected packet comes out as silence).
  void open_av() {
    av = std::make_unique<detail::AvDecoder>(source, info.path);
    info.sample_rate = av->sample_rate();
    info.channels = av->channels();
    info.frames = av->frames();
    length_unknown = info.frames == 0;
    info.format = av->format();
    info.encoding = av->encoding();
  }

  std::size_t read_av(float* out, std::size_t frames) {
    const std::size_t n = av->read(std::span<float>(out, frames * std::size_t(info.channels)));
    position += std::int64_t(n);
    if (n == 0) finish_av();
    return n;
  }

  // An encoder drops or pads up to about a packet at the end (WMA at 8 kHz:
  // 2048 frames, 0.26 s), more than a WAV's tolerance.
  double av_length_tolerance() const {
    return std::max(kLengthToleranceS * info.sample_rate, 2.0 * av->codec_frame_frames());
  }

  // The file's own length is an estimate here (WebM rounds it, a raw stream
  // guesses it), so only what is missing is judged, as for libsndfile's files.
  void finish_av() {
    ended = true;
    const int rate = info.sample_rate;
    const std::int64_t silence = av->silenced_frames(), audio = position - silence;
    if (audio <= 0) fail(silence > 0 || av->damaged_packets() > 0 ? "damaged: none of its audio decodes" : "no audio frames");
    if (av->length_is_known() && double(position) < kMinHeldFraction * double(info.frames))
      fail("truncated: only " + seconds(position, rate) + " s of the " + seconds(info.frames, rate) +
           " s of audio the file promises can be read");
    if (double(silence) > kMaxMissingFraction * double(position))
      fail("damaged: " + seconds(silence, rate) + " s of its " + seconds(position, rate) +
           " s cannot be decoded; too little is left to analyse");
    if (const int n = av->damaged_packets(); n > 0)
      util::warn(info.path + ": damaged: the decoder skipped unreadable data (" + std::to_string(n) +
                 (n == 1 ? " packet or hole" : " packets or holes") +
                 (silence > 0 ? ", " + seconds(silence, rate) + " s of silence in place of it"
                              : ", of a length it cannot tell") +
                 "); analysing the rest");
    else if (av->length_is_known() && double(info.frames - position) > av_length_tolerance())
      util::warn(info.path + ": truncated: the file promises " + seconds(info.frames, rate) + " s of audio, " +
                 seconds(position, rate) + " s decode; analysing that");
  }

  std::size_t read(float* out, std::size_t frames) {
    if (frames == 0 || ended) return 0;
    if (av) return read_av(out, frames);
    for (;;) {
      if (gap > 0) {
        // the stretch a resync skipped, so what follows keeps its time in the file
        const std::size_t n = static_cast<std::size_t>(std::min<std::int64_t>(gap, std::int64_t(frames)));
        std::fill_n(out, n * std::size_t(info.channels), 0.0f);
        gap -= std::int64_t(n);
        position += std::int64_t(n);
        return n;
      }
      if (reading_runs) {
        if (const std::size_t n = read_runs(out, frames); n > 0 || ended) return n;
        continue;
      }
      sf_count_t got = read_file(out, frames);
      if (got > 0) {
        // libFLAC skips a damaged frame and goes on; libsndfile flags the read
        if (sf_error(file) != SF_ERR_NO_ERROR) {
          read_error = sf_strerror(file);
          note_damage();
        }
        // Past the end of a run, libmpg123 has gone on to the next one
        // without the frames between, early by them: those samples are
        // decoded again at their place.
        bool leave = false;
        if (mpeg && damage_at)
          if (const auto end = end_of_run_at(position); end && position + got > *end) {
            got = *end - position;
            leave = true;
          }
        hand_out(out, got);
        retries = 0;
        if (leave) leave_file_for_runs();
        if (got > 0) return static_cast<std::size_t>(got);
        continue;
      }
      if (got < 0 || sf_error(file) != SF_ERR_NO_ERROR) {
        read_error = sf_strerror(file);
        note_damage();
        if (++retries <= kMaxReadRetries) continue;
      }
      retries = 0;
      // Short of an exact length is damage too: libmpg123 may end at a
      // damaged header without a word.
      if (mpeg && (damage_at || (exact_length && position < info.frames)) && use_map()) {
        note_damage();
        leave_file_for_runs();
        continue;
      }
      if (resync(out)) continue;
      finish();
      return 0;
    }
  }

  // The map of a damaged MP3's frames, made once; false when it has no
  // second run to go on to (no hole, or frames it cannot follow).
  bool use_map() {
    if (!map_tried) {
      map_tried = true;
      if (regular) map = look_at_regular_file(source, detail::mpeg_map).value_or(std::nullopt);
      if (map && (map->runs.size() < 2 || map->sample_rate != info.sample_rate)) map.reset();
    }
    return map.has_value();
  }

  // Where a frame of the map starts among the samples libmpg123 hands out.
  std::int64_t sample_of(std::int64_t frame) const {
    return std::max<std::int64_t>(frame * map->samples_per_frame - map->start_trim, 0);
  }

  // The end (in samples) of the run holding `at`, or ending there, when a
  // hole follows it.
  std::optional<std::int64_t> end_of_run_at(std::int64_t at) {
    if (!use_map()) return std::nullopt;
    for (std::size_t k = 0; k + 1 < map->runs.size(); ++k) {
      const std::int64_t end = sample_of(map->runs[k].first_frame + map->runs[k].frames);
      if (end >= at) return end;
    }
    return std::nullopt;
  }

  // From here on the runs are read each on its own, from the first frame
  // boundary at or after what has been handed out. `position` is on the
  // map's timeline here: every read that reaches a run's end is cut there
  // (read), so libmpg123 has not yet gone on past a hole.
  void leave_file_for_runs() {
    sf_close(file);
    file = nullptr;
    reading_runs = true;
    const std::int64_t spf = map->samples_per_frame;
    cursor = (position + map->start_trim + spf - 1) / spf;
  }

  // Decodes the run holding `cursor` (or the next one) through a view of
  // its frames, after silence for what lies between.
  std::size_t read_runs(float* out, std::size_t frames) {
    if (view) {
      const sf_count_t got = read_mpeg(view->file(), out, std::size_t(std::min<std::int64_t>(std::int64_t(frames), view_left)));
      if (got > 0) {
        hand_out(out, got);
        view_left -= got;
        return std::size_t(got);
      }
      // Ended short of its count: damage inside the run; on past the frame it is in.
      const bool short_end = view_left > 0;
      view.reset();
      if (short_end) {
        note_damage();
        cursor = (position + map->start_trim) / map->samples_per_frame + 1;
      }
      return 0;
    }
    const auto run = std::find_if(map->runs.begin(), map->runs.end(),
                                  [&](const detail::MpegRun& r) { return r.first_frame + r.frames > cursor; });
    const int max_views = int(map->runs.size()) + kMaxExtraViews;
    if (run == map->runs.end() || views >= max_views || (exact_length && sample_of(cursor) >= info.frames)) {
      finish();
      return 0;
    }
    cursor = std::max(cursor, run->first_frame);
    ++views;
    view = std::make_unique<detail::MpegView>(source, *map, *run, cursor - run->first_frame);
    const std::int64_t owed = (run->first_frame + run->frames - cursor) * map->samples_per_frame;
    const std::int64_t start = sample_of(cursor);
    cursor = run->first_frame + run->frames;
    SF_INFO vi{};
    if (!view->file() || sf_command(view->file(), SFC_GET_CURRENT_SF_INFO, &vi, sizeof vi) != 0 || vi.frames <= 0 ||
        vi.channels != info.channels) {
      view.reset();  // the run is lost: its time is silence
      note_damage();
      return 0;
    }
    // libmpg123 trims its decoder's delay (529 samples: the view's Info frame
    // counts the frames) from the view's start, so the view's first sample
    // is that much after the run's; read from the view's length rather than
    // assumed.
    const std::int64_t lead = std::clamp<std::int64_t>(owed - vi.frames, 0, map->samples_per_frame);
    view_left = std::min<std::int64_t>(vi.frames, owed - lead);
    if (exact_length) view_left = std::min(view_left, info.frames - (start + lead));
    if (view_left <= 0) {
      view.reset();
      return 0;
    }
    gap = start + lead - position;
    if (gap < 0) {
      // a frame boundary before what was handed out: its first samples again
      if (sf_seek(view->file(), -gap, SEEK_SET) < 0) view.reset();
      view_left += gap;
      gap = 0;
    }
    return 0;
  }

  sf_count_t read_file(float* out, std::size_t frames) {
    if (!mpeg) return sf_readf_float(file, out, static_cast<sf_count_t>(frames));
    return read_mpeg(file, out, frames);
  }

  // libmpg123's complaints caught as it decodes (the file, or a run's view).
  sf_count_t read_mpeg(SNDFILE* from, float* out, std::size_t frames) {
    sf_count_t got = 0;
    {
      detail::QuietStderr quiet(mpg123_said);
      got = sf_readf_float(from, out, static_cast<sf_count_t>(frames));
    }
    take_mpg123_lines();
    return got;
  }

  // Counts `got` decoded frames in out as handed out, an MP3's garbage
  // silenced (and not counted as decoded).
  void hand_out(float* out, sf_count_t got) {
    const std::int64_t garbage = mpeg ? silence_garbage(out, std::size_t(got)) : 0;
    position += got;
    decoded += got - garbage;
  }

  // What libmpg123 wrote while decoding: its complaints are the only sign of
  // frames it skipped and carried on after (the timeline shrinks by them).
  void take_mpg123_lines() {
    struct stat st {};
    if (mpg123_said < 0 || ::fstat(mpg123_said, &st) != 0 || st.st_size == 0) return;
    std::string said(static_cast<std::size_t>(std::min<off_t>(st.st_size, kMaxCaughtBytes)), '\0');
    said.resize(std::size_t(std::max<ssize_t>(::pread(mpg123_said, said.data(), said.size(), 0), 0)));
    if (::ftruncate(mpg123_said, 0) != 0 || ::lseek(mpg123_said, 0, SEEK_SET) != 0) {
      ::close(mpg123_said);  // cannot empty it: stop catching rather than pile up
      mpg123_said = -1;
    }
    std::string others;  // as written, a progress line's '\r' and all
    for (std::size_t at = 0; at < said.size();) {
      const std::size_t end = std::min(said.find('\n', at), said.size() - 1) + 1;
      const std::string_view line(said.data() + at, end - at);
      if (is_mpg123_line(line)) {
        note_damage();
      } else {
        others += line;
      }
      at = end;
    }
    for (std::size_t done = 0; done < others.size();) {
      const ssize_t n = ::write(2, others.data() + done, others.size() - done);
      if (n <= 0 && errno != EINTR) break;
      if (n > 0) done += std::size_t(n);
    }
  }

  // No checksum guards an MP3's audio, and a damaged frame can decode to
  // values far outside +-1 (1e3-1e6 seen), or NaN: silenced with a frame's
  // margin either side, and counted as missing, like what a resync skips. The
  // samples a file stores are its own: those meet the range check after
  // mixing (MonoConverter) instead. Returns the frames silenced.
  std::int64_t silence_garbage(float* out, std::size_t frames) {
    const std::size_t ch = std::size_t(info.channels);
    std::size_t first = frames, last = 0;
    for (std::size_t i = 0; i < frames * ch; ++i) {
      if (std::abs(out[i]) <= kMaxSampleMagnitude) continue;  // NaN fails it too
      first = std::min(first, i / ch);
      last = i / ch;
    }
    if (first == frames) return 0;
    note_damage();
    const std::size_t lo = first > kMpegFrameFrames ? first - kMpegFrameFrames : 0;
    const std::size_t hi = std::min(frames, last + 1 + kMpegFrameFrames);
    std::fill(out + lo * ch, out + hi * ch, 0.0f);
    return std::int64_t(hi - lo);
  }

  void note_damage() {
    if (damage_at) return;
    damage_at = position;
    decoded_at_damage = decoded;
  }

  // Decoding stopped short of the length the header gives: reopen the file
  // and seek a little past the stop, further each time nothing decodes there.
  // Only where the length is known (or damage was seen: a guessed MP3 length
  // is no reason to look further) and the file can be reopened.
  bool resync(float* probe) {
    if (!regular || position >= info.frames || !(exact_length || damage_at)) return false;
    std::int64_t step = std::max<std::int64_t>(1, std::llround(kResyncStepS * info.sample_rate));
    for (int fruitless = 0; fruitless < kMaxFruitlessResyncs && resyncs < kMaxResyncs; ++fruitless, step *= 2) {
      const std::int64_t target = position + step;
      if (target >= info.frames) return false;
      ++resyncs;
      if (!reopen()) return false;
      sf_count_t at = -1;
      bool audio = false;
      {
        // seeking parses the damaged frames, with libmpg123's complaints
        detail::QuietStderr quiet;
        at = sf_seek(file, target, SEEK_SET);
        // one frame read shows there is audio; the seek back hands it out in order
        audio = at >= position && sf_readf_float(file, probe, 1) == 1 && sf_seek(file, at, SEEK_SET) == at;
      }
      if (audio) {
        note_damage();
        gap = at - position;
        return true;
      }
    }
    return false;
  }

  bool reopen() {
    sf_close(file);
    SF_INFO sfi{};
    {
      detail::QuietStderr quiet;
      file = sf_open(source.c_str(), SFM_READ, &sfi);
    }
    if (file && sfi.channels == info.channels && sfi.samplerate == info.sample_rate) return true;
    if (file) sf_close(file);  // not the file it was: nothing more to read from it
    file = nullptr;
    return false;
  }

  // The end: say what was lost (a warning) or, when too little could be
  // read, refuse the file.
  void finish() {
    ended = true;
    const int rate = info.sample_rate;
    const std::string got = seconds(decoded, rate);
    std::string reason;
    if (!read_error.empty() && !mpeg) {
      // "Error : flac decoder lost sync." -> "flac decoder lost sync"
      reason = read_error.starts_with("Error : ") ? read_error.substr(8) : read_error;
      if (reason.ends_with('.')) reason.pop_back();
      reason = " (" + reason + ")";
    }
    if (decoded == 0) {
      if (length_unknown && !damage_at) fail("no audio frames");
      if (!damage_at) fail("truncated: the header promises audio, the file holds none");
      fail("truncated or damaged: the header promises audio, none of it decodes" + reason);
    }
    if (length_unknown) {
      if (regular)  // a file, unlike a stream, has an end to read its length from
        util::warn(info.path + ": the file does not give its length (its end cut or damaged?)" + reason +
                   "; analysing the " + got + " s that decode");
      return;
    }
    const bool guess = mpeg && !exact_length;
    if (!regular || guess) {
      // How much is missing cannot be told: a stream's length is not
      // checked, and libmpg123's guess from the file's size can be off by a
      // factor of two either way.
      if (damage_at) {
        util::warn(info.path + ": damaged: the decoder skipped unreadable data from " + seconds(*damage_at, rate) +
                   " s on" + reason + " (how much is unknown: " +
                   (regular ? "the MP3 gives no exact length" : "not a regular file") + "); analysing the rest");
      } else if (regular && position >= info.frames) {
        // libsndfile reads no further than the length it was given; ending
        // exactly there says the guess, not the file, ended it.
        util::warn(info.path + ": no exact length (no Xing/Info tag): libsndfile stops at its guess of " +
                   seconds(info.frames, rate) + " s from the file's size, and the file may hold more; analysing that");
      }
      return;
    }
    // built only for a message: the clean end allocates nothing (MonoStream::next)
    const auto of = [&] { return "of the " + seconds(info.frames, rate) + " s of audio the header promises"; };
    const std::int64_t missing = info.frames - decoded;
    const bool intact = double(missing) <= kLengthToleranceS * rate;
    const bool cut = !damage_at || decoded == decoded_at_damage;  // nothing decoded after the stop
    if (cut && double(decoded) < kMinHeldFraction * double(info.frames))
      fail("truncated: only " + got + " s " + of() + " can be read" + reason);
    if (!cut && double(missing) > kMaxMissingFraction * double(info.frames))
      fail("damaged: " + seconds(missing, rate) + " s " + of() + " cannot be decoded" + reason +
           "; too little is left to analyse");
    if (!damage_at) {
      if (!intact)
        util::warn(info.path + ": truncated: the header promises " + seconds(info.frames, rate) +
                   " s of audio, the file holds " + got + " s; analysing that");
      return;
    }
    const std::string from = seconds(*damage_at, rate);
    if (cut) {
      util::warn(info.path + ": truncated or damaged from " + from + " s on" + reason + ": " + got + " s " + of() +
                 " decodes; analysing that");
    } else if (intact) {
      util::warn(info.path + ": damaged: the decoder skipped unreadable data from " + from + " s on" + reason +
                 ", the length is intact; analysing it as decoded");
    } else {
      util::warn(info.path + ": damaged: unreadable data from " + from + " s on" + reason + "; " +
                 seconds(missing, rate) + " s " + of() + " is missing or silence; analysing the rest");
    }
  }
};

Decoder::Decoder(const std::string& path, PipeReading pipes) : impl_(std::make_unique<Impl>(path, pipes)) {}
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
