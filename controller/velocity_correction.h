#pragma once
// Velocity correction (docs/control_laws.md#velocity-correction): the stage moves at v_act when a
// new velocity is commanded and changes velocity only at the fixed acceleration ±a, so commanding
// the intended v_ref would fall short of (or overshoot) the intended distance. These functions
// return the v_new to command instead, so that the distance really travelled within the frame
// equals v_ref·frame.
//
// Units: velocities mm/s, a mm/s² (> 0), times s, distances mm. All velocities are signed.
//
// ---- Type II (velocity contouring; the stage keeps v_new after the frame T) ---------------------
//   Δ = v_new − v_act. The stage ramps for |Δ|/a, then holds v_new:
//     d₂(v_new) = v_new·T − Δ·|Δ|/(2a)                         if |Δ| ≤ a·T,
//     d₂(v_new) = v_act·T + sgn(Δ)·a·T²/2                      if |Δ| > a·T (ramping all frame).
//   d₂ is continuous and non-decreasing (d₂' = T − |Δ|/a ≥ 0), and d₂(v_act) = v_act·T, so the case
//   "speeding up" (Δ ≥ 0: v_ref·T = v_new·T − Δ²/(2a)) or "slowing down" (Δ < 0:
//   v_ref·T = v_new·T + Δ²/(2a)) is the sign of v_ref − v_act. With u = |v_ref − v_act| the root is
//     v_new = v_act + sgn(v_ref − v_act)·2u / (1 + √(1 − 2u/(a·T)))   (exact iff u ≤ a·T/2),
//   the root of the case's quadratic that is closer to v_ref (the other one lies beyond the
//   vertex v_act ± a·T, a ramp longer than the frame), written so it does not cancel for small u.
//
// ---- Type I (trapezoidal; the stage must be at rest at the end of t_exc) -----------------------
//   Derivation. The profile ramps from v_act to v_new at ±a (t₁ = |v_new − v_act|/a), cruises at
//   v_new for t₂ = t_exc − t₁ − t₃, and brakes to 0 at ±a (t₃ = |v_new|/a). A linear ramp between
//   two velocities covers (start + end)/2 · duration also when it crosses zero (signed distance),
//   so with Δ = v_new − v_act
//     d₁ = (v_act + v_new)/2·t₁ + v_new·t₂ + v_new/2·t₃
//        = v_new·t_exc − Δ·t₁/2 − v_new·t₃/2
//        = v_new·t_exc − Δ·|Δ|/(2a) − v_new·|v_new|/(2a),
//   valid while the ramps fit, |Δ| + |v_new| ≤ a·t_exc, i.e. v_new in the feasible interval
//     [v_lo, v_hi] = [(v_act − a·t_exc)/2, (v_act + a·t_exc)/2], non-empty iff |v_act| ≤ a·t_exc.
//   Expanding the two absolute values gives the six sign cases (three per sign of v_act):
//     v_act ≥ 0:  v_new ≥ v_act      (speed up)       Δ≥0, v≥0:  v·t − Δ²/(2a) − v²/(2a)  [P1]
//                 0 ≤ v_new < v_act  (slow down)      Δ<0, v≥0:  v·t + Δ²/(2a) − v²/(2a)  [P3]
//                 v_new < 0          (reverse at 0)   Δ<0, v<0:  v·t + Δ²/(2a) + v²/(2a)  [P2]
//     v_act < 0:  v_new < v_act      (speed up)       Δ<0, v<0:  v·t + Δ²/(2a) + v²/(2a)  [P2]
//                 v_act ≤ v_new < 0  (slow down)      Δ≥0, v<0:  v·t − Δ²/(2a) + v²/(2a)  [P3']
//                 v_new ≥ 0          (reverse at 0)   Δ≥0, v≥0:  v·t − Δ²/(2a) − v²/(2a)  [P1]
//   P1, P2, P3 are docs/control_laws.md#velocity-correction's three published equations. P3' is P3
//   mirrored (v → −v: the published equations cover negative v_act when applied to mirrored
//   velocities); applied literally to signed velocities, P3 would have both quadratic terms of the
//   wrong sign there. P3 and P3' are linear in v_new (the squares cancel): d₁ = v_new·(t_exc −
//   |v_act|/a) + v_act·|v_act|/(2a). d₁ is non-decreasing on [v_lo, v_hi] (d₁' = t_exc − (|Δ| +
//   |v_new|)/a ≥ 0), so the case is chosen by comparing v_ref·t_exc with d₁ at the breakpoints
//   v_new = 0 and v_new = v_act (not by the sign of v_ref − v_act: reaching v_act·t_exc from v_act
//   needs v_new > v_act, to make up for the final stop). Of the case's two roots we take the one
//   closer to v_ref (docs/control_laws.md#velocity-correction); it is the one in the case's
//   interval, because v_ref = d₁/t_exc lies on the feasible side of the vertex (v_hi for P1, v_lo
//   for P2).
//
// ---- No real root: the target is not reachable within the frame --------------------------------
//   The quadratics lose their real roots exactly when v_ref·frame lies outside the distances the
//   frame can produce. The published program then commanded v_ref uncorrected. We command the
//   reachable extreme instead, the v_new that minimises |d(v_new) − v_ref·frame|, and report it
//   (exact = false, distance_error_mm = d(v_new) − v_ref·frame):
//   - type II: v_new = v_act ± a·T, the fastest change that still ends the frame at v_new (any
//     larger step travels no farther within the frame and leaves the stage off-plan);
//   - type I: v_new = v_hi (or v_lo), the triangular profile: ramp, then brake at once, at rest
//     exactly at t_exc. If |v_act| > a·t_exc no profile can be at rest by t_exc: v_new = 0 (brake
//     at once: the earliest stop, |v_act|/a − t_exc late), and the error is its stopping distance
//     minus v_ref·t_exc.
//   Invalid arguments (a ≤ 0, frame ≤ 0, anything non-finite) return v_ref unchanged, exact =
//   false, distance_error_mm = NaN. The result is not clipped to any velocity limit.
//
// Example:
//   CorrectionResult c = correct_type2(/*v_ref*/ 5.0, /*v_act*/ 3.0, /*a*/ 1000.0, /*T*/ 0.02);
//   axis.set_velocity(c.v_new_mm_s);   // 5.1115: within the 0.02 s it moves 5·0.02 = 0.1 mm
//
// All functions are pure, never throw and never allocate.

