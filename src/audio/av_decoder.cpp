#include "audio/av_decoder.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/dict.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
#include <libavutil/mathematics.h>
#include <libswresample/swresample.h>
}

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <new>
#include <optional>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"

namespace robodance::audio::detail {
namespace {
namespace fs = std::filesystem;

// The containers FFmpeg may read for us, by AVInputFormat::name (FFmpeg 5.1's
// spelling): audio or video containers libsndfile cannot read, each with a
// signature its probe checks (a box/EBML/GUID header, or for the raw streams
// aac/ac3/eac3/dts several frames in sync), so a file that merely happens to
// parse is not taken for music. Off the list: libsndfile's own formats (wav,
// flac, mp3, aiff, caf, w64, ...), and FFmpeg's text, image and playlist
// demuxers, which would turn anything into "audio" or open other files.
constexpr std::array<std::string_view, 15> kAllowedDemuxers = {
    "mov,mp4,m4a,3gp,3g2,mj2",  // M4A (AAC, ALAC), MP4/MOV video
    "matroska,webm",            // MKA/MKV/WebM (Opus, Vorbis, AAC, ...)
    "asf",                      // WMA, WMV
    "aac",                      // ADTS AAC
    "ac3", "eac3", "dts",       // raw Dolby / DTS streams
    "wv", "ape", "tta",         // WavPack, Monkey's Audio, True Audio
    "amr",                      // 3GPP AMR ("#!AMR" magic)
    "flv",                      // Flash video
    "ogg",                      // the Ogg libsndfile refuses (Speex, a Theora video's audio)
    "avi", "mpegts",            // a video's audio: AVI (RIFF AVI), MPEG-TS/M2TS (sync bytes every packet)
};

// Below half the top score a probe is a guess (an ADTS probe that saw one or
// two frames, a match by extension only): a wrong guess decodes noise.
constexpr int kMinProbeScore = AVPROBE_SCORE_MAX / 2;

// A decoder that has rejected this many packets in a row (about 23 s of AAC
// at 44.1 kHz) is reading something that is not its codec: stop rather than
// grind through a large file of garbage.
constexpr int kMaxFailuresInARow = 1000;

// A rejected packet or frame is replaced by silence only up to this long:
// its duration field is as suspect as its data.
constexpr int kMaxGapSeconds = 1;

// A demuxer that skipped damaged bytes resumes at a later timestamp. A jump
// beyond the jitter of container timestamps (Matroska rounds them to the
// millisecond) is a hole, filled with silence up to a minute; a longer jump
// is more likely a garbage timestamp than a minute of lost audio.
constexpr double kMinTimestampGapS = 0.1;
constexpr int kMaxTimestampGapSeconds = 60;

// FFmpeg logs to stderr by default; the library's messages are its own
// one-line errors and warnings. The level is process-wide, so set it once.
void silence_ffmpeg_log() {
  static const bool silenced = [] {
    av_log_set_level(AV_LOG_QUIET);
    return true;
  }();
  (void)silenced;
}

std::string av_error_text(int err) {
  std::array<char, AV_ERROR_MAX_STRING_SIZE> text{};
  av_strerror(err, text.data(), text.size());
  return text.data();
}

// unique_ptr deleters for FFmpeg's free(T**) functions.
template <auto Free>
struct Freer {
  template <typename T>
  void operator()(T* p) const {
    Free(&p);
  }
};

bool allowed_demuxer(std::string_view name) {
  return std::find(kAllowedDemuxers.begin(), kAllowedDemuxers.end(), name) != kAllowedDemuxers.end();
}

// WebM is Matroska with DocType "webm"; FFmpeg reads both with one demuxer
// and keeps the DocType to itself, so look for the EBML DocType element
// (ID 0x4282, a size in EBML's variable-length form, the text) in the header.
bool is_webm(std::span<const std::uint8_t> head) {
  for (std::size_t i = 0; i + 3 < head.size(); ++i) {
    if (head[i] != 0x42 || head[i + 1] != 0x82) continue;
    const std::uint8_t first = head[i + 2];
    int length = 1;
    while (length <= 8 && !(first & (0x80 >> (length - 1)))) ++length;
    if (length > 8) return false;
    std::uint64_t size = first & (0xFF >> length);
    for (int k = 1; k < length && i + 2 + k < head.size(); ++k) size = (size << 8) | head[i + 2 + k];
    const std::size_t text = i + 2 + length;
    return size == 4 && text + 4 <= head.size() && std::memcmp(&head[text], "webm", 4) == 0;
  }
  return false;
}

// By its size, not avio_size: FFmpeg gives a pipe's size as 0 too.
bool empty_regular_file(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) && fs::file_size(path, ec) == 0 && !ec;
}

// "file:" so that a name with a colon is a path, never a protocol (http:, concat:).
int open_io(const std::string& open_path, AVIOContext** io) {
  return avio_open2(io, ("file:" + open_path).c_str(), AVIO_FLAG_READ, nullptr, nullptr);
}

struct Probe {
  const AVInputFormat* format = nullptr;
  int score = -1;
  bool taken() const { return format && score >= kMinProbeScore && allowed_demuxer(format->name); }
};

Probe probe_io(AVIOContext* io) {
  Probe p;
  // No file name: a name's extension alone can lift a probe to half the top
  // score (behind a large ID3 tag), and the answer should not depend on
  // whether the caller opens the path or a /proc/self/fd/N.
  p.score = av_probe_input_buffer2(io, &p.format, "", nullptr, 0, 0);
  return p;
}

std::string short_format_name(std::string_view demuxer, bool webm) {
  if (demuxer == "mov,mp4,m4a,3gp,3g2,mj2") return "m4a";
  if (demuxer == "matroska,webm") return webm ? "webm" : "matroska";
  return std::string(demuxer);
}

}  // namespace

