/// \file tempo.hpp
/// The building blocks of Davies & Plumbley's beat tracker ("Context-dependent
/// beat tracking of musical audio", IEEE TASLP 15(3), 2007), as plain
/// functions on onset-function samples. All write into caller-owned spans and
/// allocate nothing, so the streaming tracker (davies.hpp) can call them per
/// analysis frame; tests call them on hand-made signals.
///
/// Lags and periods are in onset-function samples (one per STFT hop; 11.6 ms
/// at 512 / 44.1 kHz). Index 0 of a lag-indexed array is lag 0.
#pragma once
#include <span>

namespace robodance::beat {

/// Moving-mean adaptive threshold and half-wave rectification (Davies 2007, general state):
///   out[n] = max(0, odf[n] - mean(odf[n - half_width .. n + half_width]))
/// with the mean taken over the part of the window inside the signal.
/// Removes the slowly varying level so only the peaks (onsets) remain.
/// `out` must be as long as `odf` (it may not alias it). Throws on bad sizes.
void adaptive_threshold(std::span<const float> odf, int half_width, std::span<float> out);

/// Unbiased autocorrelation: acf[l] = sum_{n=l}^{N-1} x[n] x[n-l] / (N - l)
/// for l = 0 .. acf.size()-1 (lags >= N are 0). The 1/(N-l) keeps long lags
/// (slow tempi) from being penalised just for overlapping less.
void unbiased_autocorrelation(std::span<const float> x, std::span<float> acf);

/// Rayleigh weighting w[tau] = tau / beta^2 exp(-tau^2 / (2 beta^2)), peak at
/// tau = beta (Davies 2007: the general state's tempo prior; beta = 43 samples
/// is 120 BPM at 512 / 44.1 kHz). w[0] = 0.
void rayleigh_weighting(double beta, std::span<float> w);

/// Gaussian weighting w[tau] = exp(-(tau - centre)^2 / (2 sigma^2)) (Davies
/// 2007: the context-dependent state's prior around the established period,
/// and its phase prior around the predicted beat).
void gaussian_weighting(double centre, double sigma, std::span<float> w);

/// Exponential weighting by age: w[a] = 2^(-a / half_life), a = 0 for the
/// newest sample. Davies weights the onset function towards recent frames
/// for beat alignment (half-life: one 120 BPM period, so the last beats decide).
void recency_weighting(double half_life, std::span<float> w);

/// Shift-invariant comb filter bank (Davies 2007, general state): for every candidate
/// period tau = 1 .. out.size()-1,
///   out[tau] = weight[tau] * sum_{p=1}^{harmonics} sum_{v=1-p}^{p-1} acf[p tau + v] / (2p - 1),
/// the p-th element spread over 2p-1 lags so that a slightly wrong tau still
/// collects its multiples. out[0] = 0. An element whose centre p tau lies
/// beyond the ACF (a window not yet full, the slowest lags) is left out and the
/// sum scaled by harmonics / elements used, so short ACFs do not favour fast
/// tempi merely because more of their multiples fit.
/// `weight` must be at least as long as `out`.
void comb_filter_bank(std::span<const float> acf, int harmonics, std::span<const float> weight,
                      std::span<float> out);

/// Index of the largest value in [first, last) (the first on ties).
int argmax(std::span<const float> x, int first, int last);

/// Parabolic interpolation of the peak at index i from its neighbours: the
/// fractional position in (i-0.5, i+0.5); i itself at an edge or a plateau.
double quadratic_peak_position(std::span<const float> x, int i);

/// Meter from the ACF at multiples of the beat period (Davies 2007, context-dependent state):
/// 3 when the ACF energy around 3 and 6 periods exceeds that around 2 and 4
/// periods, else 4. "Around": the largest ACF value within +-peak_lags lags
/// (the peaks of a real onset function are a few samples wide). Lags beyond
/// the ACF count 0.
int meter_from_acf(std::span<const float> acf, double beat_period, int peak_lags = 2);

/// Beat alignment by cross-correlation with an impulse train (Davies 2007, beat alignment):
/// `odf` is the analysis frame, oldest first; `recency` is a weighting indexed
/// by age (recency[0] for the newest sample), at least odf.size() long.
/// For every phase phi in [0, period) (samples back from the newest sample to
/// the most recent beat) score[phi] = sum_k recency[a] odf[N-1-a] with
/// a = round(phi + k period) < N. `score` needs at least ceil(period) values;
/// returns the number of phases scored, ceil(period).
int impulse_train_alignment(std::span<const float> odf, double period, std::span<const float> recency,
                            std::span<float> score);

}  // namespace robodance::beat
