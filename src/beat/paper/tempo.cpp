#include "robodance/beat/tempo.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {

void adaptive_threshold(std::span<const float> odf, int half_width, std::span<float> out) {
  util::check_size("adaptive_threshold", "output needs", odf.size(), out.size(), "values (one per input value)");
  if (half_width < 0) util::field_error("adaptive_threshold", "half width", ">= 0", half_width);
  const int n = static_cast<int>(odf.size());
  if (n == 0) return;
  // Running sum over the clipped window: O(N) whatever the width.
  double sum = 0.0;
  int lo = 0, hi = 0;  // window [lo, hi)
  for (int i = 0; i < n; ++i) {
    const int want_lo = std::max(0, i - half_width), want_hi = std::min(n, i + half_width + 1);
    while (hi < want_hi) sum += odf[hi++];
    while (lo < want_lo) sum -= odf[lo++];
    const double mean = sum / (hi - lo);
    out[i] = static_cast<float>(std::max(0.0, double(odf[i]) - mean));
  }
}

void unbiased_autocorrelation(std::span<const float> x, std::span<float> acf) {
  const int n = static_cast<int>(x.size());
  for (int lag = 0; lag < static_cast<int>(acf.size()); ++lag) {
    if (lag >= n) {
      acf[lag] = 0.0f;
      continue;
    }
    double s = 0.0;
    for (int i = lag; i < n; ++i) s += double(x[i]) * x[i - lag];
    acf[lag] = static_cast<float>(s / (n - lag));
  }
}

void rayleigh_weighting(double beta, std::span<float> w) {
  if (!(beta > 0.0)) util::field_error("rayleigh_weighting", "beta", "> 0", beta);
  for (std::size_t tau = 0; tau < w.size(); ++tau) {
    const double t = double(tau);
    w[tau] = static_cast<float>(t / (beta * beta) * std::exp(-t * t / (2.0 * beta * beta)));
  }
}

void gaussian_weighting(double centre, double sigma, std::span<float> w) {
  if (!(sigma > 0.0)) util::field_error("gaussian_weighting", "sigma", "> 0", sigma);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double d = (double(i) - centre) / sigma;
    w[i] = static_cast<float>(std::exp(-0.5 * d * d));
  }
}

void recency_weighting(double half_life, std::span<float> w) {
  if (!(half_life > 0.0)) util::field_error("recency_weighting", "half life", "> 0", half_life);
  for (std::size_t a = 0; a < w.size(); ++a) w[a] = static_cast<float>(std::exp2(-double(a) / half_life));
}

void comb_filter_bank(std::span<const float> acf, int harmonics, std::span<const float> weight,
                      std::span<float> out) {
  if (harmonics < 1) util::field_error("comb_filter_bank", "harmonics", ">= 1", harmonics);
  util::check_min_size("comb_filter_bank", "weighting needs at least", out.size(), weight.size(), "values");
  const int n = static_cast<int>(acf.size());
  if (!out.empty()) out[0] = 0.0f;
  for (int tau = 1; tau < static_cast<int>(out.size()); ++tau) {
    double s = 0.0;
    int used = 0;
    for (int p = 1; p <= harmonics && p * tau < n; ++p, ++used) {
      double element = 0.0;
      for (int v = 1 - p; v <= p - 1; ++v) {
        const int lag = p * tau + v;
        if (lag < n) element += acf[lag];
      }
      s += element / (2 * p - 1);
    }
    out[tau] = used > 0 ? static_cast<float>(s * harmonics / used * weight[tau]) : 0.0f;
  }
}

int argmax(std::span<const float> x, int first, int last) {
  first = std::max(first, 0);
  last = std::min(last, static_cast<int>(x.size()));
  if (first >= last) throw Error("argmax", "empty range");
  int best = first;
  for (int i = first + 1; i < last; ++i)
    if (x[i] > x[best]) best = i;
  return best;
}

double quadratic_peak_position(std::span<const float> x, int i) {
  if (i <= 0 || i + 1 >= static_cast<int>(x.size())) return i;
  const double a = x[i - 1], b = x[i], c = x[i + 1];
  const double curvature = a - 2.0 * b + c;
  if (curvature >= 0.0) return i;  // not a strict maximum: no parabola to fit
  const double offset = 0.5 * (a - c) / curvature;
  return i + std::clamp(offset, -0.5, 0.5);
}

namespace {
// Largest ACF value within +-radius lags of `lag` (the period is fractional and the
// peaks of a real onset function are a few samples wide); 0 beyond the ACF.
double acf_near(std::span<const float> acf, double lag, int radius) {
  const int centre = static_cast<int>(std::lround(lag));
  double best = 0.0;
  for (int l = centre - radius; l <= centre + radius; ++l)
    if (l >= 0 && l < static_cast<int>(acf.size())) best = std::max(best, double(acf[l]));
  return best;
}
}  // namespace

int meter_from_acf(std::span<const float> acf, double beat_period, int peak_lags) {
  if (!(beat_period > 0.0)) util::field_error("meter_from_acf", "beat period", "> 0", beat_period);
  if (peak_lags < 0) util::field_error("meter_from_acf", "peak lags", ">= 0", peak_lags);
  // Bars of 3 repeat at 3 and 6 periods, bars of 4 at 4 (and 2, half a bar).
  // When 6 periods do not fit, compare 3 against 4 alone.
  const bool six_fits = 6.0 * beat_period + peak_lags < double(acf.size());
  auto near = [&](double multiple) { return acf_near(acf, multiple * beat_period, peak_lags); };
  const double three = near(3.0) + (six_fits ? near(6.0) : 0.0);
  const double four = near(4.0) + (six_fits ? near(2.0) : 0.0);
  return three > four ? 3 : 4;
}

int impulse_train_alignment(std::span<const float> odf, double period, std::span<const float> recency,
                            std::span<float> score) {
  if (!(period >= 1.0)) util::field_error("impulse_train_alignment", "period", ">= 1", period);
  const int n = static_cast<int>(odf.size());
  util::check_min_size("impulse_train_alignment", "recency weighting needs at least", odf.size(), recency.size(),
                       "values");
  const int phases = static_cast<int>(std::ceil(period));
  util::check_min_size("impulse_train_alignment", "score needs at least", std::size_t(phases), score.size(), "values");
  for (int phi = 0; phi < phases; ++phi) {
    double s = 0.0;
    for (int k = 0;; ++k) {
      const long age = std::lround(phi + k * period);
      if (age >= n) break;
      s += double(recency[age]) * odf[n - 1 - age];
    }
    score[phi] = static_cast<float>(s);
  }
  return phases;
}

}  // namespace robodance::beat
