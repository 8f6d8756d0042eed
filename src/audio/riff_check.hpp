// A look at a RIFF/WAVE file's chunk sizes before libsndfile parses it.
// libsndfile 1.2 (Debian 12's, and upstream's up to 1.2.2: its issue #1118)
// can loop for ever inside sf_open on a WAV whose LIST chunk holds an entry
// with a size near 2^32: the 32-bit sum of its position and size wraps, the
// parser seeks backwards and reads the same chunks again. A 182-byte file
// found by fuzz/ hung `robodance beats`. Internal to the audio library.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

namespace robodance::audio::detail {

/// Reads up to out.size() bytes at a byte offset, as pread does; returns how
/// many it read (fewer only at the end of the file).
using ReadAt = std::function<std::size_t(std::uint64_t offset, std::span<std::uint8_t> out)>;

/// A ReadAt on an open descriptor: pread until out is full, the end of the
/// file or an error (EINTR retried).
std::size_t pread_all(int fd, std::uint64_t offset, std::span<std::uint8_t> out);

/// What is wrong with the chunk layout of a RIFF/WAVE file of `file_size`
/// bytes; nullopt when it is not RIFF/WAVE or nothing is wrong. Only sizes
/// that cannot be true of any file are faults: a LIST entry that runs past
/// the end of the file. A data chunk cut short by the end of the file is a
/// truncated file, which the decoder reads and warns about, not a fault.
std::optional<std::string> riff_fault(const ReadAt& read_at, std::uint64_t file_size);

}  // namespace robodance::audio::detail
