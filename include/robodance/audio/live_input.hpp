/// \file live_input.hpp
/// Live audio: music as it plays, delivered as mono float blocks at the
/// analysis rate (44.1 kHz, the paper's fs) through one path whatever the
/// source:
///   - a capture device (PortAudio; the default input or one named),
///   - standard input (any pipe or fd) carrying a WAV stream -- as arecord or
///     `ffmpeg -f wav -` write it, with the data size unknown (0 or
///     0xFFFFFFFF) -- or raw PCM (s16le / f32le at a given rate and channels),
///   - a file played at real speed (or `speed` times real speed; a simulated
///     device, for tests and demos).
///
///   source frames (interleaved, any rate / channels)
///     -> MonoConverter (mean of the channels, NaN and range check, libsamplerate)
///     -> LiveSource::next(): mono blocks at LiveConfig::sample_rate
///
/// A device and a file at real speed are *push* sources: a producer (the
/// PortAudio callback, the file's player thread, or a test's thread) writes
/// blocks into a fixed ring (PushSource) that never blocks the producer and
/// never allocates; the consumer takes them in next(). When the consumer
/// falls behind and the ring is full, the producer drops the block (an
/// overrun); the consumer puts the same number of frames of silence in its
/// place, so stream time stays equal to wall time, and reports it through
/// the warning handler. A pipe is a *pull* source: next() reads what has
/// arrived (a stream is processed as fast as it arrives).
///
/// Stream time: every sample delivered has the time (index / sample_rate)
/// since the stream started; beats are given in that time.
///
/// Errors throw robodance::Error "NAME: problem" on one line, e.g.
///   "audio input: no capture device (0 devices; ...)",
///   "stdin: input stopped: no audio for 5.0 s",
///   "stdin: not a WAV stream (starts with 'ID3\x04'); for raw PCM give --raw ...",
///   "device 'USB Audio': the device stopped delivering audio (disconnected?)".
///
/// \example
///   auto in = audio::open_live_input({.input = "-"});          // stdin, WAV
///   for (auto block = in->next(); !block.empty(); block = in->next()) session.push(block);
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "robodance/units.hpp"

namespace robodance::audio {

/// Raw PCM on a pipe: little-endian 16-bit integers or 32-bit floats, interleaved.
enum class RawEncoding { s16le, f32le };
/// "s16le" / "f32le"; throws Error("raw PCM: unknown encoding 'X' (s16le or f32le)").
RawEncoding parse_raw_encoding(const std::string& name);
const char* to_string(RawEncoding e);

struct RawFormat {
  RawEncoding encoding = RawEncoding::s16le;
  int sample_rate = 44100;  ///< [Hz], 8000..192000
  int channels = 1;         ///< 1..64
};

struct LiveConfig {
  int sample_rate = 44100;         ///< of the delivered mono blocks [Hz] (the paper's fs)
  /// Source frames per device callback / pipe read / ring slot: the grain of
  /// the input latency (512 frames = 11.6 ms at 44.1 kHz, one STFT hop).
  std::size_t block_frames = 512;
  /// No audio for this long ends the stream with Error("NAME: input stopped: ...").
  Seconds timeout_s = 5.0;
  /// Push sources: audio the ring holds between producer and consumer before
  /// an overrun (2 s rides out a slow disk or a learning burst in the consumer).
  Seconds buffer_s = 2.0;
  /// Throws Error("live input: <field> must be ..., got X").
  void validate() const;
};

/// The source as it arrives, before mixing and resampling.
struct LiveFormat {
  std::string name;      ///< for messages: "stdin", "device 'NAME'", the file's path
  std::string kind;      ///< "device", "wav", "raw", "file", "push"
  int sample_rate = 0;   ///< [Hz]
  int channels = 0;
  std::string encoding;  ///< "float", "pcm16", "pcm24", "pcm32", "pcm_u8", "double", "s16le", "f32le"
};

struct LiveStats {
  std::int64_t frames_in = 0;        ///< source frames received (lost ones not counted)
  std::int64_t frames_out = 0;       ///< mono frames delivered at LiveConfig::sample_rate
  std::int64_t overruns = 0;         ///< blocks the producer dropped because the ring was full
  std::int64_t frames_lost = 0;      ///< source frames they held (replaced by silence)
  std::int64_t device_overflows = 0; ///< the device's own "input overflow" reports
};

/// Channel mix (mean) -> NaN and range check -> resampling (libsamplerate
/// SRC_SINC_MEDIUM_QUALITY, skipped when the rates match): the conversion
/// MonoStream does for files, for blocks that arrive one by one. All buffers
/// are allocated in the constructor; push() allocates nothing.
class MonoConverter {
 public:
  /// `name` names the source in errors; blocks are at most max_frames frames.
  MonoConverter(std::string name, int in_rate, int channels, int out_rate, std::size_t max_frames);
  ~MonoConverter();
  MonoConverter(const MonoConverter&) = delete;
  MonoConverter& operator=(const MonoConverter&) = delete;

