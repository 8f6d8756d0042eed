/// \file test_support.hpp
/// What every test may need: a private temp folder, the shared development
/// material (or a skip that says why), synthesised signals with known beats.
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace robodance::test {

/// A fresh folder under the system temp dir, removed with the object.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// The message of the robodance::Error that f throws, "" when it throws
/// none (any other exception escapes, failing the test).
std::string error_of(const std::function<void()>& f);

/// ../shared beside the checkout, or nullopt when a user's clone has none.
std::optional<std::filesystem::path> shared_dir();

/// Skips the current test with a message when ../shared is absent.
#define ROBODANCE_REQUIRE_SHARED(sub)                                                          \
  auto shared_opt_ = ::robodance::test::shared_dir();                                          \
  if (!shared_opt_ || !std::filesystem::exists(*shared_opt_ / (sub)))                          \
    GTEST_SKIP() << "../shared/" << (sub) << " is absent (a user's clone has no ../shared)";  \
  const std::filesystem::path shared_path_ = *shared_opt_ / (sub)

/// A click track: a decaying 1.5 kHz burst (10 ms) on every beat, beats at
/// first_beat_s + k * 60/bpm. `accent_every` > 0 makes every Nth click louder.
std::vector<float> click_track(double bpm, double duration_s, int sample_rate = 44100,
                               double first_beat_s = 0.5, int accent_every = 0);
/// Drum pattern: kick on beats 1 and 3, snare on 2 and 4, closed hi-hat on
/// eighths, with light noise. Known beat grid as click_track.
std::vector<float> drum_pattern(double bpm, double duration_s, int sample_rate = 44100,
                                double first_beat_s = 0.5, int beats_per_bar = 4, unsigned seed = 7);
/// The known beat times of the signals above.
std::vector<double> beat_grid(double bpm, double duration_s, double first_beat_s = 0.5);

/// The F-measure of mir_eval (precision/recall with one match per beat,
/// within +-tol_s).
double beat_f_measure(const std::vector<double>& reference, const std::vector<double>& estimate, double tol_s = 0.07);
/// How many of `points` lie within +-tol_s of some time in `targets` (a
/// target may serve several points, unlike the F-measure's matching).
std::size_t count_near(const std::vector<double>& points, const std::vector<double>& targets, double tol_s = 0.07);

/// Runs a shell command, returns exit status and captures stdout/stderr.
struct CommandResult {
  int status = -1;
  std::string out, err;
};
CommandResult run_command(const std::string& cmd);

}  // namespace robodance::test