struct AvDecoder::Impl {
  std::string name;
  // Declared before fmt so that it outlives it: fmt reads through it.
  std::unique_ptr<AVIOContext, Freer<avio_closep>> io;
  std::unique_ptr<AVFormatContext, Freer<avformat_close_input>> fmt;
  std::unique_ptr<AVCodecContext, Freer<avcodec_free_context>> codec;
  std::unique_ptr<SwrContext, Freer<swr_free>> swr;
  std::unique_ptr<AVPacket, Freer<av_packet_free>> packet{av_packet_alloc()};
  std::unique_ptr<AVFrame, Freer<av_frame_free>> frame{av_frame_alloc()};
  AVStream* stream = nullptr;

  std::string format, encoding;
  int rate = 0, channels = 0;
  std::int64_t frames = 0;

  // What swr converts from: reconfigured when a frame differs (a stream that
  // changes its layout or sample format midway).
  AVChannelLayout swr_layout{};
  int swr_format = AV_SAMPLE_FMT_NONE, swr_rate = 0;

  // Converted samples not yet handed out, from pending[taken].
  std::vector<float> pending;
  std::size_t taken = 0;

  int damaged = 0, failures_in_a_row = 0;
  int largest_frame = 0;  // decoded frames per packet, where the codec does not say
  std::int64_t produced = 0;               // frames converted or silenced so far
  std::optional<std::int64_t> ts_origin;   // the stream's timestamp of frame 0, in frames
  std::int64_t silenced = 0;
  bool flushed = false, finished = false;
  // The container counts the stream's frames exactly (MP4's sample-rate time
  // base), so what decodes past that count, up to a codec frame, is the
  // encoder's padding of its last frame (FFmpeg 5.1 does not trim it).
  bool trim_to_length = false;

