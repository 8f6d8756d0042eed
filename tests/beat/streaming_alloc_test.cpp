// The streaming objects' push paths allocate nothing once running, as their
// headers promise (a live stream pushes hops on a deadline, and an
// allocation there can wait on a lock another thread holds). Every
// allocation on the test's thread is counted: operator new always, and in a
// build without AddressSanitizer malloc itself (so the C libraries' and
// Eigen's allocations count too; FFTW, libsamplerate and libsndfile allocate
// with malloc).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/audio/synth.hpp"
#include "robodance/beat/davies.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/beat/onset.hpp"
#include "robodance/beat/stft.hpp"
#include "support/test_support.hpp"

// AddressSanitizer owns malloc (glibc's beneath it crashes): operator new is
// counted alone. ThreadSanitizer owns malloc and, in clang's static runtime,
// operator new too (a second definition fails to link): nothing is counted
// and the tests skip.
#if defined(__SANITIZE_THREAD__)
#define ROBODANCE_COUNT_NOTHING 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define ROBODANCE_COUNT_NOTHING 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(ROBODANCE_COUNT_NOTHING)
#define ROBODANCE_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROBODANCE_COUNT_MALLOC 0
#endif
#endif
#ifndef ROBODANCE_COUNT_MALLOC
#define ROBODANCE_COUNT_MALLOC 1
#endif

namespace {
thread_local bool t_counting = false;
thread_local long t_allocations = 0;
[[maybe_unused]] inline void count() {  // unused under ThreadSanitizer
  if (t_counting) ++t_allocations;
}
}  // namespace

