// FFmpeg's decoders for the audio libsndfile cannot read: M4A (AAC, ALAC),
// WebM/Matroska, WMA, AC-3 and the like, and the audio track of a video. The
// Decoder falls back to it when libsndfile does not recognise a file.
// Internal to the audio library: its users see only the Decoder.
//
// Only an allow-list of containers is taken, each probed with a strong
// signature, so that text or random bytes never come out as "audio" (a
// silent wrong answer); the formats libsndfile reads (WAV, FLAC, MP3, AIFF,
// ...) are not on it, libsndfile's reading of them being the one the Decoder
// promises. FFmpeg's log stays off the terminal.
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace robodance::audio::detail {

/// One audio stream of a file (the best one, as FFmpeg ranks them), decoded
/// to interleaved float at the stream's own rate and channel count. Several
/// may run at once in different threads.
class AvDecoder {
 public:
  /// open_path: what to open (a path; /proc/self/fd/N of an anonymous temp
  /// file works). name: what messages call the file (the user's path, "stdin").
  /// Throws robodance::Error(name, problem), problem one of
  ///   "cannot open (<reason>)", "empty file",
  ///   "not an audio file FFmpeg can read (<FFmpeg's reason>)",
  ///   "not an audio file FFmpeg can read (probed as <demuxer>, score N)"
  ///   (a container off the allow-list, or a weak match), "no audio stream",
  ///   "no decoder for <codec>", "cannot start the <codec> decoder (<reason>)",
  ///   "sample rate N Hz is outside 8..192 kHz", "no channels".
  AvDecoder(const std::string& open_path, const std::string& name);
  ~AvDecoder();
  AvDecoder(const AvDecoder&) = delete;
  AvDecoder& operator=(const AvDecoder&) = delete;

  int sample_rate() const;  ///< [Hz], within kMinSampleRate..kMaxSampleRate
  int channels() const;     ///< >= 1; the count of the stream's first frames, kept for the whole file
  /// Per channel, from the stream's or the container's duration; 0 when the
  /// file does not say. An estimate but for M4A, whose exact length read()
  /// keeps to: up to a codec frame decoded past it is the encoder's padding
  /// of the last frame, which FFmpeg 5.1 does not trim (more than a frame
  /// past it means the length was wrong, and all of it is read).
  /// WebM/Matroska round to their timestamps; raw streams (ADTS, AC-3) are
  /// guessed from the bit rate.
  std::int64_t frames() const;
  /// The container: "m4a" (the MP4/QuickTime family, video included),
  /// "webm", "matroska", "asf" (WMA/WMV), "aac" (ADTS), "ac3", "eac3", "dts",
  /// "wv", "ape", "tta", "amr", "flv", "ogg", "avi", "mpegts".
  std::string format() const;
  /// FFmpeg's codec name: "aac", "alac", "opus", "vorbis", "wmav2", "ac3", ...
  std::string encoding() const;

  /// Reads up to interleaved.size() / channels() frames of interleaved float
  /// (full scale +-1; NaN/inf passed on as decoded). Returns the frames read,
  /// 0 at the end (and for a span shorter than one frame). Throws nothing but
  /// std::bad_alloc: damage is skipped and counted (damaged_packets()), a
  /// rejected packet whose duration the container gives coming out as that
  /// much silence so that later audio keeps its time.
  std::size_t read(std::span<float> interleaved);

  /// Packets the decoder rejected, frames it flagged as concealed, and a read
  /// error that ended the stream early: for the warning the caller prints.
  int damaged_packets() const;
  /// Whether frames() is the container's or the stream's own duration, not
  /// FFmpeg's guess from the bit rate (a raw ADTS or AC-3 stream's).
  bool length_is_known() const;
  /// The codec's frames per packet (AAC 1024, AC-3 1536), or where it does
  /// not say (WMA) the most one packet has decoded to so far: an encoder may
  /// drop or pad up to about one at the end. 0 before any is decoded.
  int codec_frame_frames() const;
  /// The frames of silence read() handed out for rejected packets, so that
  /// the caller can tell how much of the length is not the file's audio
  /// (a file whose every packet is garbage reads as silence of its length).
  std::int64_t silenced_frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether the start of the file probes as a container AvDecoder takes (the
/// allow-list, a strong match), without parsing it: what the Decoder asks
/// before falling back to FFmpeg, and of the first MiB of a pipe.
bool av_recognises(const std::string& open_path);

}  // namespace robodance::audio::detail
