// Whether the length libsndfile gives for an MP3 is the file's or a guess.
// libmpg123 takes it from the Xing/Info (LAME and most encoders) or VBRI
// (Fraunhofer) tag in the first frame when there is one; without, it divides
// the file's size by the first frame's bitrate, which for a variable bitrate
// is off by a factor of two or more either way. Only an exact length tells a
// damaged or cut MP3 from one that is simply that short. Internal to the
// audio library.
#pragma once
#include <cstdint>

#include "riff_check.hpp"

namespace robodance::audio::detail {

/// True when the first MPEG audio frame of the file (after any ID3v2 tags)
/// holds a Xing/Info tag with a frame count, or a VBRI tag.
bool mpeg_length_is_exact(const ReadAt& read_at, std::uint64_t file_size);

}  // namespace robodance::audio::detail