  /// Converts interleaved frames (size a multiple of channels, at most
  /// max_frames frames). The span is valid until the next call; it may be
  /// empty while the resampler fills. Throws Error("NAME: NaN or infinite
  /// samples at 1.234 s") (time since the stream started), and
  /// Error("NAME: sample values out of range at 1.234 s (up to 1e+30; audio
  /// is within +-1)") beyond kMaxSampleMagnitude.
  std::span<const float> push(std::span<const float> interleaved);
  /// The same for `frames` (<= max_frames) frames of silence (lost audio).
  std::span<const float> push_silence(std::size_t frames);
  /// End of input: what the resampler still holds.
  std::span<const float> flush();
  std::int64_t frames_in() const { return frames_in_; }

 private:
  std::span<const float> resample(std::size_t frames, bool end);
  [[noreturn]] void out_of_range(std::span<const float> interleaved, std::size_t frame) const;

  std::string name_;
  int in_rate_, channels_;
  std::size_t max_frames_;
  std::vector<float> mono_, out_;
  void* src_ = nullptr;  ///< SRC_STATE*; null when the rates match
  double ratio_ = 1.0;
  std::int64_t frames_in_ = 0;
  bool flushed_ = false;
};

/// A live source: next() gives the stream's mono blocks in order.
class LiveSource {
 public:
  virtual ~LiveSource();
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;

  const LiveFormat& format() const { return format_; }
  const LiveConfig& config() const { return cfg_; }
  int sample_rate() const { return cfg_.sample_rate; }
  /// The next mono block at sample_rate() (at most about block_frames long),
  /// waiting for the source at most config().timeout_s; empty once the
  /// stream has ended (and on every later call). The span is valid until the
  /// next call. Throws Error on a timeout, a lost device, a broken stream.
  std::span<const float> next();
  /// Stream time [s] of the next sample next() will deliver.
  Seconds time_s() const { return double(frames_out_) / cfg_.sample_rate; }
  LiveStats stats() const;
  /// Called from next() (the consumer's thread) with a one-line message, e.g.
  /// "stdin: overrun: 46 ms of audio lost (the program fell behind the input)".
  /// Without a handler the message goes to util::warn() (util/warning.hpp).
  void set_warning_handler(std::function<void(const std::string&)> handler) { on_warning_ = std::move(handler); }

 protected:
  LiveSource(LiveFormat format, LiveConfig cfg);
  /// Reads up to block_frames source frames (interleaved, format().channels)
  /// into `interleaved`. Sets `lost_before` to frames of audio lost just
  /// before them (0 normally). Returns the frames read, 0 at the end of the
  /// stream. Waits at most timeout_s; throws Error on failure.
  virtual std::size_t read_source(std::span<float> interleaved, std::int64_t& lost_before) = 0;
  /// Called by next() after every read; counts the source's own reports.
  virtual void add_stats(LiveStats&) const {}
  void warn(const std::string& message) const;

  LiveFormat format_;
  LiveConfig cfg_;

 private:
  std::unique_ptr<MonoConverter> converter_;
  std::vector<float> block_;       ///< one source block (block_frames x channels)
  std::size_t block_frames_ = 0;   ///< frames in block_ not converted yet (held behind silence)
  std::int64_t silence_left_ = 0;  ///< lost frames still to deliver as silence
  std::int64_t frames_out_ = 0;
  std::int64_t overruns_reported_ = 0;
  std::int64_t device_overflows_reported_ = 0;
  std::int64_t frames_lost_ = 0;
  bool ended_ = false;
  std::function<void(const std::string&)> on_warning_;
};

/// The ring a producer thread writes into: a device's callback, a file's
/// player, a test. push() is real-time safe (no lock, no allocation, never
/// waits); push_wait() waits for room instead of dropping (for feeding a file
/// as fast as the consumer goes).
class PushSource : public LiveSource {
 public:
  /// `format` gives the producer's rate and channels (kind "push" unless a subclass says otherwise).
  PushSource(LiveFormat format, LiveConfig cfg = {});
  ~PushSource() override;

