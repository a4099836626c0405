#pragma once
// The bridge amplifier's low-pass (issue 16, rig key [sensor.<x|z>] amplifier_cutoff_hz,
// amplifier_order): a Butterworth filter of order n = 1…8 and cutoff f_c between the strain-gauge
// bridge and the ADC, unit gain at DC:
//
//   |H(jω)|² = 1 / (1 + (ω/ω_c)^{2n}),  ω_c = 2π·f_c,
//
// realised as a cascade of sections (the analog prototype's pole pairs): for k = 1…⌊n/2⌋
//   H_k(s) = ω_c² / (s² + 2ζ_k·ω_c·s + ω_c²),   ζ_k = sin((2k − 1)·π / (2n)),
// and, for odd n, one first-order section ω_c / (s + ω_c). Phase at ω:
//   φ(ω) = −Σ_k atan2(2ζ_k·r, 1 − r²) − [n odd]·atan(r),   r = ω/ω_c   (−n·45° at f_c).
//
// State (n values, V): per second-order section its output y and ẏ/ω_c (scaled so every entry
// of the state matrix is of the order of ω_c), per first-order section its output. The cascade
// is one linear system ẋ = A·x + B·u, y = C·x, stepped exactly for an input held over the step
// (zero-order hold): x ← Φ·x + Γ·u with Φ = e^{A·h}, Γ = ∫₀ʰ e^{A·τ}dτ·B from the exponential of
// the augmented matrix [[A, B], [0, 0]]·h (Eigen's MatrixFunctions). Φ and Γ are cached for the
// last h, so a filter stepped at a fixed rate costs n² multiply-adds per step. Stable for any
// h > 0 (the exact map of a stable system). An input that varies within a step is the caller's
// approximation: step at the rate the input is known (the rig: every DAQ sample and servo cycle).
//
// Bad input: order outside 1…8, cutoff ≤ 0 or not finite → std::invalid_argument from the
// constructor; step() with h ≤ 0 or not finite → std::invalid_argument. cutoff 0 in a rig file
// means "no amplifier filter": the rig does not construct one.
//
//   LowPassFilter f(/*cutoff_hz=*/100, /*order=*/2);  f.reset(u0);
//   for (...) y = f.step(u, /*h_s=*/1e-3);

#include <vector>

namespace ipamacs::model {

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
  void prepare(double h);
  double cutoff_hz_;
  int order_;
  std::vector<double> zeta_;         // one per second-order section
  std::vector<double> x_;            // state, size order_
  std::vector<double> phi_, gamma_;  // row-major n×n and n, for h_
  double h_ = -1.0;
};

}  // namespace ipamacs::model