namespace ipamacs::controller {

/// The corrected command of one frame.
struct CorrectionResult {
  double v_new_mm_s = 0;  ///< the velocity to command [mm/s]
  /// True if a real root reproduces the distance (the target is reachable within the frame).
  bool exact = false;
  /// d(v_new) − v_ref·frame [mm]: rounding level when exact, the shortfall (< 0) or excess
  /// (> 0) of the reachable extreme otherwise; NaN for invalid arguments.
  double distance_error_mm = 0;
};

/// Distance [mm] travelled within T by velocity contouring from v_act to v_new at ±a (d₂ above,
/// including the case |v_new − v_act| > a·T). Preconditions: a > 0, T > 0.
double type2_distance(double v_new, double v_act, double a, double T);

/// Signed distance [mm] until at rest of the profile v_act → v_new → cruise → 0 at ±a that rests
/// at t_exc (d₁ above). Where v_new is not feasible (|v_new − v_act| + |v_new| > a·t_exc) the
/// cruise is dropped and the profile comes to rest after t_exc. Preconditions: a > 0, t_exc > 0.
double type1_distance(double v_new, double v_act, double a, double t_exc);

/// Type II correction over one operation period T = frame_s (velocity contouring).
CorrectionResult correct_type2(double v_ref, double v_act, double accel, double frame_s);

/// Type I correction over a trapezoidal move of duration t_exc_s that must end at rest.
CorrectionResult correct_type1(double v_ref, double v_act, double accel, double t_exc_s);

}  // namespace ipamacs::controller