  /// Producer: appends interleaved frames (any number; split into slots);
  /// drops what does not fit (an overrun). Real-time safe. Returns false when
  /// something was dropped.
  bool push(std::span<const float> interleaved);
  /// Producer: appends, waiting while the ring is full. Returns false when
  /// the source was closed meanwhile (the rest is not appended).
  bool push_wait(std::span<const float> interleaved);
  /// Producer: the stream ends after what was pushed.
  void close();
  /// Producer: the stream ends with Error(format().name, problem) once the
  /// consumer has taken what was pushed. Not real-time safe (copies the message).
  void fail(const std::string& problem);
  /// Consumer: stop taking audio; a push_wait() waiting returns false.
  void cancel();
  /// Device overflow reports (real-time safe).
  void count_device_overflow() { device_overflows_.fetch_add(1, std::memory_order_relaxed); }

 protected:
  std::size_t read_source(std::span<float> interleaved, std::int64_t& lost_before) override;
  void add_stats(LiveStats& s) const override;
  /// Consumer: asked when nothing arrived for timeout_s; a device answers
  /// why (e.g. "the device stopped delivering audio (disconnected?)").
  virtual std::string stalled_reason() const;
  /// Consumer: asked every 100 ms while the ring is empty; true when the
  /// producer is gone for good (a device whose stream died under it: a JACK
  /// server that ended, a driver that let go), so the wait ends at once with
  /// stalled_reason() instead of after timeout_s of silence.
  virtual bool producer_gone() const { return false; }

 private:
  bool push_slot(const float* frames, std::size_t n, bool wait);

  struct Ring;
  std::unique_ptr<Ring> ring_;
  std::atomic<std::int64_t> device_overflows_{0};
};

/// Reads a pipe (or any fd) as it arrives: a WAV stream (RIFF/RF64 header
/// parsed here, so an unknown data size -- 0 or 0xFFFFFFFF, as ffmpeg and
/// arecord write when streaming -- reads until the end of the pipe; PCM 8,
/// 16, 24, 32 bit, float 32/64, WAVE_FORMAT_EXTENSIBLE) or, with `raw`, raw
/// PCM. `name` names it in errors ("stdin"). Does not own or close the fd.
/// Throws Error("NAME: not a WAV stream (...)"), "unsupported WAV encoding
/// ...", "input stopped: no audio for 5.0 s", "WAV header ended early", ...
std::unique_ptr<LiveSource> open_pipe(int fd, const std::string& name, const std::optional<RawFormat>& raw,
                                      const LiveConfig& cfg = {});

/// Plays a file (anything Decoder reads) into a PushSource from its own
/// thread: block by block at `speed` times real speed (1: real time, as a
/// device would; 0: as fast as the consumer takes it, never dropping).
std::unique_ptr<LiveSource> open_file_at_speed(const std::string& path, double speed, const LiveConfig& cfg = {});

/// A PortAudio capture device: `device` empty for the default input, else an
/// index or (a part of) a name from list_input_devices(). Throws
/// Error("audio input: no capture device ...") or ("audio input: no input
/// device matches 'X' (have: ...)").
std::unique_ptr<LiveSource> open_device(const std::string& device, const LiveConfig& cfg = {});

/// "INDEX: NAME (N channels, R Hz)" for every device with input channels.
std::vector<std::string> list_input_devices();

struct LiveInputOptions {
  /// "" the default device, "-" standard input, an existing file's path (played
  /// at `speed`), else a device index or name.
  std::string input;
  std::optional<RawFormat> raw;  ///< standard input is raw PCM of this format (else WAV)
  double speed = 1.0;            ///< for a file: times real speed (0: as fast as possible)
};
/// Opens what `opt.input` names (see LiveInputOptions). Standard input that
/// is a terminal is refused ("stdin: is a terminal; pipe audio into it").
std::unique_ptr<LiveSource> open_live_input(const LiveInputOptions& opt, const LiveConfig& cfg = {});

}  // namespace robodance::audio
