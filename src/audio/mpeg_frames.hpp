// Where an MP3's frames are, found by following their headers through the
// bytes. libmpg123 counts only the frames it can decode, so a stretch of
// damaged bytes vanishes from its timeline and every beat after it comes
// early; the runs of whole frames on either side of the damage, and how many
// frames the damage took, put the rest back at its time. Internal to the
// audio library.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "riff_check.hpp"

namespace robodance::audio::detail {

/// Frames that follow one another header to header, with no damage between.
struct MpegRun {
  std::uint64_t begin = 0, end = 0;  ///< bytes [begin, end) of the file
  std::int64_t first_frame = 0;      ///< its first frame's place in the song, damaged frames counted
  std::int64_t frames = 0;
};

struct MpegMap {
  std::vector<MpegRun> runs;        ///< in file order; more than one when damage parts them
  int samples_per_frame = 0;        ///< 1152, or 576 (MPEG-2 Layer III), or 384 (Layer I)
  int sample_rate = 0;
  /// What libmpg123 trims from the start of the file (gapless decoding):
  /// its decoder's 529 samples when a Xing/Info tag counts the frames, and
  /// the encoder's delay when a LAME extension follows; 0 without a count.
  std::int64_t start_trim = 0;
  std::array<std::uint8_t, 4> header{};  ///< the first frame's (the tag's, when there is one), for info_frame()
};

/// True when the first MPEG audio frame of the file (after any ID3v2 tags)
/// holds a Xing/Info tag with a frame count, or a VBRI tag: libmpg123 then
/// takes the length from it. Without one it divides the file's size by the
/// first frame's bit rate, which for a variable bit rate is off by a factor
/// of two or more either way; only an exact length tells a damaged or cut
/// MP3 from one that is simply that short.
bool mpeg_length_is_exact(const ReadAt& read_at, std::uint64_t file_size);

/// The frames of an MPEG-1/2/2.5 Layer III file of `file_size` bytes (after
/// its ID3v2 tags, its Xing/Info frame left out). A stretch with no frame
/// header is damage when whole frames of the same stream follow it (three
/// headers in a row); how many frames it took comes from its size over the
/// mean frame's, or from the Xing/Info frame count where the bytes bear that
/// out. nullopt when the file is not one this can follow (no header, free
/// format, Layer I or II).
std::optional<MpegMap> mpeg_map(const ReadAt& read_at, std::uint64_t file_size);

/// The length in bytes of the frame whose 4-byte header this is; 0 when it
/// is not one (or free format).
std::uint64_t mpeg_frame_bytes(const std::uint8_t* header);

/// An MPEG frame that holds only an Info tag saying `frames`: put before a
/// run's bytes, it gives libmpg123 the run's exact length (without it,
/// libsndfile stops at a guess from the size and the first bit rate).
std::vector<std::uint8_t> info_frame(const MpegMap& map, std::int64_t frames);

}  // namespace robodance::audio::detail
