#include "mpeg_frames.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>

namespace robodance::audio::detail {
namespace {

// ID3v2 tags stacked in front of the audio (a re-tagged file); more is junk.
constexpr int kMaxId3Tags = 4;
// libmpg123 takes the first frame header it finds; junk before it is rare and short.
constexpr std::uint64_t kSyncSearchBytes = 4096;
// Headers in a row that make a stretch after damage whole frames again: one
// could be chance in random bytes (1 in 2^11 positions look like a sync),
// three of one stream chained by their lengths are not.
constexpr int kResumeChain = 3;
// libmpg123's own delay, trimmed with the encoder's when a LAME tag gives it.
constexpr std::int64_t kDecoderDelay = 529;
// Bytes read at a time while following the headers.
constexpr std::size_t kWindowBytes = 1 << 20;

struct Header {
  int version = 0;  // 3 MPEG-1, 2 MPEG-2, 0 MPEG-2.5
  int layer = 0;    // 1, 2, 3
  int rate = 0;
  int bytes = 0;    // the whole frame
  int samples = 0;  // per channel
  bool mono = false;
  bool same_stream(const Header& o) const { return version == o.version && layer == o.layer && rate == o.rate; }
};

// kbit/s by [MPEG-1 ? 0 : 1][layer - 1][index - 1]
constexpr int kBitrates[2][3][14] = {
    {{32, 64, 96, 128, 160, 192, 224, 256, 288, 320, 352, 384, 416, 448},
     {32, 48, 56, 64, 80, 96, 112, 128, 160, 192, 224, 256, 320, 384},
     {32, 40, 48, 56, 64, 80, 96, 112, 128, 160, 192, 224, 256, 320}},
    {{32, 48, 56, 64, 80, 96, 112, 128, 144, 160, 176, 192, 224, 256},
     {8, 16, 24, 32, 40, 48, 56, 64, 80, 96, 112, 128, 144, 160},
     {8, 16, 24, 32, 40, 48, 56, 64, 80, 96, 112, 128, 144, 160}}};
constexpr int kRates[3] = {44100, 48000, 32000};  // MPEG-1; halved for MPEG-2, quartered for 2.5

// A frame header with a bit rate from the table (free format, index 0, has
// no length to follow).
std::optional<Header> parse(const std::uint8_t* b) {
  if (b[0] != 0xFF || (b[1] & 0xE0) != 0xE0) return std::nullopt;
  Header h;
  h.version = (b[1] >> 3) & 3;
  h.layer = 4 - ((b[1] >> 1) & 3);
  const int bitrate_index = b[2] >> 4, rate_index = (b[2] >> 2) & 3;
  if (h.version == 1 || h.layer == 4 || bitrate_index == 0 || bitrate_index == 15 || rate_index == 3)
    return std::nullopt;
  h.rate = kRates[rate_index] >> (h.version == 3 ? 0 : h.version == 2 ? 1 : 2);
  const bool mpeg1 = h.version == 3;
  const int kbps = kBitrates[mpeg1 ? 0 : 1][h.layer - 1][bitrate_index - 1];
  const int padding = (b[2] >> 1) & 1;
  if (h.layer == 1) {
    h.samples = 384;
    h.bytes = (12 * kbps * 1000 / h.rate + padding) * 4;
  } else {
    h.samples = h.layer == 3 && !mpeg1 ? 576 : 1152;
    h.bytes = h.samples / 8 * kbps * 1000 / h.rate + padding;
  }
  h.mono = (b[3] >> 6) == 3;
  return h;
}

// The shortest frame this stream can have: its lowest bit rate, unpadded.
int smallest_frame_bytes(const Header& h) {
  const bool mpeg1 = h.version == 3;
  const int kbps = kBitrates[mpeg1 ? 0 : 1][h.layer - 1][0];
  return h.layer == 1 ? 12 * kbps * 1000 / h.rate * 4 : h.samples / 8 * kbps * 1000 / h.rate;
}

std::uint32_t be32(const std::uint8_t* b) {
  return std::uint32_t(b[0]) << 24 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[2]) << 8 | std::uint32_t(b[3]);
}

// Where the tag of a Layer III Xing/Info frame sits: after the side information.
std::size_t xing_offset(const Header& h) {
  const bool mpeg1 = h.version == 3;
  return 4 + (mpeg1 ? (h.mono ? 17 : 32) : (h.mono ? 9 : 17));
}

// The file's bytes through a window, read as the headers are followed.
class Bytes {
 public:
  Bytes(const ReadAt& read_at, std::uint64_t size) : read_at_(read_at), size_(size) {}
  std::uint64_t size() const { return size_; }
  // n bytes at offset, or nullptr past the end
  const std::uint8_t* at(std::uint64_t offset, std::size_t n) {
    if (offset + n > size_) return nullptr;
    if (offset < start_ || offset + n > start_ + have_) {
      buffer_.resize(kWindowBytes);
      start_ = offset;
      have_ = read_at_(offset, buffer_);
      if (have_ < n) return nullptr;
    }
    return buffer_.data() + (offset - start_);
  }
  std::optional<Header> header(std::uint64_t offset) {
    const std::uint8_t* b = at(offset, 4);
    return b ? parse(b) : std::nullopt;
  }

