#pragma once
// Force PID of the force-feedback operation mode (docs/control_laws.md#force-pid): turns the force
// error of one axis into a stage velocity, one update() per operation period T.
//
// Published law (PidForm::kPublished), literally:
//   err      = F_ref − F_sense                     [mN]
//   err_sum += err                                 [mN·periods]
//   i        = err_sum / Ti                        (Ti in periods)
//   d        = Td·(err − err_prev) / T             (Td in s)
//   disp     = G·(err + i + d) / k                 [mm]  (k: sensor stiffness, mN/mm)
//   v        = disp / T                            [mm/s]
// Its continuous-time gains, Kp = G/(k·T), Ki = G/(k·Ti·T²), Kd = G·Td/(k·T), all grow as T
// shrinks: the same G and Ti are a 20× stiffer, 400× faster-integrating loop at 1 kHz than at
// the 50 Hz they were tuned for.
//
// Rate-independent law (PidForm::kRateIndependent, the default): the gains are referred to
// T₀ = reference_period_s (20 ms, the period of the published tuning) and the integral runs in
// seconds:
//   v = G/(k·T₀) · (err + 1/(Ti·T₀)·Σ err·T + Td·(err − err_prev)/T)
// i.e. Kp = G/(k·T₀), Ki = G/(k·Ti·T₀²), Kd = G·Td/(k·T₀) at every T: one continuous controller,
// sampled at T. At T = T₀ it performs the published arithmetic operation for operation (the
// integral is kept in reference periods, Σ err·T/T₀), so both forms agree bit for bit. Conversion:
// published gains keep their meaning at any rate (Ti = 107 periods of T₀ is an integral time
// of 2.14 s, Td stays in seconds); to reproduce the published loop at T ≠ T₀ with this form,
// use G' = G·T₀/T and Ti' = Ti·T/T₀ (Td unchanged) — or select kPublished.
//
// State: Σ err·T/T₀ [mN·reference periods] (the published err_sum counts periods: T/T₀ = 1) and
// err_prev [mN]. On the first period after construction or reset() err_prev = 0, as published, so
// the derivative kicks by Td·err/T; DerivativeStart::kBumpless takes err_prev = err there instead
// (no derivative kick). The integral is not clamped (as published); the caller limits v.
//
// Beyond the published controller (both off by default, ForcePidGains):
//  - anti-windup by conditional integration: when the velocity the law asks for exceeds
//    the caller's limit (update()'s v_limit) in the direction the error pushes, the
//    period's error is not added to the integral (the clamp would waste it, and the
//    stored integral would overshoot once the limit lets go);
//  - a gain schedule, the published improvement proposal (high gain far from the
//    reference, lower near it): G_eff = G·(1 + (s − 1)·min(1, |err|/e_s)), with s =
//    schedule_factor ≥ 1 (1: off) and e_s = schedule_band_mn; G_eff scales all three terms.
//
//  - a 2-DOF form (set-point weighting): the proportional term acts on b·F_ref − F_sense
//    instead of the error (b = setpoint_weight ∈ [0, 1]; 1: the published law), and with
//    derivative_on_measurement the derivative acts on −F_sense (the smoothed measurement)
//    instead of the error; the integral always acts on the whole error, so the steady state
//    is the same, while a step of the reference kicks the output by G·b·ΔF_ref/(k·T₀) instead
//    of G·(1 + Td/T)·ΔF_ref/(k·T₀) (rate-independent form; T₀ → T in the published one):
//      v = G/(k·T₀)·((b·r − y) + 1/(Ti·T₀)·Σ(r − y)·T + Td·Δ(c·r − y)/T),  c = 0 or 1;
//  - integral separation (integral_band = β > 0): the period's error is added to the integral
//    only while |err| ≤ β·|F_ref|; far from the reference (the approach before contact, the
//    first rise after it) the integral does not grow, so the approach cannot wind it up and a
//    short Ti can serve the hold without the windup overshoot. The P and D terms are unchanged:
//      Σ ← Σ + err·T/T₀   if |err| ≤ β·|r|,   else Σ unchanged      (β = 0: always, as published)
//    Beside anti-windup (which stops integrating only at the velocity limit) this stops it
//    wherever the error is large, whatever the velocity;
//  - a braking curve for the approach (braking_curve; margin m = braking_margin, band
//    β_b = braking_band): the force still to go towards the reference is a distance, and the
//    stage must always be able to stop within it. With p = F_sense·sgn(r) the pressing force,
//      d = max(0, ((1 + m)·|r| − p)/k − lead)
//    is what is left when this command acts: lead (the caller's prediction) is how far the
//    stage moves towards the reference between the reading and then — the commands still in
//    flight (update()'s lead_mm), and the motion the reading has not seen yet, u·δ for a
//    stage moving at u towards the reference since the smoothed samples were taken δ ago
//    (update()'s unseen: u, δ). The command holds for D (set_braking(): the period) and the
//    stage brakes at a (the mode's acceleration) after it, so towards the reference the
//    velocity is at most
//      v_b(d) = 2d / (D + √(D² + 2d/a))              (the root of v·D + v²/(2a) = d)
//    The unseen motion is counted at the faster of u and the command v itself,
//      v = v_b(B − lead_mm − max(u, v)·δ; D),   B = ((1 + m)·|r| − p)/k,
//    whose root is explicit: v₂ = v_b(B − lead_mm; D + δ) where v₂ ≥ u (the steady approach
//    at v sees v·δ unseen), else v₁ = v_b(B − lead_mm − u·δ; D) (< v₂ < u: braking from u).
//    Counting u alone made the next command a map of this one with slope −δ·v_b′ ≈ −δ/D at
//    small d: beyond 1 (a sensing lag longer than the period: a 5.7 Hz amplifier's 28 ms at
//    50 Hz) the approach went in bursts of a whole budget a period, and the contact came in the
//    middle of one (58 % overshoot at 0.2 mN, noise-free);
//    and far below the reference (|r| − p > β_b·|r|: before the contact, the first rise) it is
//    v_b itself, the fastest approach that still stops by (1 + m)·|r|; near the reference
//    the PID's velocity, limited by v_b. Before the contact (p = 0, lead = v·(δ + L) at the
//    steady speed v, δ the smoothing's delay, L the command latency) the approach speed is
//    the root of v·(D + δ + L) + v²/(2a) = (1 + m)·|r|/k, the bound of
//    tuning/approach_bound.h at this rate. Because lead is predicted rather than waited for,
//    the loop on d has no delay beyond the hold: near d = 0, v_b ≈ d/D and d falls to zero in
//    one period instead of ringing as a delayed loop of gain 1/D would (a curve taken from the
//    measured distance alone, with D = T + δ + L, overshot its own margin by 3–10 % of the
//    reference at 1 kHz). A period the curve decides does not add to the integral. Pressing
//    too hard, the PID's velocity is left alone;
//  - surface feedforward (surface_feedforward, feedforward_gain, feedforward_window_s): read
//    by the control program, not by this class (controller/surface_feedforward.h).
//
// Bad input: the constructor throws std::invalid_argument naming the field. update() never throws
// or allocates: a non-finite error or a k that is not finite and > 0 returns 0 and leaves the
// state untouched (the loop's safety check stops the run on such readings).
//
// Example:
//   ForcePid pid(ForcePidGains{}, PidForm::kRateIndependent, /*period_s*/ 0.001);
//   double v = pid.update(-1.0, f_sense, cal.stiffness_mn_per_mm(cal.lever_arm_mm(y)));  // mm/s
// (k from the channel's calibration, core/force_calibration.h).

