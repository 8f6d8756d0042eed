/// \file stft.hpp
/// Short-time Fourier transform as a streaming object: create once, push one
/// hop of samples, read one spectrum. Frame 1024 / hop 512 at 44.1 kHz is the
/// paper's setting (one onset-function sample every 11.6 ms).
#pragma once
#include <complex>
#include <memory>
#include <span>
#include <vector>

namespace robodance::beat {

struct StftConfig {
  int sample_rate = 44100;  ///< [Hz]
  int frame = 1024;         ///< window length [samples], even
  int hop = 512;            ///< samples between frames
  double hop_s() const { return double(hop) / sample_rate; }
  int bins() const { return frame / 2 + 1; }
  bool operator==(const StftConfig&) const = default;
};

/// Hann-windowed real FFT (FFTW, single precision) of the last `frame` samples.
/// The first frames see zeros before the signal starts, so frame k's window
/// ends at sample (k+1)*hop. push() allocates nothing.
class Stft {
 public:
  explicit Stft(StftConfig cfg = {});   ///< throws robodance::Error("stft: <field> must be ..., got X") on a bad config
  ~Stft();
  Stft(const Stft&) = delete;
  Stft& operator=(const Stft&) = delete;
  Stft(Stft&&) noexcept;
  Stft& operator=(Stft&&) noexcept;

  const StftConfig& config() const;
  /// Feeds exactly cfg.hop samples; returns the spectrum (cfg.bins() values),
  /// valid until the next push.
  std::span<const std::complex<float>> push(std::span<const float> hop);
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace robodance::beat
