// Streaming multi-feature onset detector: per hop, one STFT frame becomes
// three log-filterbank flux values (low/mid/high regions) and one rectified
// complex-domain value. Everything is sized in the constructor.
#include <algorithm>
#include <cmath>
#include <complex>

#include "../log_filterbank.hpp"
#include "robodance/audio/hop_cutter.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

namespace {
// Per bin (of magnitude mag, scaled parts xr, xi): the complex-domain
// deviation from the target (the previous magnitude with the phase advanced
// linearly, m1 * u1^2 * conj(u2) for the unit phasors u1, u2 of the two
// previous frames), kept only where the energy rises (Dixon 2006: a decaying
// note is not a beat). Updates the phasors and m1 for the next frame. On
// plain floats (std::abs of a complex is hypotf, most of the time
// otherwise), restrict pointers and no reduction, a free function: so that
// it vectorises (GCC left it scalar as a member function's loop, and with
// the sum inside).
void complex_domain_terms(int nbins, const float* __restrict xr, const float* __restrict xi,
                          const float* __restrict mag, float* __restrict m1, float* __restrict a_re,
                          float* __restrict a_im, float* __restrict b_re, float* __restrict b_im,
                          float* __restrict rise) {
  constexpr float tiny = 1e-12f;
  for (int k = 0; k < nbins; ++k) {
    const float re = xr[k], im = xi[k];
    const float m = mag[k];
    const float ur = a_re[k], ui = a_im[k], vr = b_re[k], vi = b_im[k];
    const float ar = ur * ur - ui * ui, ai = 2.0f * ur * ui;
    const float tr = m1[k] * (ar * vr + ai * vi);
    const float ti = m1[k] * (ai * vr - ar * vi);
    const float dr = re - tr, di = im - ti;
    const float dev = std::sqrt(dr * dr + di * di);
    rise[k] = m > m1[k] ? dev : 0.0f;
    b_re[k] = ur;
    b_im[k] = ui;
    const bool some = m > tiny;
    const float inv = 1.0f / (some ? m : 1.0f);
    a_re[k] = some ? re * inv : 1.0f;
    a_im[k] = some ? im * inv : 0.0f;
    m1[k] = m;
  }
}
}  // namespace

struct MultifeatureOnset::Impl {
  MultifeatureConfig cfg;
  Stft stft;
  float mag_scale;                 // |X| * mag_scale = amplitude of a sine at that bin (Hann, frame)
  detail::LogFilterbank bank;
  std::vector<int> region_of_band; // 0 low, 1 mid, 2 high
  int bands = 0;
  std::vector<float> band_sum;     // scratch
  std::vector<std::vector<float>> log_bands;  // ring of the last flux_lag+1 log-band vectors
  int ring_pos = 0;
  std::vector<float> mag1;                   // |X| of the previous frame
  std::vector<float> u1_re, u1_im, u2_re, u2_im;  // unit phasors of the two previous frames
  std::vector<float> magnitude;              // scratch: |X| of this frame
  std::vector<float> rising;                 // scratch: each bin's complex-domain term
  std::vector<float> x_re, x_im;             // scratch: this frame's bins, scaled
  audio::HopCutter cut;            // push_samples' hops
  long frames_seen = 0;
  OnsetFeatures out;

  explicit Impl(const MultifeatureConfig& c)
      : cfg((c.validate(), c)),
        stft(c.stft()),
        bank(c.sample_rate, c.frame, c.min_freq_hz, c.max_freq_hz, c.bands_per_octave),
        cut(std::size_t(c.hop)) {
    mag_scale = 4.0f / float(cfg.frame);
    for (int b = 0; b < bank.bands; ++b) {
      const double f = bank.band_low_hz[b];
      region_of_band.push_back(f < cfg.low_split_hz ? 0 : (f < cfg.high_split_hz ? 1 : 2));
    }
    bands = bank.bands;
    band_sum.assign(bands, 0.0f);
    log_bands.assign(cfg.flux_lag + 1, std::vector<float>(bands, 0.0f));
    const std::size_t nb = std::size_t(cfg.frame / 2 + 1);
    mag1.assign(nb, 0.0f);
    magnitude.assign(nb, 0.0f);
    rising.assign(nb, 0.0f);
    x_re.assign(nb, 0.0f);
    x_im.assign(nb, 0.0f);
    u1_re.assign(nb, 1.0f);
    u2_re.assign(nb, 1.0f);
    u1_im.assign(nb, 0.0f);
    u2_im.assign(nb, 0.0f);
  }