  Impl(const std::string& open_path, std::string display_name);
  ~Impl() { av_channel_layout_uninit(&swr_layout); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  [[noreturn]] void fail(const std::string& problem) const { throw Error(name, problem); }
  [[noreturn]] void unreadable(const std::string& why) const {
    fail("not an audio file FFmpeg can read (" + why + ")");
  }

  const AVInputFormat* probe(const std::string& open_path);
  bool peek_webm();
  void open_container(const std::string& open_path, const AVInputFormat* input_format);
  void open_stream();
  void open_codec(const AVCodec* decoder);
  std::int64_t estimate_frames() const;

  std::size_t take(std::span<float> out);
  std::size_t ready_frames();
  void refill();
  void feed();
  void fill_silence(std::int64_t n, std::int64_t max_frames);
  void fill_timestamp_gap(const AVFrame& f);
  void note_failure();
  bool convert(const AVFrame& f);
  bool configure_swr(const AVFrame& f);
  void append(const std::uint8_t* const* in, int in_samples);
};

AvDecoder::Impl::Impl(const std::string& open_path, std::string display_name) : name(std::move(display_name)) {
  silence_ffmpeg_log();
  if (!packet || !frame) throw std::bad_alloc();
  const AVInputFormat* input_format = probe(open_path);
  const bool webm = std::string_view(input_format->name) == "matroska,webm" && peek_webm();
  open_container(open_path, input_format);
  format = short_format_name(input_format->name, webm);
  open_stream();
  frames = estimate_frames();
  trim_to_length = stream->duration > 0 && av_cmp_q(stream->time_base, AVRational{1, rate}) == 0;
}

// Probes before any demuxer parses the file, so that one off the list never
// runs on it (a playlist demuxer would open the files it names).
const AVInputFormat* AvDecoder::Impl::probe(const std::string& open_path) {
  AVIOContext* raw = nullptr;
  const int opened = open_io(open_path, &raw);
  if (opened < 0) fail("cannot open (" + av_error_text(opened) + ")");
  io.reset(raw);
  if (empty_regular_file(open_path)) fail("empty file");
  const Probe p = probe_io(io.get());
  if (p.score < 0 || !p.format) unreadable(av_error_text(p.score < 0 ? p.score : AVERROR_INVALIDDATA));
  if (!p.taken()) unreadable("probed as " + std::string(p.format->name) + ", score " + std::to_string(p.score));
  return p.format;
}

bool AvDecoder::Impl::peek_webm() {
  std::array<std::uint8_t, 64> head{};
  const int got = avio_read(io.get(), head.data(), int(head.size()));
  // The probe left its bytes buffered: this seek goes back within them.
  if (avio_seek(io.get(), 0, SEEK_SET) != 0) unreadable("cannot seek back to the start");
  return got > 0 && is_webm(std::span(head.data(), std::size_t(got)));
}

void AvDecoder::Impl::open_container(const std::string& open_path, const AVInputFormat* input_format) {
  AVFormatContext* raw = avformat_alloc_context();
  if (!raw) throw std::bad_alloc();
  raw->pb = io.get();  // our own I/O: avformat_close_input leaves it to io
  AVDictionary* options = nullptr;
  // A container that refers to other files (MOV references, Matroska
  // linking) may open local files only, never a URL.
  av_dict_set(&options, "protocol_whitelist", "file", 0);
  const int opened = avformat_open_input(&raw, open_path.c_str(), input_format, &options);
  av_dict_free(&options);
  if (opened < 0) unreadable(av_error_text(opened));  // avformat_open_input freed raw
  fmt.reset(raw);
  const int found = avformat_find_stream_info(fmt.get(), nullptr);
  if (found < 0) unreadable(av_error_text(found));
}

void AvDecoder::Impl::open_stream() {
  const AVCodec* decoder = nullptr;
  const int best = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_AUDIO, -1, -1, &decoder, 0);
  if (best == AVERROR_DECODER_NOT_FOUND) {
    const int any = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_AUDIO, -1, -1, nullptr, 0);
    const AVCodecID id = any >= 0 ? fmt->streams[any]->codecpar->codec_id : AV_CODEC_ID_NONE;
    fail("no decoder for " + std::string(avcodec_get_name(id)));
  }
  if (best < 0) fail("no audio stream");
  stream = fmt->streams[best];
  // The demuxer then skips the video and other streams' packets instead of reading them for us.
  for (unsigned i = 0; i < fmt->nb_streams; ++i)
    if (fmt->streams[i] != stream) fmt->streams[i]->discard = AVDISCARD_ALL;
  encoding = avcodec_get_name(stream->codecpar->codec_id);
  open_codec(decoder);
}

void AvDecoder::Impl::open_codec(const AVCodec* decoder) {
  codec.reset(avcodec_alloc_context3(decoder));
  if (!codec) throw std::bad_alloc();
  int r = avcodec_parameters_to_context(codec.get(), stream->codecpar);
  // The CLI decodes one file per core already (--jobs); decoder threads would oversubscribe.
  codec->thread_count = 1;
  // Lets the decoder time the container's skip samples (encoder delay) right.
  codec->pkt_timebase = stream->time_base;
  if (r >= 0) r = avcodec_open2(codec.get(), decoder, nullptr);
  if (r < 0) fail("cannot start the " + encoding + " decoder (" + av_error_text(r) + ")");
  rate = codec->sample_rate;
  channels = codec->ch_layout.nb_channels;
  if (rate < kMinSampleRate || rate > kMaxSampleRate)
    fail("sample rate " + std::to_string(rate) + " Hz is outside " + std::to_string(kMinSampleRate / 1000) + ".." +
         std::to_string(kMaxSampleRate / 1000) + " kHz");
  if (channels < 1) fail("no channels");
}

std::int64_t AvDecoder::Impl::estimate_frames() const {
  std::int64_t n = 0;
  if (stream->duration > 0) n = av_rescale_q(stream->duration, stream->time_base, {1, rate});
  else if (fmt->duration > 0) n = av_rescale(fmt->duration, rate, AV_TIME_BASE);
  return std::max<std::int64_t>(n, 0);  // av_rescale's INT64_MIN on overflow of a garbage duration
}