#include <cmath>

namespace ipamacs::controller {

/// Gains of the published law (reference Z axis, docs/control_laws.md#force-pid,
/// docs/model.md#reference-values), referred to T₀ = 20 ms.
struct ForcePidGains {
  double g = 0.3555;             ///< loop gain G (dimensionless fraction of err/k per period), > 0
  double ti = 107;               ///< integral time Ti in reference periods, > 0 (+inf: no integral)
  double td = 0.01983;           ///< derivative time Td [s], ≥ 0
  bool anti_windup = false;      ///< conditional integration at the velocity limit
  double schedule_factor = 1.0;  ///< gain far from the reference, × G (≥ 1; 1: off)
  double schedule_band_mn = 1.0;           ///< |err| at which the full factor applies [mN], > 0
  double setpoint_weight = 1.0;            ///< b of the 2-DOF form, [0, 1] (1: the published law)
  bool derivative_on_measurement = false;  ///< D on −F_sense instead of the error
  /// Integrate only while |err| ≤ integral_band·|F_ref| (0: always, the published law), ≥ 0.
  double integral_band = 0.0;
  /// The approach's braking curve (see the header; needs ForcePid::set_braking()).
  bool braking_curve = false;
  double braking_margin = 0.0;  ///< m: aim the curve at (1 + m)·|F_ref|, ≥ 0
  double braking_band = 0.5;  ///< β_b: the curve drives while |F_ref| − p > β_b·|F_ref|, (0, 1]
  /// Z only: feed the Z motion the surface demands forward (controller/surface_feedforward.h).
  bool surface_feedforward = false;
  double feedforward_gain = 1.0;      ///< × the estimated slope's velocity, [0, 2]
  double feedforward_window_s = 0.5;  ///< the slope estimate's forgetting time [s], > 0