 private:
  const ReadAt& read_at_;
  std::uint64_t size_;
  std::vector<std::uint8_t> buffer_;
  std::uint64_t start_ = 0;
  std::size_t have_ = 0;
};

std::uint64_t after_id3v2(Bytes& bytes) {
  std::uint64_t start = 0;
  for (int k = 0; k < kMaxId3Tags; ++k) {
    const std::uint8_t* id3 = bytes.at(start, 10);
    if (!id3 || std::memcmp(id3, "ID3", 3) != 0) break;
    // the size is "syncsafe": 7 bits a byte, the footer (flag 0x10) 10 bytes more
    const std::uint64_t size = std::uint64_t(id3[6] & 0x7F) << 21 | std::uint64_t(id3[7] & 0x7F) << 14 |
                               std::uint64_t(id3[8] & 0x7F) << 7 | std::uint64_t(id3[9] & 0x7F);
    start += 10 + size + ((id3[5] & 0x10) ? 10 : 0);
  }
  return start;
}

// Whole frames of `stream` start at offset: kResumeChain headers chained by
// their lengths, or fewer that end the file exactly.
bool frames_start_at(Bytes& bytes, std::uint64_t offset, const Header& stream) {
  for (int k = 0; k < kResumeChain; ++k) {
    if (offset == bytes.size() && k > 0) return true;
    const auto h = bytes.header(offset);
    if (!h || !h->same_stream(stream)) return false;
    offset += std::uint64_t(h->bytes);
  }
  return true;
}

struct InfoTag {
  std::optional<std::int64_t> frames;  // of audio, the tag's own frame not counted
  std::optional<std::uint64_t> bytes;  // of the file from the tag's frame on
  std::int64_t lame_delay = 0;         // the encoder's delay from a LAME extension
};

// A Xing/Info frame's counts and the LAME extension's encoder delay (LAME,
// and FFmpeg's "Lavc", write one after the Xing fields).
std::optional<InfoTag> info_tag(Bytes& bytes, std::uint64_t offset, const Header& h) {
  const std::size_t x = xing_offset(h);
  const std::uint8_t* f = bytes.at(offset, std::size_t(h.bytes));
  if (!f || std::size_t(h.bytes) < x + 8) return std::nullopt;
  if (std::memcmp(f + x, "Xing", 4) != 0 && std::memcmp(f + x, "Info", 4) != 0) return std::nullopt;
  InfoTag tag;
  const std::uint32_t flags = be32(f + x + 4);
  std::size_t at = x + 8;
  if (flags & 1) {
    tag.frames = be32(f + at);
    at += 4;
  }
  if (flags & 2) {
    tag.bytes = be32(f + at);
    at += 4;
  }
  at += (flags & 4 ? 100 : 0) + (flags & 8 ? 4 : 0);
  // as libmpg123 reads it: an extension whose first byte is not 0; a 9-byte
  // encoder name, 12 bytes, then the delay and the padding in 12 bits each
  if (at + 24 <= std::size_t(h.bytes) && f[at] != 0)
    tag.lame_delay = std::int64_t(f[at + 21]) << 4 | std::int64_t(f[at + 22] >> 4);
  return tag;
}

// The first frame header after the ID3v2 tags, where libmpg123 looks for a
// length tag; nullopt when none is near the start.
std::optional<std::uint64_t> first_header(Bytes& bytes) {
  const std::uint64_t start = after_id3v2(bytes);
  for (std::uint64_t o = start; o < start + kSyncSearchBytes && o < bytes.size(); ++o)
    if (bytes.header(o)) return o;
  return std::nullopt;
}

}  // namespace

