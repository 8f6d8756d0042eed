#include "pipe_head.hpp"

#include <sndfile.h>

#include <array>
#include <cstdio>
#include <string_view>

#include "av_decoder.hpp"
#include "quiet_stderr.hpp"
#include "robodance/error.hpp"

namespace robodance::audio::detail {
namespace {

// The containers libsndfile reads most, by their first bytes: a pipe that
// starts as one is read whole and judged whole, as a file is. Its first MiB
// alone may hold no audio (a FLAC's cover picture, an MP3's ID3 tag, a WAV's
// JUNK chunk) or a chunk running past it (which riff_check would call a fault).
bool starts_as_libsndfile_audio(const std::string& partial) {
  std::array<unsigned char, 4> b{};
  std::FILE* f = std::fopen(partial.c_str(), "rb");
  if (!f) return false;
  const std::size_t got = std::fread(b.data(), 1, b.size(), f);
  std::fclose(f);
  if (got < b.size()) return false;
  const std::string_view magic(reinterpret_cast<const char*>(b.data()), b.size());
  for (std::string_view m : {"RIFF", "RIFX", "RF64", "BW64", "FORM", "fLaC", "OggS", ".snd", "dns.", "caff", "riff"})
    if (magic == m) return true;
  if (magic.starts_with("ID3")) return true;
  // an MPEG audio frame's sync (11 bits) with a layer that is not "reserved"
  return b[0] == 0xFF && (b[1] & 0xE0) == 0xE0 && ((b[1] >> 1) & 3) != 0;
}

}  // namespace

// Whether the start of a pipe is audio: an input no decoder reads is refused
// after its first MiB, not after 4 GiB.
void check_pipe_head(const std::string& partial, const std::string& name) {
  if (starts_as_libsndfile_audio(partial) || av_recognises(partial)) return;
  SF_INFO sfi{};
  SNDFILE* f = nullptr;
  std::string reason;
  {
    QuietStderr quiet;
    f = sf_open(partial.c_str(), SFM_READ, &sfi);
    if (!f) reason = sf_strerror(nullptr);
  }
  if (f) {
    sf_close(f);
    return;
  }
  throw Error(name, "not an audio file libsndfile can read (" + reason + ")");
}

}  // namespace robodance::audio::detail