#if ROBODANCE_COUNT_MALLOC
// glibc's own entry points, so the counting versions can forward to them.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) noexcept {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) noexcept {
  count();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) noexcept {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) noexcept {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) noexcept {
  count();
  *p = __libc_memalign(a, n);
  return *p ? 0 : ENOMEM;
}
void free(void* p) noexcept { __libc_free(p); }
}
// operator new goes through malloc (counted there).
#elif !defined(ROBODANCE_COUNT_NOTHING)
void* operator new(std::size_t n) {
  count();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  count();
  if (void* p = std::aligned_alloc(std::size_t(a), (n + std::size_t(a) - 1) / std::size_t(a) * std::size_t(a))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return ::operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif

namespace robodance {
namespace {

class StreamingAllocations : public ::testing::Test {
 protected:
  void SetUp() override {
#ifdef ROBODANCE_COUNT_NOTHING
    GTEST_SKIP() << "ThreadSanitizer owns malloc and operator new: no allocation can be counted";
#endif
  }
};

// The allocations `f` makes on this thread.
template <class F>
long allocations(F&& f) {
  t_allocations = 0;
  t_counting = true;
  f();
  t_counting = false;
  return t_allocations;
}

// 20 s of the synthesised loop (drums, bass, chords; a tempo step at 10 s) at 44.1 kHz.
const std::vector<float>& music() {
  static const std::vector<float> x = [] {
    audio::SynthConfig c;
    c.bpm = 100;
    c.duration_s = 20.0;
    c.step_bpm = 130;
    c.step_s = 10.0;
    return audio::synth_track(c).samples;
  }();
  return x;
}

// Pushes music() hop by hop through `push`: the first `warm_s` seconds
// uncounted, the rest counted. Returns the counted allocations.
template <class Push>
long pushes(int hop, Push push, double warm_s = 5.0) {
  const auto& x = music();
  const std::size_t warm = std::size_t(warm_s * 44100) / std::size_t(hop) * std::size_t(hop);
  std::size_t i = 0;
  for (; i + std::size_t(hop) <= warm; i += std::size_t(hop)) push(std::span<const float>(x.data() + i, std::size_t(hop)));
  return allocations([&] {
    for (; i + std::size_t(hop) <= x.size(); i += std::size_t(hop)) push(std::span<const float>(x.data() + i, std::size_t(hop)));
  });
}

TEST_F(StreamingAllocations, TheCounterSeesAnAllocation) {
  EXPECT_GE(allocations([] { auto p = std::make_unique<std::vector<int>>(100); }), 1);
#if ROBODANCE_COUNT_MALLOC
  EXPECT_GE(allocations([] { std::free(std::malloc(64)); }), 1);
#endif
}

TEST_F(StreamingAllocations, StftAndOnset) {
  beat::Stft stft;
  beat::ComplexDomainOnset onset;
  float sum = 0.0f;
  EXPECT_EQ(pushes(512, [&](std::span<const float> h) { sum += onset.push(stft.push(h)); }), 0);
  EXPECT_GT(sum, 0.0f);
}

TEST_F(StreamingAllocations, DaviesTracker) {
  beat::DaviesTracker t;
  std::size_t beats = 0;
  EXPECT_EQ(pushes(512, [&](std::span<const float> h) { beats += t.push_audio(h).size(); }), 0);
  EXPECT_GT(beats, 10u);
  beat::DaviesTracker odf;
  EXPECT_EQ(allocations([&] {
              for (int k = 0; k < 2000; ++k) beats += odf.push_odf(k % 43 == 0 ? 1.0f : 0.01f).size();
            }),
            0);
}

TEST_F(StreamingAllocations, MultifeatureOnsetAfterReserve) {
  const beat::MultifeatureConfig cfg;
  beat::MultifeatureOnset onset(cfg);
  onset.reserve(std::size_t(20.0 * cfg.frame_rate_hz()) + 16);
  EXPECT_EQ(pushes(cfg.hop, [&](std::span<const float> h) { onset.push(h); }), 0);
  EXPECT_GT(onset.features().frames(), 1000u);
}

// Blocks of any length, as a decoder gives them, cut into hops (HopCutter).
TEST_F(StreamingAllocations, MultifeatureOnsetPushSamplesInOddBlocks) {
  const beat::MultifeatureConfig cfg;
  beat::MultifeatureOnset onset(cfg);
  onset.reserve(std::size_t(20.0 * cfg.frame_rate_hz()) + 16);
  EXPECT_EQ(pushes(1000, [&](std::span<const float> block) { onset.push_samples(block); }), 0);
  EXPECT_GT(onset.features().frames(), 1000u);
}

TEST_F(StreamingAllocations, LearnedPieces) {
  const auto net = beat::BeatNetwork::load_default_causal();
  beat::LogSpectrogram spec;
  beat::BeatNetworkStream stream(net);
  beat::BeatDbnFilter filter;
  float act = 0.0f;
  EXPECT_EQ(pushes(spec.config().hop,
                   [&](std::span<const float> h) {
                     const auto out = stream.push(spec.push(h));
                     filter.push(out.beat);
                     act += out.beat;
                   }),
            0);
  EXPECT_GT(act, 0.0f);
  EXPECT_GT(filter.bpm(), 0.0);
}

TEST_F(StreamingAllocations, LearnedTracker) {
  beat::LearnedTracker t(beat::BeatNetwork::load_default_causal());
  std::size_t beats = 0;
  EXPECT_EQ(pushes(t.hop(), [&](std::span<const float> h) { beats += t.push_audio(h).size(); }), 0);
  EXPECT_GT(beats, 10u);
}

TEST_F(StreamingAllocations, MonoConverter) {
  for (int rate : {44100, 48000}) {
    audio::MonoConverter c("test", rate, 2, 44100, 512);
    std::vector<float> block(2 * 512, 0.25f);
    for (int k = 0; k < 20; ++k) c.push(block);
    std::size_t out = 0;
    EXPECT_EQ(allocations([&] {
                for (int k = 0; k < 2000; ++k) out += c.push(block).size() + c.push_silence(100).size();
              }),
              0)
        << rate;
    EXPECT_GT(out, 0u);
  }
}

TEST_F(StreamingAllocations, PushSourcePush) {
  audio::PushSource src({"test", "push", 44100, 2, "float"}, audio::LiveConfig{.buffer_s = 1.0});
  std::vector<float> block(2 * 512, 0.1f);
  src.push(block);
  std::size_t dropped = 0;
  EXPECT_EQ(allocations([&] {
              for (int k = 0; k < 200; ++k) dropped += !src.push(block);  // fills the ring, then overruns
            }),
            0);
  EXPECT_GT(dropped, 0u);
  src.set_warning_handler([](const std::string&) {});
}

TEST_F(StreamingAllocations, MonoStreamNext) {
  test::TempDir dir;
  for (int rate : {44100, 48000}) {
    const std::string path = dir.file("music" + std::to_string(rate) + ".wav");
    audio::write_wav(path, music(), rate, 1, false);  // the same samples, read at another rate
    audio::MonoStream s(path, {.sample_rate = 44100, .block_frames = 1024});
    std::size_t frames = 0;
    for (int k = 0; k < 20; ++k) frames += s.next().size();
    EXPECT_EQ(allocations([&] {
                for (auto b = s.next(); !b.empty(); b = s.next()) frames += b.size();
              }),
              0)
        << rate;
    EXPECT_NEAR(double(frames), double(music().size()) * 44100 / rate, 2.0) << rate;
  }
}

}  // namespace
}  // namespace robodance