bool mpeg_length_is_exact(const ReadAt& read_at, std::uint64_t file_size) {
  Bytes bytes(read_at, file_size);
  const auto o = first_header(bytes);
  if (!o) return false;
  const Header h = *bytes.header(*o);
  if (const auto tag = info_tag(bytes, *o, h)) return tag->frames.has_value();
  const std::uint8_t* vbri = bytes.at(*o + 4 + 32, 4);  // Fraunhofer's tag, after 32 bytes whatever the stream
  return vbri && std::memcmp(vbri, "VBRI", 4) == 0;
}

std::optional<MpegMap> mpeg_map(const ReadAt& read_at, std::uint64_t file_size) {
  Bytes bytes(read_at, file_size);
  std::uint64_t o = after_id3v2(bytes);
  const std::uint64_t search_end = o + kSyncSearchBytes;
  std::optional<Header> first;
  std::optional<InfoTag> tag;
  // The first frame: whole frames after it, or a length tag (damage right
  // after the tag still leaves the tag's word on the timeline).
  for (; o < search_end && o < file_size; ++o) {
    if (!(first = bytes.header(o))) continue;
    if ((tag = info_tag(bytes, o, *first)) || frames_start_at(bytes, o, *first)) break;
  }
  if (!first || o >= search_end || o >= file_size) return std::nullopt;
  // Layer III alone: libmpg123 reads a length tag (which the views need,
  // info_frame) only there. Layers I and II keep the decoder's old resync.
  if (first->layer != 3) return std::nullopt;

  MpegMap map;
  map.samples_per_frame = first->samples;
  map.sample_rate = first->rate;
  std::memcpy(map.header.data(), bytes.at(o, 4), 4);
  const std::uint64_t tag_at = o;
  if (tag) {
    // libmpg123's gapless trim: its decoder's delay whenever the tag counts
    // the frames, and the encoder's from a LAME extension.
    if (tag->frames) map.start_trim = kDecoderDelay + tag->lame_delay;
    o += std::uint64_t(first->bytes);  // a tag, not audio
  }

  std::vector<std::uint64_t> hole_bytes;
  std::int64_t good_frames = 0;
  std::uint64_t good_bytes = 0;
  MpegRun run{o, o, 0, 0};
  for (;;) {
    if (const auto h = bytes.header(o); h && h->same_stream(*first) && o + std::uint64_t(h->bytes) <= file_size) {
      ++run.frames;
      o += std::uint64_t(h->bytes);
      good_bytes += std::uint64_t(h->bytes);
      continue;
    }
    run.end = o;
    if (run.frames > 0) map.runs.push_back(run);
    good_frames += run.frames;
    // Past the last whole frame: the end, a tail tag (ID3v1, APE), or damage
    // with whole frames after it.
    std::uint64_t q = o + 1;
    while (q < file_size && !frames_start_at(bytes, q, *first)) ++q;
    if (q >= file_size) break;
    hole_bytes.push_back(q - o);
    run = MpegRun{q, q, 0, 0};
    o = q;
  }
  if (map.runs.empty()) return std::nullopt;

  // How many frames each hole took: its size over the mean frame's (bytes
  // written over, the usual damage). A tag's count of all the frames says
  // more: what it counts beyond that is shared out by the holes' sizes when
  // the file is as long as the tag says, and is left at the end when the
  // file is shorter (cut, which is common, or bytes lost in the middle,
  // which cannot be told from it).
  std::vector<double> missing(hole_bytes.size());
  const double mean_frame_bytes = double(good_bytes) / double(std::max<std::int64_t>(good_frames, 1));
  double estimated = 0;
  for (std::size_t k = 0; k < hole_bytes.size(); ++k) estimated += missing[k] = double(hole_bytes[k]) / mean_frame_bytes;
  if (tag && tag->frames && estimated > 0) {
    const double counted = double(*tag->frames - good_frames);
    const bool whole = tag->bytes && std::int64_t(*tag->bytes) - std::int64_t(map.runs.back().end - tag_at) <
                                         std::int64_t(mean_frame_bytes);
    // The tag's word where the bytes bear it out: a tag that was itself
    // damaged (or is simply wrong) can count many more frames, or fewer
    // than were found.
    const bool plausible = counted >= estimated / 2 - 2 && counted <= estimated * 2 + 2;
    if (plausible && (counted < estimated || whole))
      for (double& m : missing) m *= counted / estimated;
  }
  // A hole holds no more frames than its bytes could: a tag's count is the
  // file's word, not proof (a damaged one can claim 2^32 frames).
  const double fewest_bytes = double(smallest_frame_bytes(*first));
  for (std::size_t k = 0; k < hole_bytes.size(); ++k)
    missing[k] = std::min(missing[k], std::ceil(double(hole_bytes[k]) / fewest_bytes));
  // cumulative rounding, so that the holes add up to the rounded sum
  double sum = 0;
  std::int64_t placed = 0, next = map.runs.front().frames;
  for (std::size_t k = 1; k < map.runs.size(); ++k) {
    sum += missing[k - 1];
    const std::int64_t upto = std::llround(sum);
    map.runs[k].first_frame = next + (upto - placed);
    placed = upto;
    next = map.runs[k].first_frame + map.runs[k].frames;
  }
  return map;
}

