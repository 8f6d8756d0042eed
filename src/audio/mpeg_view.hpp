// One run of an MP3's frames (mpeg_frames.hpp) opened by libsndfile on its
// own, as if it were the whole file: how decoding resumes after damage at a
// frame whose place in the song is known. Internal to the audio library.
#pragma once
#include <sndfile.h>

#include <cstdint>
#include <string>
#include <vector>

#include "mpeg_frames.hpp"

namespace robodance::audio::detail {

class MpegView {
 public:
  /// Frames [from_frame, run.end) of `run` (from_frame counted from the
  /// run's first, 0-based) of the file at `path`, behind an Info frame that
  /// gives their count. file() is null when libsndfile will not open it.
  MpegView(const std::string& path, const MpegMap& map, const MpegRun& run, std::int64_t from_frame);
  ~MpegView();
  MpegView(const MpegView&) = delete;
  MpegView& operator=(const MpegView&) = delete;

  SNDFILE* file() const { return file_; }

 private:
  static sf_count_t length(void* self);
  static sf_count_t seek(sf_count_t offset, int whence, void* self);
  static sf_count_t read(void* out, sf_count_t count, void* self);
  static sf_count_t write(const void*, sf_count_t, void*) { return 0; }
  static sf_count_t tell(void* self);

  int fd_ = -1;
  std::vector<std::uint8_t> prefix_;  // the Info frame
  std::uint64_t begin_ = 0, end_ = 0;
  sf_count_t at_ = 0;
  SNDFILE* file_ = nullptr;
};

}  // namespace robodance::audio::detail
