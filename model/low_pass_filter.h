#pragma once
// The bridge amplifier's low-pass (issue 16, rig key [sensor.<x|z>] amplifier_cutoff_hz,
// amplifier_order): a Butterworth filter of order n = 1…8 and cutoff f_c between the strain-gauge
// bridge and the ADC, unit gain at DC:
//
//   |H(jω)|² = 1 / (1 + (ω/ω_c)^{2n}),  ω_c = 2π·f_c,
//
// the product of the analog prototype's sections (its pole pairs): for k = 1…⌊n/2⌋
//   H_k(s) = ω_c² / (s² + 2ζ_k·ω_c·s + ω_c²),   ζ_k = sin((2k − 1)·π / (2n)),
// and, for odd n, one first-order section ω_c / (s + ω_c). Phase at ω:
//   φ(ω) = −Σ_k atan2(2ζ_k·r, 1 − r²) − [n odd]·atan(r),   r = ω/ω_c   (−n·45° at f_c).
//
// Realised in modal form, the partial fractions of that H(s) (its poles are distinct):
//   p_j = ω_c·e^{i(π/2 + (2j − 1)π/(2n))}, j = 1…n,   r_j = ω_c / Π_{l≠j}(p_j/ω_c − p_l/ω_c),
//   H(s) = Σ_j r_j / (s − p_j),   ż_j = p_j·z_j + r_j·u,   y = Σ_j z_j.
// The poles come in conjugate pairs (plus −ω_c for odd n), so the state is one complex z_j per
// upper-half-plane pole (y = 2·Σ Re z_j, plus the real mode's z for odd n): n real values [V].
// Each step is the exact map for an input held over the step (zero-order hold),
//   z_j ← e^{p_j·h}·z_j + r_j·(e^{p_j·h} − 1)/p_j · u    (e^{p h} − 1 by expm1, exact for tiny h),
// for any h > 0 at ⌈n/2⌉ complex exponentials a step, nothing cached: the rig steps the filter
// over sub-intervals of varying length (split at the DAQ sample instants), where a cached
// e^{A·h} of the cascade (an earlier form) missed at nearly every step and cost a matrix
// exponential each. Stable for any h > 0 (|e^{p·h}| < 1). An input that varies within a step is
// the caller's approximation: step at the rate the input is known.
//
// Bad input: order outside 1…8, cutoff ≤ 0 or not finite → std::invalid_argument from the
// constructor; step() with h ≤ 0 or not finite → std::invalid_argument. cutoff 0 in a rig file
// means "no amplifier filter": the rig does not construct one.
//
//   LowPassFilter f(/*cutoff_hz=*/100, /*order=*/2);  f.reset(u0);
//   for (...) y = f.step(u, /*h_s=*/1e-3);

#include <complex>
#include <vector>

namespace ipamacs::model {

/// The filter's group delay at DC [s]: 1/(ω_c·sin(π/(2n))) — 1/ω_c for one pole, √2/ω_c for
/// two — what a slowly varying input lags by. 0 for cutoff_hz ≤ 0 (no filter); order outside
/// 1…8 → std::invalid_argument.
double group_delay_s(double cutoff_hz, int order);

class LowPassFilter {
 public:
  LowPassFilter(double cutoff_hz, int order);
  ~LowPassFilter();
  LowPassFilter(const LowPassFilter&);
  LowPassFilter& operator=(const LowPassFilter&);

  /// Steady state for a constant input u (every section's output u, derivatives 0).
  void reset(double u);
  /// Advances by h [s] with u held, returns the output at the end of the step.
  double step(double u, double h_s);
  double output() const;

  double cutoff_hz() const { return cutoff_hz_; }
  int order() const { return order_; }
  /// |H(j·2π·f)| and arg H(j·2π·f) [rad] of the continuous filter (closed forms above).
  double gain(double f_hz) const;
  double phase_rad(double f_hz) const;

 private:
  double cutoff_hz_;
  int order_;
  std::vector<double> zeta_;                 // one per second-order section (phase_rad)
  std::vector<std::complex<double>> pole_;   // p_j, upper half plane [rad/s]
  std::vector<std::complex<double>> resid_;  // r_j [rad/s]
  std::vector<std::complex<double>> z_;      // modal states [V]
  double real_pole_ = 0.0, real_resid_ = 0.0, real_z_ = 0.0;  // odd order: the pole −ω_c
};

}  // namespace ipamacs::model
