#pragma once
// Position tracking (the default law of position formulas, docs/control_laws.md#modes): each
// period, the velocity to command so that the stage follows an absolute target trajectory x*(t) and
// makes up anything an earlier period could not do (the start from rest, a clipped velocity, a late
// or missed period, a dropped command), without overshooting.
//
// Units: mm, mm/s, mm/s² (> 0), s (> 0). All velocities are signed.
//
// The stage is velocity contouring (docs/control_laws.md#velocity-correction type II): from the
// profile state (p, u) a command v ramps the profile velocity at ±a towards v and holds it, so
// after one period T the profile has moved d₂(v) = type2_distance(v, u, a, T)
// (velocity_correction.h), a continuous, non-decreasing function of v. Inputs, at the instant the
// command takes effect:
//   p   the profile (commanded) position of the trajectory generator; the encoder only where
//       the axis cannot tell (see MotionAxis::profile_position_mm) — the profile is what the
//       command acts on and what d₂ predicts exactly, while the encoder adds the servo's
//       following error and quantisation, and feeding those back would close a second,
//       slower loop around the servo;
//   u   the profile velocity;
//   x₁  the target at the end of the period, x*(t + T);
//   V   the target's velocity after it, (x*(t + 2T) − x*(t + T))/T;
//   A   the target's acceleration, (x*(t + 2T) − 2·x*(t + T) + x*(t))/T².
// With e = x₁ − p:
//  1. Exact: v_ref = e/T, and v = correct_type2(v_ref, u, a, T) is the root of d₂(v) = e (it
//     exists iff |v_ref − u| ≤ a·T/2). It is commanded when it exists, |v| ≤ v_max, and it
//     arrives with |v − V| ≤ a·T/2: the next period then has a root again on a target that
//     keeps its velocity, so tracking stays exact period after period (on a path whose
//     periods all have roots and start on target this is the published law's correction).
//  2. Otherwise the period cannot land on the target, or could only by arriving so fast that
//     it would overshoot afterwards. Then we plan beyond the period as a time-optimal
//     second-order approach to the moving target (the braking curve of an online trajectory
//     generator): in the target's frame, with error e' and relative velocity w = v − V, a state
//     with w = σ(e') = sgn(e')·√(2·a'·|e'|) brakes at a' onto the target exactly, without
//     crossing it. The command is the unique root of
//       φ(v) = (v − V) − σ(e − d₂(v)) = 0,
//     φ strictly increasing (v − V rises, e − d₂(v) falls), so the profile ends the period on
//     the braking curve, as fast as it may approach and never beyond it. Where the root lies
//     outside [u − a·T, u + a·T] the profile ramps at ±a all period (d₂ is constant there) and
//     the root is explicit: v = V + σ(e − d₂(u ± a·T)). The braking deceleration is
//       a' = clamp(a − |A|, min_braking_fraction·a, braking_fraction·a)
//     (defaults 0.1·a … 0.5·a): relative to a target that accelerates by itself at A, the
//     stage can only brake at a − |A|, and the margin up to a lets the profile stay on the
//     curve between updates. Where the target out-accelerates the profile (|A| > a: a sine
//     faster than the card's acceleration), the floor keeps a slow, non-oscillating approach;
//     measured on the reference rig, a fixed a' = a/2 there gave R² 0.40 against 0.76 with
//     the clamp (sine3 at 60 mm/s², 50 Hz; with a preview case 3 takes such a target over).
//     Approaching along the curve shrinks e until case 1 applies and the stage lands on the
//     target.
//  3. Where the target out-accelerates the profile (a preview is given and the second
//     differences of its block targets, |Δ²x*|/B², exceed a at three block ends or more: a
//     sine faster than the card's acceleration, not a corner or a pattern's end, which give
//     one or two and stay case 2's), no approach lands on it, and chasing it (case 2)
//     wanders: the stage lags, catches up, overshoots the next swing (measured on the
//     reference rig at 60 mm/s², sine3 at 50 Hz: a cycle's amplitude between 0.059 and
//     0.095 mm, its mean ±0.03 mm, R² 0.76). Then the command is the first step of the best
//     feasible motion over the preview (a receding-horizon plan): with constant accelerations
//     α_k per block, |α_k| ≤ a, the positions at the block ends are
//       p + u·t_k + Σ_{j≤k} α_j·(h_j²/2 + h_j·(t_k − t_j)),   and
//       α = argmin Σ_k (those − x*(t_k))²   subject to |α_k| ≤ a,
//     a box-constrained least-squares problem of kPreviewBlocks unknowns, solved by
//     accelerated projected gradient (FISTA, its step the Hessian's largest eigenvalue by
//     power iteration) on fixed-size arrays. The period's command is the velocity the plan
//     has after one period, v = u + α₀·T: the card ramps to it at a within the period, so
//     the next plan starts where this one said (to within α₀·T²·(1 − |α₀|/a)/2 of position,
//     3 µm at most at 50 Hz and 60 mm/s²); the type-II distance correction has nothing to add
//     here. At the bound (|α₀| = a) it asks for u + 1.5·α₀·T, so a card that steps its ramp
//     on servo cycles ramps on all of them. Without velocity correction cases 2 and 3 are
//     unchanged.
//     A periodic target then gets a periodic motion, centred and in phase, of the largest
//     amplitude the acceleration allows where that fits best.
// Without velocity correction (distance_correction = false, --no-velocity-correction) case 1
// commands v_ref = e/T itself instead of the root, under the same conditions (|v_ref − u| ≤
// a·T/2, |v_ref − V| ≤ a·T/2, |v_ref| ≤ v_max), and case 2 is unchanged: the acceleration limit
// is still planned for. Only the type-II distance correction is switched off — commanding
// v_ref = e/T in every period is a deadbeat P law that the acceleration limit turns into a
// limit cycle (measured on the reference rig at 60 mm/s², sine3 at 50 Hz: R² −1.06).
// The result is clipped to ±v_max (reaching less far is always safe). Travel limits are the
// caller's (ControlProgram::clip_to_limits stays in force after this).
// Invalid arguments (non-finite, a ≤ 0, T ≤ 0, v_max ≤ 0, not 0 < min_braking_fraction ≤
// braking_fraction ≤ 1) return
// v = 0 (hold still rather than guess), exact = false.
//
// Example:
//   TrackingCommand c = track_position({/*p*/ 0, /*u*/ 0, /*x1*/ 0.01, /*V*/ 0.5, /*A*/ 0},
//                                      {/*a*/ 200, /*T*/ 0.02, /*v_max*/ 15});
//   axis.set_velocity(c.v_new_mm_s, 200, 200);
//
// Pure; never throws, never allocates.

