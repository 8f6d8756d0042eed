#include "mpeg_view.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <span>

#include "quiet_stderr.hpp"

namespace robodance::audio::detail {
namespace {
// A frame's length from its header, as mpeg_frames.cpp follows them; the
// offset of frame k of a run is found by walking k headers from its start.
std::uint64_t frame_offset(int fd, std::uint64_t at, std::uint64_t end, std::int64_t k) {
  for (; k > 0 && at + 4 <= end; --k) {
    std::array<std::uint8_t, 4> b{};
    if (pread_all(fd, at, b) != b.size()) return end;
    const std::uint64_t n = mpeg_frame_bytes(b.data());
    if (n == 0) return end;
    at += n;
  }
  return std::min(at, end);
}
}  // namespace

MpegView::MpegView(const std::string& path, const MpegMap& map, const MpegRun& run, std::int64_t from_frame) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) return;
  begin_ = frame_offset(fd_, run.begin, run.end, from_frame);
  end_ = run.end;
  if (begin_ >= end_) return;
  prefix_ = info_frame(map, run.frames - from_frame);
  SF_VIRTUAL_IO io{&MpegView::length, &MpegView::seek, &MpegView::read, &MpegView::write, &MpegView::tell};
  SF_INFO info{};
  QuietStderr quiet;  // libmpg123's notes while it probes
  file_ = sf_open_virtual(&io, SFM_READ, &info, this);
  if (file_ && (info.format & SF_FORMAT_TYPEMASK) != SF_FORMAT_MPEG) {
    sf_close(file_);
    file_ = nullptr;
  }
}

MpegView::~MpegView() {
  if (file_) sf_close(file_);
  if (fd_ >= 0) ::close(fd_);
}

sf_count_t MpegView::length(void* self) {
  const auto* v = static_cast<const MpegView*>(self);
  return sf_count_t(v->prefix_.size() + (v->end_ - v->begin_));
}

sf_count_t MpegView::seek(sf_count_t offset, int whence, void* self) {
  auto* v = static_cast<MpegView*>(self);
  const sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? v->at_ : length(self);
  v->at_ = std::clamp<sf_count_t>(base + offset, 0, length(self));
  return v->at_;
}

sf_count_t MpegView::read(void* out, sf_count_t count, void* self) {
  auto* v = static_cast<MpegView*>(self);
  auto* dst = static_cast<std::uint8_t*>(out);
  sf_count_t done = 0;
  const sf_count_t prefix = sf_count_t(v->prefix_.size());
  if (v->at_ < prefix) {
    const sf_count_t n = std::min(count, prefix - v->at_);
    std::memcpy(dst, v->prefix_.data() + v->at_, std::size_t(n));
    done += n;
    v->at_ += n;
  }
  if (done < count && v->at_ < length(self)) {
    const std::uint64_t from = v->begin_ + std::uint64_t(v->at_ - prefix);
    const std::size_t want = std::size_t(std::min<std::uint64_t>(std::uint64_t(count - done), v->end_ - from));
    const std::size_t n = pread_all(v->fd_, from, std::span(dst + done, want));
    done += sf_count_t(n);
    v->at_ += sf_count_t(n);
  }
  return done;
}

sf_count_t MpegView::tell(void* self) { return static_cast<const MpegView*>(self)->at_; }

}  // namespace robodance::audio::detail