std::size_t AvDecoder::Impl::take(std::span<float> out) {
  const std::size_t ch = std::size_t(channels);
  const std::size_t want = out.size() / ch;
  std::size_t done = 0;
  while (done < want) {
    if (ready_frames() == 0) {
      // Keeps a held-back tail (ready_frames) at the front for the next refill.
      pending.erase(pending.begin(), pending.begin() + std::ptrdiff_t(taken));
      taken = 0;
      refill();
      if (ready_frames() == 0) break;
    }
    const std::size_t n = std::min(want - done, ready_frames());
    std::copy_n(pending.begin() + std::ptrdiff_t(taken), n * ch, out.begin() + std::ptrdiff_t(done * ch));
    taken += n * ch;
    done += n;
  }
  return done;
}

// Frames of pending that may be handed out: all but what runs past the
// stated length, held until the end says whether it is padding (dropped)
// or the length was wrong (more than a codec frame past it: all handed out).
std::size_t AvDecoder::Impl::ready_frames() {
  const std::size_t ch = std::size_t(channels);
  const std::int64_t over = produced - frames;
  if (trim_to_length && over > std::int64_t(std::max(codec->frame_size, largest_frame))) trim_to_length = false;
  if (trim_to_length && over > 0 && finished) {
    pending.resize(pending.size() - std::size_t(over) * ch);
    produced = frames;
    trim_to_length = false;
  }
  const std::size_t held = trim_to_length && over > 0 ? std::size_t(over) : 0;
  return (pending.size() - taken) / ch - held;
}

// Decodes until pending holds samples or the stream is done.
void AvDecoder::Impl::refill() {
  while (ready_frames() == 0 && !finished) {
    const int r = avcodec_receive_frame(codec.get(), frame.get());
    if (r == AVERROR(EAGAIN)) {
      if (flushed) finished = true;  // cannot happen after the flush; would loop for ever if it did
      else feed();
    } else if (r == AVERROR_EOF) {
      finished = true;
      if (swr) append(nullptr, 0);  // what a resampler (a midway rate change) still holds
    } else if (r < 0) {
      note_failure();
    } else {
      fill_timestamp_gap(*frame);
      if (convert(*frame)) {
        failures_in_a_row = 0;
      } else {
        fill_silence(av_rescale(frame->nb_samples, rate, std::max(frame->sample_rate, 1)), kMaxGapSeconds * rate);
        note_failure();
      }
      av_frame_unref(frame.get());
    }
  }
}

// Sends the decoder the next packet of the stream, or the flush at the end.
void AvDecoder::Impl::feed() {
  while (!flushed && !finished && ready_frames() == 0) {
    const int r = av_read_frame(fmt.get(), packet.get());
    if (r < 0) {
      // A read error ends the stream as EOF would (the demuxer cannot resync), but it is damage.
      if (r != AVERROR_EOF) ++damaged;
      avcodec_send_packet(codec.get(), nullptr);  // the decoder's last frames are not lost
      flushed = true;
      return;
    }
    // An empty packet would be taken for the flush, ending the stream early.
    if (packet->stream_index != stream->index || packet->size == 0) {
      av_packet_unref(packet.get());
      continue;
    }
    const int sent = avcodec_send_packet(codec.get(), packet.get());
    if (sent >= 0) {
      av_packet_unref(packet.get());
      return;
    }
    if (packet->duration > 0)
      fill_silence(av_rescale_q(packet->duration, stream->time_base, {1, rate}), kMaxGapSeconds * rate);
    av_packet_unref(packet.get());
    note_failure();
  }
}

// In place of audio that could not be decoded, so that what follows keeps its time.
void AvDecoder::Impl::fill_silence(std::int64_t n, std::int64_t max_frames) {
  if (n <= 0 || n > max_frames) return;
  pending.resize(pending.size() + std::size_t(n) * std::size_t(channels), 0.0f);
  silenced += n;
  produced += n;
}

void AvDecoder::Impl::fill_timestamp_gap(const AVFrame& f) {
  if (f.best_effort_timestamp == AV_NOPTS_VALUE) return;
  const std::int64_t at = av_rescale_q(f.best_effort_timestamp, stream->time_base, {1, rate});
  if (!ts_origin) {
    ts_origin = at - produced;
    return;
  }
  const std::int64_t gap = at - *ts_origin - produced;
  if (std::abs(double(gap)) <= kMinTimestampGapS * rate) return;
  if (gap > 0 && gap <= std::int64_t(kMaxTimestampGapSeconds) * rate) {
    ++damaged;
    fill_silence(gap, gap);
    return;
  }
  // A jump back, or too far ahead to be a hole: timed from here on.
  if (gap > 0) ++damaged;
  *ts_origin += gap;
}

