#pragma once
// Surface feedforward for the force axis (docs/control_laws.md#surface-feedforward): while X
// or Y moves under force feedback on Z, the Z motion the surface demands is estimated online
// and commanded ahead of the force error, so the PID no longer has to build an error to follow
// a slope.
//
// The surface height under the tip, from what the host reads each period: the Z stage
// position z and the measured normal force F (negative when pressing) with the calibration's
// spring constant k at the current lever arm,
//   h = z − F/k            (the surface rising by dh at constant z presses k·dh harder)
// Its slope s = (∂h/∂x, ∂h/∂y) is the exponentially weighted least-squares fit of the
// period-to-period changes Δh on the lateral displacements (Δx, Δy) (encoder positions),
//   S ← λ·S + [Δx Δy]ᵀ[Δx Δy],   b ← λ·b + [Δx Δy]ᵀ·Δh,   s = (S + ε·I)⁻¹·b,
// λ = exp(−T/window) (a forgetting time `window_s`), ε = (1 µm)²: while nothing moves
// laterally S and b decay together and s holds until S has decayed to ε, ln(S/ε) windows
// (13 s after a slide of 0.1 mm per period with a 0.5 s window), then fades to 0, so a
// stale slope is not fed forward on a new surface for long. The feedforward velocity is then
//   v_ff = gain·(s_x·v_x + s_y·v_y)   [mm/s]
// with v_x, v_y the lateral velocities commanded this period. On a plane of slope tan α
// sliding at v, once the window is filled, s → tan α and v_ff → gain·v·tan α: exactly the
// Z velocity the PID had to produce from an error e₀ = k·v·tan α·T₀/G (tuning/task.h), so
// with gain 1 that error vanishes, up to the estimate's lag (a window of motion) and noise.
//
// Pure arithmetic: never throws after construction, never allocates. Invalid inputs (a
// non-finite value, k not finite and > 0) are skipped (the estimate keeps its state).
//
//   SurfaceFeedforward ff(0.5, 0.02);
//   ff.observe(x, y, z, f_sense, k);  double v = pid_v + ff.velocity(vx, vy);

namespace ipamacs::controller {

class SurfaceFeedforward {
 public:
  /// Throws std::invalid_argument unless window_s and period_s are finite and > 0.
  SurfaceFeedforward(double window_s, double period_s, double gain = 1.0);
  /// One period's reading: lateral positions x, y, Z position z [mm], normal force [mN], k.
  void observe(double x_mm, double y_mm, double z_mm, double f_normal_mn, double k_mn_per_mm);
  /// The feedforward velocity for the lateral velocities commanded this period [mm/s].
  double velocity(double vx_mm_s, double vy_mm_s) const;
  double slope_x() const { return sx_; }
  double slope_y() const { return sy_; }
  /// Forgets everything (a new run).
  void reset();

 private:
  double lambda_, gain_;
  bool have_ = false;
  double x_ = 0, y_ = 0, h_ = 0;
  double sxx_ = 0, sxy_ = 0, syy_ = 0, bx_ = 0, by_ = 0;
  double sx_ = 0, sy_ = 0;
};

}  // namespace ipamacs::controller