  /// Any option beyond the published law's G, Ti, Td, anti-windup and schedule.
  bool beyond_published() const {
    return setpoint_weight != 1.0 || derivative_on_measurement || surface_feedforward ||
           integral_band != 0.0 || braking_curve;
  }

  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

enum class PidForm {
  kRateIndependent,  ///< one continuous controller at any T (default)
  kPublished,        ///< the literal law of docs/control_laws.md#force-pid, tied to its period
};

/// What err_prev is on the first period after construction or reset().
enum class DerivativeStart {
  kZeroPrevious,  ///< err_prev = 0, as published (derivative kick Td·err/T)
  kBumpless,      ///< err_prev = err (no kick)
};

/// The braking curve's unseen motion (see the header): the stage's velocity u [mm/s, towards
/// the reference] and how long ago δ [s, ≥ 0] the smoothed force was taken.
struct BrakingUnseen {
  double velocity_mm_s = 0.0;
  double delay_s = 0.0;
};

class ForcePid {
 public:
  /// Throws std::invalid_argument if gains.validate() does, or if period_s or
  /// reference_period_s is not finite and > 0.
  ForcePid(const ForcePidGains& gains, PidForm form, double period_s,
           double reference_period_s = 0.02,
           DerivativeStart start = DerivativeStart::kZeroPrevious);

  /// One period: F_ref and F_sense [mN], k [mN/mm] at the current lever arm → velocity [mm/s],
  /// before velocity limits and correction (v_limit [mm/s] is the limit the caller will
  /// clamp to; only anti-windup uses it). Never throws.
  /// lead_mm: the braking curve's lead of the commands in flight [mm, towards the reference],
  /// unseen: the motion since the reading (BrakingUnseen); only the curve reads them.
  double update(double f_ref_mn, double f_sense_mn, double k_mn_per_mm,
                double v_limit_mm_s = HUGE_VAL, double lead_mm = 0.0, BrakingUnseen unseen = {});

  /// The braking curve's plant: the acceleration a [mm/s²] the stage brakes with in this mode
  /// and the time D [s] a command holds before the next can act (the period). Without it (or
  /// a = 0) the curve is off whatever the gains say. Throws std::invalid_argument unless a is
  /// finite and ≥ 0 and D finite and ≥ 0.
  void set_braking(double acceleration_mm_s2, double delay_s);

  /// The braking curve v_b(d) of the header [mm/s] for d ≥ 0 mm, a > 0, D ≥ 0.
  static double braking_velocity(double distance_mm, double acceleration_mm_s2, double delay_s);

  /// Clears the integral and the previous error (next update is a "first period" again).
  void reset();

  /// Σ err·T/T₀ [mN·reference periods]; the published err_sum when T = T₀ or form is kPublished.
  double error_sum() const { return error_sum_; }
  const ForcePidGains& gains() const { return gains_; }
  PidForm form() const { return form_; }
  double period_s() const { return period_s_; }

 private:
  ForcePidGains gains_;
  PidForm form_;
  double period_s_;
  double sum_step_;    // what one period adds to error_sum_ per mN: T/T₀ (1 if published)
  double out_period_;  // disp → v divisor: T₀ (T if published)
  DerivativeStart start_;
  double brake_acceleration_ = 0;  // 0: no braking curve
  double brake_delay_ = 0;
  double error_sum_ = 0;
  double error_prev_ = 0;
  bool first_ = true;
};

}  // namespace ipamacs::controller
