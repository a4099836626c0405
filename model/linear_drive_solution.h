#pragma once
// Exact solution of the drive ODE over an interval where it is linear: held
// armature voltage, fixed friction mode (docs/model.md#drive). The published velocity-backlash
// element does not feed back into the dynamics, so the angle it passes to the
// encoder, ∫ play_D(ω) dt, is a closed form too (played_angle()).
//
// Slipping in direction s, with c = [dz(U)/L, −(Mc·s + ML)/J]:
//   d/dt [i, ω] = A·[i, ω] + c,   A = [[−R/L, −Ke/L], [Km/J, −µ/J]],   dθ/dt = ω.
// A has real, distinct, negative eigenvalues λ₁, λ₂ for every physical motor whose
// electrical time constant is well below its mechanical one (discriminant
// (R/L − µ/J)² − 4·Km·Ke/(L·J) > 0; make() returns nothing otherwise). With
// x_ss = −A⁻¹·c and modal coordinates z = V⁻¹·(x₀ − x_ss):
//   [i, ω](t) = x_ss + Σₖ Vₖ·zₖ·e^{λₖ t}
//   θ(t)      = θ₀ + ω_ss·t + Σₖ V_ωk·zₖ·(e^{λₖ t} − 1)/λₖ
// Stuck (ω ≡ 0): i(t) = U_eff/R + (i₀ − U_eff/R)·e^{−R·t/L}.
//
// LeadscrewDrive uses it for held-voltage intervals: where it can prove no mode switch
// occurs (ω keeps its sign; |Km·i − ML| stays below Ms when stuck), and to place the
// switches of the friction mode machine exactly (breakaway in closed form; a stop or
// reversal by bracketed Newton on ω(t), stop_time()). It is not an integrator: it is
// the closed form of the linear pieces, exact up to rounding. Intervals it cannot
// solve (a smooth voltage function, complex poles) go to CVODE.
//
//   auto exact = LinearDriveSolution::make(params);
//   LinearDriveSolution::State x = exact->slipping({i, w, th}, u_eff, load_nm, 409.6e-6);

#include <optional>

#include "model/leadscrew_drive.h"

namespace ipamacs::model {

class LinearDriveSolution {
 public:
  struct State {
    double current_a;
    double omega_rad_s;
    double angle_rad;
  };

  /// Nothing if A's eigenvalues are not real, distinct and negative.
  static std::optional<LinearDriveSolution> make(const DriveParams& params);

  /// State after `h_s` seconds of slipping with effective voltage `u_eff_v` and total
  /// opposing torque `opposing_nm` = Mc·s + ML (constant over the interval). If
  /// `min_directed_speed` is given, it receives min over t ∈ [0, h_s] of s·ω(t)
  /// (s = `direction`, ±1): ω(t) is ω_ss plus two exponentials, so it has at most one
  /// interior extremum, at t* = ln(−c₂λ₂ / (c₁λ₁)) / (λ₁ − λ₂) with cₖ = V_ωk·zₖ;
  /// checking both ends and t* is exact.
  State slipping(const State& x0, double u_eff_v, double opposing_nm, double h_s, int direction = 1,
                 double* min_directed_speed = nullptr) const;
  /// Where a slipping interval reaches ω = 0: the first t ∈ (0, h_s] with s·ω(t) = 0,
  /// for s = `direction` and an interval that starts slipping that way (s·ω(0) > 0, or
  /// ω(0) = 0 with s·ω̇(0) > 0). Returns a value > h_s when ω keeps its sign. ω(t) is
  /// monotone between the ends and its one possible extremum, so the zero is
  /// bracketed and found by safeguarded Newton on the closed form (to ~1e-15 s).
  double stop_time(const State& x0, double u_eff_v, double opposing_nm, double h_s,
                   int direction) const;
  /// Encoder-side angle increment ∫₀ʰ ω_b dt over a slipping interval, ω_b = play(ω)
  /// the published velocity backlash of half width `half_width_rad_s` (= D/2), whose
  /// output at the start is `*play_output`; on return `*play_output` is its output at
  /// h. ω(t) is monotone on at most two pieces (split at its one possible extremum);
  /// on each the play holds (∫ = y₀·Δt) until ω has moved to y₀ ± D/2 (located by
  /// safeguarded Newton on the closed form), then follows ω ∓ D/2 (∫ = Δθ ∓ D/2·Δt).
  double played_angle(const State& x0, double u_eff_v, double opposing_nm, double h_s,
                      double half_width_rad_s, double* play_output) const;
  /// Armature current after `h_s` seconds with the rotor stuck.
  double stuck_current(double i0_a, double u_eff_v, double h_s) const;
  /// dω/dt [rad/s²] while slipping.
  double angular_acceleration(double i_a, double omega_rad_s, double opposing_nm) const {
    return (km_ * i_a - mu_ * omega_rad_s - opposing_nm) / j_;
  }
  double eigenvalue(int k) const { return lambda_[k]; }

 private:
  LinearDriveSolution() = default;

  // Steady state and modal amplitudes of one interval: ω(t) = w_ss + Σ cₖ·e^{λₖt}.
  struct Modes {
    double w_ss = 0, i_ss = 0;
    double z[2] = {0, 0};  // modal coordinates V⁻¹·(x₀ − x_ss)
    double c[2] = {0, 0};  // their ω components
  };
  Modes modes(const State& x0, double u_eff_v, double opposing_nm) const;
  double omega_at(const Modes& m, double t) const;
  /// θ(t) − θ(0).
  double angle_at(const Modes& m, double t) const;
  /// The t in [lo, hi] where s·(ω(t) − level) changes sign, for s·(ω − level) < 0 at lo
  /// and ≥ 0 at hi and ω monotone on [lo, hi].
  double level_time(const Modes& m, double lo, double hi, double level, double s) const;
  /// The interior extremum of ω in (0, h), or −1 if there is none.
  double extremum_time(const Modes& m, double h) const;

  double r_ = 0, l_ = 0, ke_ = 0, km_ = 0, j_ = 0, mu_ = 0;
  double lambda_[2] = {0, 0};
  // e^{λₖh} and (e^{λₖh} − 1)/λₖ for two interval lengths. Servo cycles repeat one
  // length; log samples split cycles into others. A miss replaces the less used slot,
  // so the servo cycle keeps its slot.
  struct Exponentials {
    double h = -1.0;
    long hits = 0;
    double exp[2] = {0, 0};
    double integral[2] = {0, 0};
  };
  const Exponentials& exponentials(double h) const;
  mutable Exponentials cache_[2];
  mutable int last_filled_ = 0;
  double v_[2][2] = {{0, 0}, {0, 0}};      // eigenvectors as columns: v_[row][k]
  double v_inv_[2][2] = {{0, 0}, {0, 0}};  // V⁻¹
};

}  // namespace ipamacs::model