std::uint64_t mpeg_frame_bytes(const std::uint8_t* header) {
  const auto h = parse(header);
  return h ? std::uint64_t(h->bytes) : 0;
}

std::vector<std::uint8_t> info_frame(const MpegMap& map, std::int64_t frames) {
  std::array<std::uint8_t, 4> b = map.header;
  b[1] |= 1;     // no CRC after the header
  b[2] &= 0xFD;  // no padding byte
  // the lowest bit rate of the table whose frame holds the tag
  std::optional<Header> h;
  for (int index = 1; index <= 14; ++index) {
    b[2] = std::uint8_t((b[2] & 0x0F) | (index << 4));
    h = parse(b.data());
    if (h && std::size_t(h->bytes) >= xing_offset(*h) + 12) break;
  }
  std::vector<std::uint8_t> out(std::size_t(h->bytes), 0);
  std::copy(b.begin(), b.end(), out.begin());
  const std::size_t x = xing_offset(*h);
  std::memcpy(out.data() + x, "Info", 4);
  const std::uint32_t fields[2] = {1, std::uint32_t(frames)};  // flags: the frame count alone
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 4; ++i) out[x + 4 + std::size_t(4 * k + i)] = std::uint8_t(fields[k] >> (24 - 8 * i));
  return out;
}

}  // namespace robodance::audio::detail
