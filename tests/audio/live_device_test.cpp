// Tests for src/audio/live_device.cpp against a real capture device that
// can be made to disappear: a private JACK server (tests/support/
// jack_device.hpp) with a metronome playing into it, killed under the
// running stream. Skipped, saying why, where jackd2 is not installed.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <future>
#include <memory>
#include <thread>
#include <vector>

#include "robodance/audio/live_input.hpp"
#include "robodance/error.hpp"
#include "support/jack_device.hpp"

namespace {
using robodance::Error;
using robodance::test::JackDevice;
namespace audio = robodance::audio;
using Clock = std::chrono::steady_clock;

#define ROBODANCE_REQUIRE_JACK() \
  if (auto why_ = JackDevice::unavailable()) GTEST_SKIP() << *why_

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Runs f on a thread of its own. A call that does not return within
// timeout_s is the failure itself (a hang): it is reported and the process
// ends, since the objects f uses cannot be destroyed under it.
void must_return(const std::function<void()>& f, double timeout_s, const char* what) {
  auto done = std::make_shared<std::promise<void>>();
  auto returned = done->get_future();
  std::thread([f, done] {
    f();
    done->set_value();
  }).detach();
  if (returned.wait_for(std::chrono::duration<double>(timeout_s)) == std::future_status::ready) return;
  std::fprintf(stderr, "FAILED: %s did not return within %.0f s (a hang)\n", what, timeout_s);
  std::fflush(stderr);
  std::_Exit(1);
}

// Stream times [s] of the clicks in `block` (a rise above `level` after at
// least 100 ms below it), appended to `clicks`.
void find_clicks(std::span<const float> block, double t0_s, int rate, std::vector<double>& clicks,
                 double& last_loud_s) {
  constexpr float level = 0.3f;
  for (std::size_t i = 0; i < block.size(); ++i) {
    if (std::fabs(block[i]) < level) continue;
    const double t = t0_s + double(i) / rate;
    if (t - last_loud_s > 0.1) clicks.push_back(t);
    last_loud_s = t;
  }
}

audio::LiveConfig config() {
  audio::LiveConfig cfg;
  // Far above how soon a lost device must be reported (the test asserts
  // less), and above any stall a loaded machine gives a live stream.
  cfg.timeout_s = 30.0;
  return cfg;
}

// The device captures for real: jack_metro's clicks arrive, one period
// (60 * 44100 / 120 = 22050 frames) apart in stream time.
TEST(JackDevice, CapturesTheMetronomeAtItsPeriod) {
  ROBODANCE_REQUIRE_JACK();
  JackDevice jack(120.0);
  auto src = audio::open_device(JackDevice::kDevice, config());
  src->set_warning_handler([](const std::string&) {});  // an overrun while connecting is not the point here
  EXPECT_EQ(src->format().name, "device 'system'");
  EXPECT_EQ(src->format().kind, "device");
  EXPECT_EQ(src->format().sample_rate, 44100);
  ASSERT_TRUE(jack.connect_metronome()) << "PortAudio's ports did not appear on the JACK server";
  std::vector<double> clicks;
  double last_loud_s = -1.0;
  while (clicks.size() < 12 && src->time_s() < 60.0) {
    const double t0 = src->time_s();
    const auto block = src->next();
    ASSERT_FALSE(block.empty());
    find_clicks(block, t0, src->sample_rate(), clicks, last_loud_s);
  }
  ASSERT_GE(clicks.size(), 12u) << "no metronome in 60 s of captured audio";
  // The first click may be cut by the connection. A JACK server that is
  // not real-time skips a late client for a cycle or more (512 frames each,
  // reported as an input overflow) on a loaded machine or under ASan, which
  // shortens that one interval; most are exact to the frame.
  std::vector<double> gaps;
  for (std::size_t i = 2; i < clicks.size(); ++i) gaps.push_back(clicks[i] - clicks[i - 1]);
  const auto exact = std::count_if(gaps.begin(), gaps.end(), [](double g) { return std::fabs(g - 0.5) < 0.001; });
  EXPECT_GE(2 * exact, std::ptrdiff_t(gaps.size())) << "device overflows: " << src->stats().device_overflows;
  std::sort(gaps.begin(), gaps.end());
  EXPECT_NEAR(gaps[gaps.size() / 2], 0.5, 0.001);
}

// The server dies under the running stream: the audio already captured is
// delivered, then one error naming the device -- at once, not after the
// input timeout -- and closing the source returns.
TEST(JackDevice, AKilledServerIsReportedAtOnceAndTheSourceCloses) {
  ROBODANCE_REQUIRE_JACK();
  JackDevice jack(120.0);
  auto src = audio::open_device(JackDevice::kDevice, config());
  src->set_warning_handler([](const std::string&) {});
  ASSERT_TRUE(jack.connect_metronome());
  std::vector<double> clicks;
  double last_loud_s = -1.0;
  while (clicks.size() < 2 && src->time_s() < 60.0) {
    const double t0 = src->time_s();
    const auto block = src->next();
    ASSERT_FALSE(block.empty());
    find_clicks(block, t0, src->sample_rate(), clicks, last_loud_s);
  }
  ASSERT_GE(clicks.size(), 2u) << "no metronome in 60 s of captured audio";

  jack.kill();
  const auto killed = Clock::now();
  std::string error;
  must_return(
      [&] {
        try {
          while (!src->next().empty()) {
          }
          error = "(the stream ended without an error)";
        } catch (const Error& e) {
          error = e.what();
        }
      },
      120.0, "next() after the device was lost");
  const double took_s = since(killed);
  EXPECT_EQ(error, "device 'system': the device stopped delivering audio (disconnected?)");
  // Seen as a loss (the stream polled every 100 ms), not as 30 s of silence.
  EXPECT_LT(took_s, 10.0);
  EXPECT_THROW((void)src->next(), Error) << "a lost device stays lost";
  must_return([&] { src.reset(); }, 60.0, "closing the lost device");
}

}  // namespace
