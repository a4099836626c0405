#pragma once
// Force smoothing (docs/control_laws.md#smoothing): one value per channel per operation period from
// the voltage (or force) samples read in that period.
//
// Window: each update() uses the latest m = min(n, use_last_n (0: all), max_samples) of its n
// samples, for every kind. use_last_n = 10 is the published program's 10-sample mean; max_samples
// bounds the median's buffer, allocated once at construction.
//   kMean:    the mean of the window.
//   kMedian:  its middle value, or the mean of the two middle values when m is even.
//   kLowPass: per period, as published: Uₙ = the window's mean, then
//               U_lpₙ = α·Uₙ + (1 − α)·U_lpₙ₋₁,   α = T / (1/(2π·f_c) + T),
//             with T = period_s, the operation period (the filter is a first-order lag of
//             time constant 1/(2π·f_c) sampled at T; the mean first removes the within-period
//             noise). It starts at its first input, U_lp₀ = U₀, so there is no start-up
//             transient from 0.
// Across periods (across_periods, with use_last_n = N > 0): the window is the newest N samples
// whatever period they came in, kept in a ring of N (a moving window of N sample periods, the
// same 10 ms at 50 Hz and at 1 kHz for N = 10 at a 1 kHz DAQ); where a period brings at least N
// samples it is the period's own last N, bit for bit. Without it a period that brings fewer
// than N samples (one per period at 1 kHz) smooths only those.
// A period with no samples (n = 0) returns the previous value and leaves the state unchanged
// (before any sample: 0, has_value() false). A non-finite sample in the window makes the value
// NaN for every kind, so the loop's safety check sees it (the low-pass then stays NaN until
// reset()).
//
// Bad input: the constructor throws std::invalid_argument naming the field (period_s and, for
// kLowPass, cutoff_hz finite and > 0; max_samples ≥ 1). update() never throws or allocates.
//
// Example:
//   ForceSmoother s(SmoothingKind::kMean, /*period_s*/ 0.02, /*cutoff_hz*/ 0, 1024, /*last*/ 10);
//   double u = s.update(samples, n);   // mean of the period's last 10 samples

#include <cstddef>
#include <string>
#include <vector>

namespace ipamacs::controller {

enum class SmoothingKind { kMean, kMedian, kLowPass };

/// "mean", "median" or "lowpass"; throws std::invalid_argument naming the text otherwise.
SmoothingKind parse_smoothing_kind(const std::string& text);
/// The name parse_smoothing_kind() accepts.
const char* smoothing_kind_name(SmoothingKind kind);

/// How late the smoothed value is behind the newest sample [s], to first order: a window of m
/// samples at rate f_s is centred (m − 1)/(2·f_s) back; the low-pass adds its time constant
/// 1/(2π·f_c). window_samples ≥ 1, sample_rate_hz > 0, cutoff_hz > 0 for kLowPass.
double smoothing_delay_s(SmoothingKind kind, double window_samples, double sample_rate_hz,
                         double cutoff_hz);

class ForceSmoother {
 public:
  /// cutoff_hz is used by kLowPass only. Throws std::invalid_argument (see above).
  ForceSmoother(SmoothingKind kind, double period_s, double cutoff_hz,
                std::size_t max_samples = 1024, std::size_t use_last_n = 0,
                bool across_periods = false);

  /// The smoothed value of this period's n samples (see above). Never throws.
  double update(const double* samples, std::size_t n);

  /// Back to the state after construction (no value yet).
  void reset();
  /// As if `value` had been the last result: what a period without samples repeats, and
  /// where the low-pass starts (the control program seeds it with the tare voltage).
  void seed(double value);

  double value() const { return value_; }
  bool has_value() const { return has_value_; }
  /// α of the low-pass (computed for every kind).
  double alpha() const { return alpha_; }
  SmoothingKind kind() const { return kind_; }

 private:
  double median_of_window(const double* window, std::size_t m);

  SmoothingKind kind_;
  double alpha_;
  std::size_t max_samples_;
  std::size_t use_last_n_;
  std::vector<double> buffer_;   // median scratch, max_samples_ long
  std::vector<double> history_;  // across periods: the newest use_last_n_ samples, a ring
  std::size_t history_head_ = 0, history_size_ = 0;
  std::vector<double> scratch_;  // across periods: the window in order, use_last_n_ long
  double value_ = 0;
  bool has_value_ = false;
};

}  // namespace ipamacs::controller
