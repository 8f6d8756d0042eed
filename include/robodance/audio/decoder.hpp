/// \file decoder.hpp
/// Streaming audio file reader (libsndfile: WAV 8/16/24/32-bit PCM and float,
/// FLAC, Ogg Vorbis, Opus, MP3 through mpg123; FFmpeg for what libsndfile does
/// not read: M4A (AAC, ALAC), WebM/Matroska, WMA, AC-3, WavPack, the audio of
/// an MP4/MKV/AVI video) and the mono 44.1 kHz stream
/// the analysis runs on (the paper, section 4: fs = 44.1 kHz). Memory is
/// bounded by the block size, never by the file's length: a 1-hour file
/// streams in a few MB (bench/audio_memory.sh). A pipe is the exception: it
/// is kept whole in $TMPDIR first (Decoder), on disk, or in memory where
/// /tmp is a tmpfs.
///
/// Every failure throws robodance::Error with a one-line "PATH: problem"
/// message, e.g. "song.wav: not an audio file libsndfile can read (Format not
/// recognised.)".
///
/// \example
///   robodance::audio::MonoStream in("song.flac");          // 44.1 kHz mono
///   for (auto block = in.next(); !block.empty(); block = in.next()) stft_feed(block);
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace robodance::audio {

/// The sample rates a file may have [Hz]; anything else is rejected as
/// corrupt (a 4 Hz header is a broken file, not music).
inline constexpr int kMinSampleRate = 8000;
inline constexpr int kMaxSampleRate = 192000;

/// The largest sample magnitude accepted. Float audio is nominally within
/// +-1 (integer formats are read scaled into it) and a hot float master peaks
/// a few times over: 1e3 (+60 dB) passes any recording and refuses what is not
/// audio, such as 16-bit values stored as floats or garbage. The analysis
/// itself breaks far later (the learned method's features saturate from about
/// 1e7, the spectrum overflows float from about 1e20).
inline constexpr double kMaxSampleMagnitude = 1e3;

/// What a file holds, as read from its header.
struct Info {
  std::string path;           ///< as given ("stdin" for "-"): what messages call it
  int sample_rate = 0;        ///< [Hz], within kMinSampleRate..kMaxSampleRate
  int channels = 0;           ///< >= 1
  std::int64_t frames = 0;    ///< per channel; may be an estimate for MP3; 0 when the file does not
                              ///< say (an Ogg cut short, a stream on a pipe)
  std::string format;         ///< the container: "wav", "flac", "ogg", "mp3", "aiff", ...
  std::string encoding;       ///< the samples: "pcm_u8", "pcm16", "pcm24", "pcm32", "float", "double",
                              ///< "vorbis", "opus", "mp3", ... ("other" when unnamed)
  double duration_s() const { return sample_rate > 0 ? double(frames) / sample_rate : 0.0; }
};

/// "-" is standard input wherever music is read. What messages call the
/// input `path`: "stdin" for "-", else the path itself.
std::string input_name(const std::string& path);
/// What stands for `path` in the file system, to stat or open: standard
/// input's /proc/self/fd/0 for "-", else the path itself.
std::string input_file(const std::string& path);

/// File name extensions (lower case, no dot) of the formats this build of
/// libsndfile reads, e.g. {"wav", "flac", "ogg", "opus", "mp3", ...}; for a
/// command line that scans a folder for music.
std::vector<std::string> supported_extensions();

/// Reads interleaved float frames (normalised to [-1, 1] for integer formats)
/// of any libsndfile format, block by block. A file libsndfile does not
/// recognise goes to FFmpeg when FFmpeg's probe recognises a container on
/// its allow-list (src/audio/av_decoder.hpp); its errors are then FFmpeg's
/// ("no audio stream", ...), and at the end "truncated: ...", "damaged: ..."
/// as below. Anything else keeps libsndfile's "not an audio file libsndfile
/// can read (...)".
/// Throws robodance::Error("PATH: problem") where problem is one of
///   "no such file", "is a directory", "cannot open (<strerror>)", "empty file",
///   "not an audio file libsndfile can read (<sf_strerror>)", "no audio frames",
///   "sample rate N Hz is outside 8..192 kHz", "no channels",
///   and from read(), at the end of what can be read: "truncated: the header
///   promises audio, the file holds none", "truncated or damaged: the header
///   promises audio, none of it decodes (<reason>)", "truncated: only X s of
///   the Y s of audio the header promises can be read" (under a tenth; not
///   for WAV/AIFF, see below), "damaged: X s of the Y s ... cannot be
///   decoded; too little is left to analyse" (over half missing).
/// A truncated file (header promising more data than is there) reads the
/// frames that are there and warns (util::warn, "PATH: truncated: ...;
/// analysing that"). Past damage (a corrupt MP3 frame, a FLAC frame out of
/// sync) read() goes on where the decoder can: libmpg123's own resync, else
/// the file reopened and sought a little further, the skipped stretch handed
/// out as silence so later audio keeps its time (to within the frames
/// libmpg123 dropped); MP3 frames that decode to values beyond
/// kMaxSampleMagnitude are silenced too. It then warns "PATH: damaged: ...",
/// with how much is missing where the length is known.
/// What cannot be told: an MP3 without a Xing/Info/VBRI tag has only a length
/// guessed from its size, so one cut short, or damage libmpg123 passes over
/// silently, reads as a shorter file (likewise a pipe); when reading ends
/// exactly at the guess, libsndfile may have stopped short of the file, and
/// read() warns "PATH: no exact length (no Xing/Info tag): ...". A file whose
/// length libsndfile cannot find (an Ogg cut inside a page) has frames 0 and
/// warns "PATH: the file does not give its length ...".
/// libmpg123's own stderr lines are kept off the terminal.
/// `path` "-" is standard input (messages call it "stdin"). Standard input
/// on a pipe, a FIFO, or a path leading to one (/dev/stdin, <(...)) is first
/// read into an anonymous temporary file in $TMPDIR (else /tmp), so that
/// every format reads from a pipe as from a file (libsndfile reads FLAC and
/// Ogg only from a file it can seek); more errors there: "empty (nothing came
/// through the pipe)", "more than 4 GiB on a pipe: ...", "a terminal, not
/// music: ...", and "not an audio file ..." once the first MiB is not one
/// (a garbage pipe is not read to its end).
/// How a Decoder reads a pipe: whole, into the spool, before decoding (every
/// format, a known length), or as a stream as it arrives (what `live --input
/// FIFO` needs: the formats libsndfile reads in one pass, such as WAV; no
/// FFmpeg, whose probe would take bytes the decoder needs).
enum class PipeReading { spool, stream };

class Decoder {
 public:
  explicit Decoder(const std::string& path, PipeReading pipes = PipeReading::spool);
  ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  Decoder(Decoder&&) noexcept;             ///< a moved-from Decoder may only be destroyed or assigned
  Decoder& operator=(Decoder&&) noexcept;

  const Info& info() const;
  /// Reads up to max_frames frames into `interleaved` (resized to frames*channels).
  /// Returns the frames read; 0 at the end of the file. Allocates only when
  /// `interleaved` lacks the capacity.
  std::size_t read(std::vector<float>& interleaved, std::size_t max_frames);
  /// Reads up to interleaved.size() / channels frames into the caller's buffer;
  /// never allocates. Returns the frames read; 0 at the end of the file.
  std::size_t read(std::span<float> interleaved);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct StreamConfig {
  int sample_rate = 44100;          ///< the analysis rate [Hz] (the paper's fs), 8..192 kHz
  std::size_t block_frames = 8192;  ///< file frames decoded per read, >= 1; bounds the memory
  /// Called after each decoded block with the seconds of the file read so far
  /// and the file's duration (the header's; an estimate for MP3), so a long
  /// analysis can show progress. Nullable.
  std::function<void(double read_s, double duration_s)> on_progress = nullptr;
};

/// Decoder -> mono mix (mean of the channels) -> libsamplerate at
/// cfg.sample_rate (SRC_SINC_MEDIUM_QUALITY: by libsamplerate's figures 90 %
/// of the band passed at 121 dB SNR, far more than an onset function needs, at
/// a fraction of SRC_SINC_BEST_QUALITY's cost; the resampler is skipped when
/// the file already has the analysis rate).
/// Checks every input sample: NaN or infinite input throws
/// Error("PATH: NaN or infinite samples at 12.345 s") (time in the file), and
/// beyond kMaxSampleMagnitude Error("PATH: sample values out of range at
/// 12.345 s (up to 1e+30; audio is within +-1)").
/// All buffers are allocated in the constructor; next() allocates nothing.
class MonoStream {
 public:
  explicit MonoStream(const std::string& path, StreamConfig cfg = {});
  ~MonoStream();
  MonoStream(const MonoStream&) = delete;
  MonoStream& operator=(const MonoStream&) = delete;

  const Info& info() const;           ///< of the file, before mixing/resampling
  int sample_rate() const;            ///< of the samples next() returns
  /// The next block of mono samples at sample_rate(); empty once the file is done.
  /// The span stays valid until the next call. Blocks vary in length (at most
  /// about block_frames * sample_rate() / info().sample_rate).
  std::span<const float> next();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whole file as mono at `sample_rate` (for short clips, tests and plots).
/// Same checks and errors as MonoStream.
std::vector<float> load_mono(const std::string& path, int sample_rate = 44100);

/// Writes a WAV (float or 16-bit PCM) through a temp file in the same folder
/// and a rename, so `path` is either the complete new file or untouched; no
/// temp file is left behind on failure. Samples are interleaved
/// (interleaved.size() must be a multiple of channels). 16-bit PCM clips to
/// [-1, 1] and rejects NaN/infinite samples; float stores them as given.
/// Throws Error("PATH: problem") when the folder is unwritable or the write fails.
void write_wav(const std::string& path, std::span<const float> interleaved, int sample_rate, int channels,
               bool pcm16 = true);

}  // namespace robodance::audio
