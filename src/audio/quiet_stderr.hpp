// Keeps a library's own chatter off the terminal while it runs (ALSA probing
// absent cards as PortAudio starts, libmpg123's notes while libsndfile probes
// a file that is not MP3, and its complaints about damaged frames): the user
// gets robodance's one-line message instead. Internal to the audio library.
#pragma once
#include <mutex>

namespace robodance::audio::detail {

/// Points fd 2 at /dev/null, or at `into` (a file the caller owns and reads
/// afterwards, to learn what the library said), for its lifetime.
/// Process-wide, so one at a time (a static mutex): two overlapping ones could
/// otherwise restore each other's /dev/null. Whatever any thread writes to
/// stderr meanwhile goes there too: hold it only around the library call.
class QuietStderr {
 public:
  explicit QuietStderr(int into = -1);
  ~QuietStderr();
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  std::unique_lock<std::mutex> lock_;
  int saved_ = -1;
};

}  // namespace robodance::audio::detail