#include <array>

namespace ipamacs::controller {

/// The preview of the target (case 3 below): kPreviewBlocks block ends after the command acts.
inline constexpr int kPreviewBlocks = 16;
struct TrackingPreview {
  std::array<double, kPreviewBlocks> times_s{};    ///< block ends [s], increasing, > 0
  std::array<double, kPreviewBlocks> target_mm{};  ///< x* at each block end
};
/// The block ends for period T: kPreviewBlocks blocks of B = max(T, 20 ms) from the instant the
/// command acts, a horizon of 0.32 s at any rate from 50 Hz up (the first block is the one
/// the command starts; at 1 kHz a 1 ms block of its own would weigh too little in the plan to
/// be decided).
std::array<double, kPreviewBlocks> preview_times(double period_s);

struct TrackingState {
  double position_mm = 0;           ///< p: profile position when the command takes effect
  double velocity_mm_s = 0;         ///< u: profile velocity then
  double target_mm = 0;             ///< x₁: target at the end of the period
  double target_velocity_mm_s = 0;  ///< V: target velocity after the period
  double target_accel_mm_s2 = 0;    ///< A: target acceleration
};

struct TrackingLimits {
  double accel_mm_s2 = 200;           ///< a: the profile acceleration (and deceleration)
  double period_s = 0.02;             ///< T
  double max_velocity_mm_s = 15;      ///< |v| ≤ v_max
  double braking_fraction = 0.5;      ///< largest a'/a of the braking curve
  double min_braking_fraction = 0.1;  ///< smallest a'/a (a target faster than the profile)
  /// false: case 1 commands v_ref = e/T, not the type-II root (no velocity correction).
  bool distance_correction = true;
};

struct TrackingCommand {
  double v_new_mm_s = 0;
  /// True when case 1 (the exact type-II root) was commanded.
  bool exact = false;
  /// x₁ − (p + d₂(v_new)): where the profile ends the period relative to the target [mm]
  /// (0 when exact, up to rounding); NaN for invalid arguments.
  double predicted_error_mm = 0;
};

/// σ(e) = sgn(e)·√(2·a'·|e|): the approach speed of the braking curve at distance e [mm/s].
double braking_speed(double e_mm, double a_brake_mm_s2);

/// With a preview (case 3) where the target out-accelerates the profile; without one (null), or
/// where it does not, cases 1 and 2 as before.
TrackingCommand track_position(const TrackingState& state, const TrackingLimits& limits,
                               const TrackingPreview* preview = nullptr);

}  // namespace ipamacs::controller