void AvDecoder::Impl::note_failure() {
  ++damaged;
  if (++failures_in_a_row >= kMaxFailuresInARow) finished = true;
}

bool AvDecoder::Impl::convert(const AVFrame& f) {
  if (f.nb_samples <= 0) return true;
  largest_frame = std::max(largest_frame, f.nb_samples);
  if (!configure_swr(f)) return false;
  // Concealed by the decoder: it has audio, of doubtful truth.
  if ((f.flags & AV_FRAME_FLAG_CORRUPT) || f.decode_error_flags) ++damaged;
  append(f.extended_data, f.nb_samples);
  return true;
}

// Converts to packed float in the channel count announced at the start,
// remixing (and resampling) only a frame that departs from it midway.
bool AvDecoder::Impl::configure_swr(const AVFrame& f) {
  const bool same = f.format == swr_format && f.sample_rate == swr_rate &&
                    av_channel_layout_compare(&f.ch_layout, &swr_layout) == 0;
  if (swr && same) return true;
  swr.reset();
  AVChannelLayout in{}, out{};
  if (av_channel_layout_copy(&in, &f.ch_layout) < 0) return false;
  // The same layout on both sides when the count is unchanged, so that swr
  // copies the channels instead of remixing.
  if (in.nb_channels == channels) av_channel_layout_copy(&out, &in);
  else av_channel_layout_default(&out, channels);
  SwrContext* raw = nullptr;
  // swr_alloc_set_opts2 takes non-const layouts in FFmpeg 5.1.
  int r = swr_alloc_set_opts2(&raw, &out, AV_SAMPLE_FMT_FLT, rate, &in, AVSampleFormat(f.format), f.sample_rate, 0,
                              nullptr);
  av_channel_layout_uninit(&out);
  if (r >= 0) r = swr_init(raw);
  if (r < 0) {
    swr_free(&raw);
    av_channel_layout_uninit(&in);
    return false;
  }
  swr.reset(raw);
  av_channel_layout_uninit(&swr_layout);
  swr_layout = in;
  swr_format = f.format;
  swr_rate = f.sample_rate;
  return true;
}

void AvDecoder::Impl::append(const std::uint8_t* const* in, int in_samples) {
  const int room = swr_get_out_samples(swr.get(), in_samples);
  if (room <= 0) return;
  const std::size_t at = pending.size();
  pending.resize(at + std::size_t(room) * channels);
  std::uint8_t* out[] = {reinterpret_cast<std::uint8_t*>(pending.data() + at)};
  const int got = swr_convert(swr.get(), out, room, const_cast<const std::uint8_t**>(in), in_samples);
  pending.resize(at + std::size_t(std::max(got, 0)) * channels);
  produced += std::max(got, 0);
}

AvDecoder::AvDecoder(const std::string& open_path, const std::string& name)
    : impl_(std::make_unique<Impl>(open_path, name)) {}
AvDecoder::~AvDecoder() = default;

int AvDecoder::sample_rate() const { return impl_->rate; }
int AvDecoder::channels() const { return impl_->channels; }
std::int64_t AvDecoder::frames() const { return impl_->frames; }
std::string AvDecoder::format() const { return impl_->format; }
std::string AvDecoder::encoding() const { return impl_->encoding; }
std::size_t AvDecoder::read(std::span<float> interleaved) { return impl_->take(interleaved); }
int AvDecoder::damaged_packets() const { return impl_->damaged; }
bool AvDecoder::length_is_known() const {
  return impl_->frames > 0 && impl_->fmt->duration_estimation_method != AVFMT_DURATION_FROM_BITRATE;
}
int AvDecoder::codec_frame_frames() const { return std::max(impl_->codec->frame_size, impl_->largest_frame); }
std::int64_t AvDecoder::silenced_frames() const { return impl_->silenced; }

bool av_recognises(const std::string& open_path) {
  silence_ffmpeg_log();
  AVIOContext* raw = nullptr;
  if (open_io(open_path, &raw) < 0) return false;
  const std::unique_ptr<AVIOContext, Freer<avio_closep>> io(raw);
  return probe_io(io.get()).taken();
}

}  // namespace robodance::audio::detail
