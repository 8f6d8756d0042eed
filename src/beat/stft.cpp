#include "robodance/beat/stft.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <string>

#include "fftw_planner.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

std::mutex& detail::fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

struct Stft::Impl {
  StftConfig cfg;
  std::vector<float> window;
  std::vector<float> ring;      // the last `frame` samples, oldest first
  float* in = nullptr;          // FFTW-aligned
  fftwf_complex* out = nullptr;
  fftwf_plan plan = nullptr;
  std::vector<std::complex<float>> spectrum;

  explicit Impl(StftConfig c) : cfg(c) {
    constexpr util::Checks require{"stft"};
    require(cfg.frame >= 2 && cfg.frame % 2 == 0, "frame", "even and >= 2", cfg.frame);
    require(cfg.hop >= 1 && cfg.hop <= cfg.frame, "hop", "in 1..frame", cfg.hop);
    require(cfg.sample_rate >= 1, "sample rate", "positive", cfg.sample_rate);
    window.resize(cfg.frame);
    // Periodic Hann: overlap-adds to a constant at hop = frame/2.
    for (int n = 0; n < cfg.frame; ++n)
      window[n] = float(0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * n / cfg.frame));
    ring.assign(cfg.frame, 0.0f);
    spectrum.resize(cfg.bins());
    std::lock_guard lock(detail::fftw_planner_mutex());
    in = fftwf_alloc_real(cfg.frame);
    out = fftwf_alloc_complex(cfg.bins());
    plan = fftwf_plan_dft_r2c_1d(cfg.frame, in, out, FFTW_ESTIMATE);
  }
  ~Impl() {
    std::lock_guard lock(detail::fftw_planner_mutex());
    fftwf_destroy_plan(plan);
    fftwf_free(in);
    fftwf_free(out);
  }
};

Stft::Stft(StftConfig cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Stft::~Stft() = default;
Stft::Stft(Stft&&) noexcept = default;
Stft& Stft::operator=(Stft&&) noexcept = default;

const StftConfig& Stft::config() const { return impl_->cfg; }

void Stft::reset() { std::fill(impl_->ring.begin(), impl_->ring.end(), 0.0f); }

std::span<const std::complex<float>> Stft::push(std::span<const float> hop) {
  Impl& s = *impl_;
  const int h = s.cfg.hop, n = s.cfg.frame;
  util::check_size("stft", "push needs exactly", std::size_t(h), hop.size(), "samples");
  std::copy(s.ring.begin() + h, s.ring.end(), s.ring.begin());
  std::copy(hop.begin(), hop.end(), s.ring.end() - h);
  for (int i = 0; i < n; ++i) s.in[i] = s.ring[i] * s.window[i];
  fftwf_execute(s.plan);
  for (int k = 0; k < s.cfg.bins(); ++k) s.spectrum[k] = {s.out[k][0], s.out[k][1]};
  return s.spectrum;
}

}  // namespace robodance::beat
