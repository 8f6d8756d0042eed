// The learned tracker's input: per hop, one STFT frame becomes the log
// magnitudes of a log-spaced filterbank (madmom's LogFilteredSpectrogram in
// spirit). Sized in the constructor; push() allocates nothing.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "../log_filterbank.hpp"
#include "robodance/audio/hop_cutter.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/stft.hpp"
#include "../checks.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {
namespace {
constexpr util::Checks require{"spectrogram"};
}  // namespace

void SpectrogramConfig::validate() const {
  require(sample_rate >= 8000 && sample_rate <= 192000, "sample_rate", "in 8000..192000 Hz", sample_rate);
  require(frame >= 64 && frame % 2 == 0, "frame", "even and >= 64", frame);
  require(hop >= 1 && hop <= frame, "hop", "in 1..frame", hop);
  require(std::isfinite(min_freq_hz) && min_freq_hz > 0.0, "min_freq_hz", "positive", min_freq_hz);
  require(std::isfinite(max_freq_hz) && max_freq_hz > min_freq_hz, "max_freq_hz", "above min_freq_hz", max_freq_hz);
  require(bands_per_octave >= 1 && bands_per_octave <= 48, "bands_per_octave", "in 1..48", bands_per_octave);
  require(std::isfinite(log_gain) && log_gain > 0.0, "log_gain", "positive", log_gain);
}

struct LogSpectrogram::Impl {
  SpectrogramConfig cfg;
  Stft stft;
  detail::LogFilterbank bank;
  float mag_scale;  // |X| * mag_scale = amplitude of a sine at that bin (Hann)
  std::vector<float> magnitude, x_re, x_im, sum, out;
  audio::HopCutter cut;  // push_samples' hops

  explicit Impl(const SpectrogramConfig& c)
      : cfg((c.validate(), c)),
        stft(StftConfig{c.sample_rate, c.frame, c.hop}),
        bank(c.sample_rate, c.frame, c.min_freq_hz, c.max_freq_hz, c.bands_per_octave),
        mag_scale(4.0f / float(c.frame)),
        magnitude(std::size_t(c.frame / 2 + 1)),
        x_re(magnitude.size()),
        x_im(magnitude.size()),
        sum(std::size_t(bank.bands)),
        out(std::size_t(bank.bands)),
        cut(std::size_t(c.hop)) {}

  std::span<const float> push(std::span<const float> hop) { return push_spectrum(stft.push(hop)); }

  std::span<const float> push_spectrum(std::span<const std::complex<float>> X) {
    detail::magnitudes(X, mag_scale, x_re.data(), x_im.data(), magnitude.data());
    bank.apply(magnitude.data(), float(cfg.log_gain), sum.data(), out.data());
    return out;
  }
};

LogSpectrogram::LogSpectrogram(const SpectrogramConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
LogSpectrogram::~LogSpectrogram() = default;
LogSpectrogram::LogSpectrogram(LogSpectrogram&&) noexcept = default;
LogSpectrogram& LogSpectrogram::operator=(LogSpectrogram&&) noexcept = default;
int LogSpectrogram::bands() const { return impl_->bank.bands; }
const SpectrogramConfig& LogSpectrogram::config() const { return impl_->cfg; }

std::span<const float> LogSpectrogram::push(std::span<const float> hop) {
  util::check_size("spectrogram", "push needs exactly", std::size_t(impl_->cfg.hop), hop.size(), "samples");
  return impl_->push(hop);
}

std::span<const float> LogSpectrogram::push_spectrum(std::span<const std::complex<float>> frame) {
  util::check_size("spectrogram", "push_spectrum needs exactly", std::size_t(impl_->cfg.frame / 2 + 1), frame.size(),
                   "bins");
  return impl_->push_spectrum(frame);
}

StftConfig LogSpectrogram::stft() const { return impl_->stft.config(); }

void LogSpectrogram::push_samples(std::span<const float> samples, FeatureMatrix& out) {
  if (out.bands == 0) out.bands = bands();
  util::check_size("spectrogram", "push_samples' feature matrix needs", std::size_t(bands()), std::size_t(out.bands),
                   "bands");
  impl_->cut.push(samples, [&](std::span<const float> h) {
    const auto f = impl_->push(h);
    out.data.insert(out.data.end(), f.begin(), f.end());
  });
}

FeatureMatrix log_spectrogram(std::span<const float> samples, const SpectrogramConfig& cfg) {
  LogSpectrogram spec(cfg);
  FeatureMatrix m;
  m.bands = spec.bands();
  const std::size_t hop = std::size_t(cfg.hop), n = samples.size() / hop;
  m.data.reserve(n * std::size_t(m.bands));
  for (std::size_t i = 0; i < n; ++i) {
    const auto f = spec.push(samples.subspan(i * hop, hop));
    m.data.insert(m.data.end(), f.begin(), f.end());
  }
  return m;
}

}  // namespace robodance::beat
