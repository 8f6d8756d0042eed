#include "riff_check.hpp"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace robodance::audio::detail {

std::size_t pread_all(int fd, std::uint64_t offset, std::span<std::uint8_t> out) {
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::pread(fd, out.data() + done, out.size() - done, off_t(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += std::size_t(n);
  }
  return done;
}

namespace {

using Header = std::array<std::uint8_t, 12>;

std::uint32_t le32(const std::uint8_t* b) {
  return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24;
}

bool is(const std::uint8_t* b, const char* id) { return std::memcmp(b, id, 4) == 0; }

// A chunk id for a message: as text when printable, else in hex.
std::string id_name(const std::uint8_t* b) {
  std::string s = "'";
  for (int k = 0; k < 4; ++k) {
    if (b[k] < 0x20 || b[k] > 0x7e) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%08x", le32(b));
      return hex;
    }
    s += char(b[k]);
  }
  return s + "'";
}

// A chunk's id and size at `at`, or false at the end of the file.
bool read_chunk(const ReadAt& read_at, std::uint64_t at, std::uint8_t (&id_size)[8]) {
  return read_at(at, std::span<std::uint8_t>(id_size, 8)) == 8;
}

// Walking stops after this many chunks or entries: a file made of millions
// of empty chunks costs a pread each, and no real header has so many.
constexpr int kMaxChunks = 100000;

// The entries of the LIST chunk at `list_at`, whose body ends at `end`
// (already clipped to the file).
std::optional<std::string> list_fault(const ReadAt& read_at, std::uint64_t list_at, std::uint64_t end,
                                      std::uint64_t file_size) {
  // The list type (INFO, adtl, ...), then entries of id, size, body, pad.
  std::uint64_t at = list_at + 12;
  for (int n = 0; n < kMaxChunks && at + 8 <= end; ++n) {
    std::uint8_t e[8];
    if (!read_chunk(read_at, at, e)) break;
    // INFO and adtl markers inside a list carry no size; libsndfile skips them.
    if (is(e, "INFO") || is(e, "adtl")) {
      at += 4;
      continue;
    }
    const std::uint64_t size = le32(e + 4);
    if (at + 8 + size > file_size) {
      char msg[240];
      std::snprintf(msg, sizeof msg,
                    "malformed WAV: the LIST chunk at byte %llu has a %s entry of %llu bytes at byte %llu, "
                    "past the end of the file (%llu bytes left)",
                    static_cast<unsigned long long>(list_at), id_name(e).c_str(), static_cast<unsigned long long>(size),
                    static_cast<unsigned long long>(at), static_cast<unsigned long long>(file_size - at - 8));
      return msg;
    }
    at += 8 + size + (size & 1);
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> riff_fault(const ReadAt& read_at, std::uint64_t file_size) {
  Header h{};
  if (read_at(0, h) != h.size() || !(is(h.data(), "RIFF") || is(h.data(), "RF64")) || !is(h.data() + 8, "WAVE"))
    return std::nullopt;
  const bool rf64 = is(h.data(), "RF64");
  std::uint64_t at = 12;
  for (int n = 0; n < kMaxChunks; ++n) {
    std::uint8_t c[8];
    if (!read_chunk(read_at, at, c)) break;
    const std::uint64_t size = le32(c + 4);
    const std::uint64_t end = at + 8 + size;
    if (is(c, "LIST")) {
      if (auto fault = list_fault(read_at, at, std::min(end, file_size), file_size)) return fault;
    }
    // libsndfile reads the chunks after the data too (a LIST often follows
    // it), but stops at a chunk cut by the end of the file; an RF64's data
    // size lives in its ds64 chunk, so its walk ends at the data.
    if ((rf64 && is(c, "data")) || end >= file_size) break;
    at = end + (size & 1);
  }
  return std::nullopt;
}

}  // namespace robodance::audio::detail