  void push(std::span<const float> hop) { push_spectrum(stft.push(hop)); }

  void push_spectrum(std::span<const std::complex<float>> X) {
    const int nbins = int(X.size());
    detail::magnitudes(X, mag_scale, x_re.data(), x_im.data(), magnitude.data());
    complex_domain_terms(nbins, x_re.data(), x_im.data(), magnitude.data(), mag1.data(), u1_re.data(), u1_im.data(),
                         u2_re.data(), u2_im.data(), rising.data());
    // The sum keeps its order (a float sum reordered is another number).
    float cd = 0.0f;
    for (int k = 0; k < nbins; ++k) cd += rising[std::size_t(k)];
    std::vector<float>& cur = log_bands[ring_pos];
    bank.apply(magnitude.data(), float(cfg.log_gain), band_sum.data(), cur.data());
    const std::vector<float>& old = log_bands[(ring_pos + 1) % (cfg.flux_lag + 1)];
    float flux[3] = {0.0f, 0.0f, 0.0f};
    if (frames_seen >= cfg.flux_lag) {
      for (int b = 0; b < bands; ++b) {
        // SuperFlux: compare with the max of the neighbouring bands, so a
        // gliding partial (vibrato) does not look like a new onset.
        float ref = old[b];
        const int r = cfg.onset.flux_max_bands;
        for (int j = std::max(0, b - r); j <= std::min(bands - 1, b + r); ++j) ref = std::max(ref, old[j]);
        const float d = cur[b] - ref;
        if (d > 0.0f) flux[region_of_band[b]] += d;
      }
    }
    ring_pos = (ring_pos + 1) % (cfg.flux_lag + 1);
    ++frames_seen;
    out.low.push_back(flux[0]);
    out.mid.push_back(flux[1]);
    out.high.push_back(flux[2]);
    out.complex_domain.push_back(frames_seen > 2 ? cd : 0.0f);
  }
};

MultifeatureOnset::MultifeatureOnset(const MultifeatureConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {
  impl_->out.frame_rate_hz = cfg.frame_rate_hz();
}
MultifeatureOnset::~MultifeatureOnset() = default;
MultifeatureOnset::MultifeatureOnset(MultifeatureOnset&&) noexcept = default;
MultifeatureOnset& MultifeatureOnset::operator=(MultifeatureOnset&&) noexcept = default;

void MultifeatureOnset::push(std::span<const float> hop) {
  util::check_size("multifeature onset", "push needs exactly", std::size_t(impl_->cfg.hop), hop.size(), "samples");
  impl_->push(hop);
}

void MultifeatureOnset::push_spectrum(std::span<const std::complex<float>> frame) {
  util::check_size("multifeature onset", "push_spectrum needs exactly", std::size_t(impl_->cfg.frame / 2 + 1),
                   frame.size(), "bins");
  impl_->push_spectrum(frame);
}

void MultifeatureOnset::push_samples(std::span<const float> samples) {
  impl_->cut.push(samples, [&](std::span<const float> hop) { impl_->push(hop); });
}

void MultifeatureOnset::reserve(std::size_t frames) {
  OnsetFeatures& o = impl_->out;
  for (auto* v : {&o.low, &o.mid, &o.high, &o.complex_domain}) v->reserve(frames);
}

const OnsetFeatures& MultifeatureOnset::features() const { return impl_->out; }

}  // namespace robodance::beat
