// Tempogram: per analysis window, the autocorrelation of the onset function
// (FFT, unbiased) summed over the first metrical multiples of each tempo's
// period, so a tempo whose bars also repeat scores above a chance lag.
#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <mutex>
#include <string>

#include "../fftw_planner.hpp"
#include "detail.hpp"
#include "robodance/error.hpp"

namespace robodance::beat::detail {
namespace {

// One FFT-based autocorrelation engine for windows of `n` frames.
class Autocorrelation {
 public:
  explicit Autocorrelation(std::size_t n) : n_(n) {
    size_ = 1;
    while (size_ < 2 * n) size_ *= 2;
    std::lock_guard lock(fftw_planner_mutex());
    buf_ = fftwf_alloc_real(size_);
    spec_ = fftwf_alloc_complex(size_ / 2 + 1);
    fwd_ = fftwf_plan_dft_r2c_1d(int(size_), buf_, spec_, FFTW_ESTIMATE);
    inv_ = fftwf_plan_dft_c2r_1d(int(size_), spec_, buf_, FFTW_ESTIMATE);
  }
  ~Autocorrelation() {
    std::lock_guard lock(fftw_planner_mutex());
    fftwf_destroy_plan(fwd_);
    fftwf_destroy_plan(inv_);
    fftwf_free(buf_);
    fftwf_free(spec_);
  }
  Autocorrelation(const Autocorrelation&) = delete;
  Autocorrelation& operator=(const Autocorrelation&) = delete;

  /// r[l] for l < n, normalised so r[0] = 1 (all zero for a flat window).
  void run(std::span<const float> x, std::vector<double>& r) {
    if (x.size() > n_) [[unlikely]]  // the FFT is sized for n: more would wrap the lags
      throw Error("tempogram", "autocorrelation of " + std::to_string(x.size()) + " frames, planned for " +
                                   std::to_string(n_));
    double mean = 0.0;
    for (float v : x) mean += v;
    mean /= double(x.size());
    std::fill(buf_, buf_ + size_, 0.0f);
    for (std::size_t i = 0; i < x.size(); ++i) buf_[i] = float(x[i] - mean);
    fftwf_execute(fwd_);
    for (std::size_t k = 0; k < size_ / 2 + 1; ++k) {
      const float re = spec_[k][0], im = spec_[k][1];
      spec_[k][0] = re * re + im * im;
      spec_[k][1] = 0.0f;
    }
    fftwf_execute(inv_);
    r.assign(x.size(), 0.0);
    const double r0 = buf_[0];
    if (!(r0 > 0.0)) return;
    // Unbiased: a long lag overlaps fewer frames.
    for (std::size_t l = 0; l < x.size(); ++l) r[l] = buf_[l] / r0 * double(x.size()) / double(x.size() - l);
  }

 private:
  std::size_t n_, size_;
  float* buf_ = nullptr;
  fftwf_complex* spec_ = nullptr;
  fftwf_plan fwd_ = nullptr, inv_ = nullptr;
};

// Three frames around a fractional lag: a periodic spike train whose period
// falls between frames spreads its autocorrelation peak over two lags, and
// summing a small neighbourhood scores every tempo alike.
double peak_near(const std::vector<double>& r, double lag) {
  const long c = std::lround(lag);
  if (c + 1 >= long(r.size()) || c < 1) return 0.0;
  return r[std::size_t(c - 1)] + r[std::size_t(c)] + r[std::size_t(c + 1)];
}
}  // namespace

Tempogram compute_tempogram(std::span<const float> odf, double frame_rate_hz, const MultifeatureConfig& cfg) {
  Tempogram tg;
  const int states = int(std::floor(cfg.tempo_states_per_octave * std::log2(cfg.max_bpm / cfg.min_bpm))) + 1;
  for (int s = 0; s < states; ++s) tg.bpm.push_back(cfg.min_bpm * std::exp2(double(s) / cfg.tempo_states_per_octave));
  const std::size_t n = odf.size();
  std::size_t win = std::max<std::size_t>(8, std::size_t(cfg.tempogram_window_s * frame_rate_hz));
  if (n < 8) return tg;
  win = std::min(win, n);  // a short clip is one window
  tg.step_frames = std::max<std::size_t>(1, std::size_t(cfg.tempogram_step_s * frame_rate_hz));
  tg.windows = n / tg.step_frames + 1;
  tg.salience.assign(tg.windows * tg.bpm.size(), 0.0f);
  Autocorrelation acf(win);
  std::vector<double> r;
  for (std::size_t w = 0; w < tg.windows; ++w) {
    const std::size_t centre = w * tg.step_frames;
    std::size_t lo = centre > win / 2 ? centre - win / 2 : 0;
    if (lo + win > n) lo = n - win;
    acf.run(odf.subspan(lo, win), r);
    // Lags beyond half the window rest on too few products to be trusted.
    const double max_lag = cfg.tempo.max_lag_fraction * double(win);
    for (std::size_t s = 0; s < tg.bpm.size(); ++s) {
      const double lag = 60.0 * frame_rate_hz / tg.bpm[s];
      double sum = 0.0;
      int used = 0;
      for (int h = 1; h <= cfg.tempo.harmonics && h * lag < max_lag; ++h, ++used) sum += peak_near(r, h * lag);
      tg.salience[w * tg.bpm.size() + s] = used > 0 ? float(std::max(0.0, sum / used)) : 0.0f;
    }
  }
  return tg;
}

}  // namespace robodance::beat::detail
