#include "mpeg_check.hpp"

#include <array>
#include <cstring>

namespace robodance::audio::detail {
namespace {

// libmpg123 takes the first frame header it finds; junk before it is rare and
// short. Further than this, the answer is "a guess", the safe one.
constexpr std::size_t kSyncSearchBytes = 4096;
// The tag and its flags end within the first 44 bytes of the frame.
constexpr std::size_t kTagBytes = 64;
// ID3v2 tags stacked in front of the audio (a re-tagged file); more is junk.
constexpr int kMaxId3Tags = 4;

bool frame_header(const std::uint8_t* b) {
  return b[0] == 0xFF && (b[1] & 0xE0) == 0xE0 &&  // sync
         ((b[1] >> 3) & 3) != 1 &&                 // MPEG version (1 is reserved)
         ((b[1] >> 1) & 3) != 0 &&                 // layer (0 is reserved)
         (b[2] >> 4) != 15 &&                      // bitrate index
         ((b[2] >> 2) & 3) != 3;                   // sample rate index
}

std::uint32_t be32(const std::uint8_t* b) {
  return std::uint32_t(b[0]) << 24 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[2]) << 8 | std::uint32_t(b[3]);
}

}  // namespace

bool mpeg_length_is_exact(const ReadAt& read_at, std::uint64_t file_size) {
  std::uint64_t start = 0;
  for (int k = 0; k < kMaxId3Tags; ++k) {
    std::array<std::uint8_t, 10> id3{};
    if (read_at(start, id3) != id3.size() || std::memcmp(id3.data(), "ID3", 3) != 0) break;
    // the size is "syncsafe": 7 bits a byte, the footer (flag 0x10) 10 bytes more
    const std::uint64_t size = std::uint64_t(id3[6] & 0x7F) << 21 | std::uint64_t(id3[7] & 0x7F) << 14 |
                               std::uint64_t(id3[8] & 0x7F) << 7 | std::uint64_t(id3[9] & 0x7F);
    start += 10 + size + ((id3[5] & 0x10) ? 10 : 0);
    if (start >= file_size) return false;
  }
  std::array<std::uint8_t, kSyncSearchBytes + kTagBytes> buf{};
  const std::size_t got = read_at(start, buf);
  for (std::size_t at = 0; at + kTagBytes <= got && at < kSyncSearchBytes; ++at) {
    const std::uint8_t* f = buf.data() + at;
    if (!frame_header(f)) continue;
    const bool mpeg1 = ((f[1] >> 3) & 3) == 3;
    const bool mono = (f[3] >> 6) == 3;
    // the Xing tag follows the side information, whose size these two give
    const std::uint8_t* xing = f + 4 + (mpeg1 ? (mono ? 17 : 32) : (mono ? 9 : 17));
    if (std::memcmp(xing, "Xing", 4) == 0 || std::memcmp(xing, "Info", 4) == 0) return (be32(xing + 4) & 1) != 0;
    return std::memcmp(f + 4 + 32, "VBRI", 4) == 0;
  }
  return false;
}

}  // namespace robodance::audio::detail
