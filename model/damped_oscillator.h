#pragma once
// Exact step of a damped linear oscillator with constant forcing,
//
//   m·ẍ + c·ẋ + k·x = f,        m > 0, c ≥ 0, k > 0, held over [0, h],
//
// by its closed-form solution around the equilibrium x_eq = f/k: with α = c/(2m),
// ω₀² = k/m and e = x − x_eq,
//   under-damped (α < ω₀, ω_d = √(ω₀² − α²)):
//     e(h) = e^{−αh}·(e₀·cos ω_d h + (v₀ + α·e₀)/ω_d · sin ω_d h)
//     v(h) = e^{−αh}·(v₀·cos ω_d h − (ω₀²·e₀ + α·v₀)/ω_d · sin ω_d h)
//   over-damped (λ₁,₂ = −α ± √(α² − ω₀²)): e = c₁e^{λ₁t} + c₂e^{λ₂t}
//   critical: e = (e₀ + (v₀ + α·e₀)·t)·e^{−αt}.
// The step is a 2×2 affine map; DampedOscillatorStep caches it for repeated (m, c,
// k, h), so stepping a beam at a fixed rate costs a few multiplications. Any
// stiffness is stable (a stiff contact spring included).
//
//   DampedOscillatorStep step;
//   step.advance(x, v, /*m=*/1e-4, /*c=*/2e-3, /*k=*/3.3, /*f=*/0.5, /*h=*/1e-3);

namespace ipamacs::model {

class DampedOscillatorStep {
 public:
  /// Advances (x, v) by h. Units are the caller's as long as they are consistent:
  /// the sensor uses mm, mm/s, mN, kg (1 mN/kg = 1 mm/s²).
  void advance(double& x, double& v, double m, double c, double k, double f, double h);

 private:
  void prepare(double m, double c, double k, double h);
  double m_ = -1, c_ = -1, k_ = -1, h_ = -1;
  // e(h) = a·e₀ + b·v₀,  v(h) = p·e₀ + q·v₀
  double a_ = 1, b_ = 0, p_ = 0, q_ = 1;
};

}  // namespace ipamacs::model
