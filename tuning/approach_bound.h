#pragma once
// How fast a force-feedback approach can reach its reference without overshooting it by more
// than a fraction m, for any controller that does not know where the surface is
// (docs/protocols.md#approach-bound). Used to tell a tuning target that no gains can meet
// from one the tuner missed.
//
// The rig (ContactGeometry): past the contact the force grows as k per mm of travel (the beam
// and the contact in series, measured quasi-statically by measure_contact()); the stage
// starts at rest, a gap g above the contact, accelerates and brakes at most at a (the
// force-feedback profile acceleration), moves at most at v_max (the force-feedback velocity
// limit), and a command acts L after it is issued (the command path).
//
// The bound. Contact can happen at any instant the controller cannot rule out, so at every
// instant of the approach the stage must be slow enough to stop within the allowed force if
// contact happened then. Learning of the contact at the very instant it happens (no sensor
// delay, no sampling: the bound holds a fortiori for a real loop) the stage still travels
// v·L before a new command acts, and v²/(2a) braking after it; the peak force k·(v·L +
// v²/(2a)) must stay ≤ (1 + m)·F_ref, so
//   v ≤ v_safe = a·(−L + √(L² + 2·(1 + m)·F_ref/(k·a)))                (the positive root)
// and v ≤ v_cap = min(v_safe, v_max) until the contact. Past it, at x mm into the contact, the
// same holds for what is left of the budget: v ≤ min(v_max, v_b(B − x)), B = (1 + m)·F_ref/k,
// v_b(d) = a·(−L + √(L² + 2d/a)). So from rest, accelerating at a to v_cap over the gap g,
// then pressing to the reach (q·F_ref, q = 0.98 the reach threshold of task.h) at that limit:
//   reach ≥ L + t_approach(g) + ∫₀^{q·F_ref/k} dx / min(v_max, v_b(B − x)),
//   t_approach(g) = √(2g/a) if g ≤ v_cap²/(2a), else v_cap/a + (g − v_cap²/(2a))/v_cap,
// the first L because the first command itself acts L after the start (the integral by
// Simpson's rule; the integrand is bounded because B − x ≥ (1 + m − q)·F_ref/k > 0).
// A controller that reaches sooner must either know the surface's position or overshoot by
// more than m. The bound is quasi-static (the force is k times the travel past the contact):
// the beam's and the tip's dynamics let the true force touch the threshold a few ms sooner
// (on the twin at 1 kHz, 10 mN: 1–2 ms), so read it to that precision.
//
// Example:
//   ContactGeometry c = measure_contact(rig_params);   // k, gap of the simulated rig
//   c.acceleration_mm_s2 = 60; c.latency_s = 0.016; c.velocity_limit_mm_s = 10;
//   double t = fastest_reach_s(c, 1.0, 0.2);          // ≥ this for ≤ 20 % overshoot at 1 mN

#include "model/rig.h"

namespace ipamacs::tuning {

struct ContactGeometry {
  double stiffness_mn_per_mm = 0.0;  ///< k: force per mm of travel past contact, > 0
  double gap_mm = 0.0;               ///< g: start to contact, ≥ 0
  double acceleration_mm_s2 = 0.0;   ///< a: the stage's acceleration and braking, > 0
  double latency_s = 0.0;            ///< L: issue to action of a command, ≥ 0
  /// σ: how late the contact is seen at worst, ≥ 0 (0: at once, the strict bound; a loop at
  /// period T with a smoothing lag δ: T + δ, a contact just after a reading). Before the
  /// contact the safe speed is then the root of v·(L + σ) + v²/(2a) = B; once in contact the
  /// press is bounded with L alone (a controller may predict its own motion since the reading).
  double sensing_delay_s = 0.0;
  double velocity_limit_mm_s = 10.0;  ///< v_max, > 0
  double reach_fraction = 0.98;       ///< q: the reach threshold (task.h), (0, 1]
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// v_safe of the header with L + σ [mm/s] (not capped by v_max). f_ref_mn > 0,
/// overshoot_fraction ≥ 0.
double safe_approach_velocity(const ContactGeometry& c, double f_ref_mn, double overshoot_fraction);

/// The lower bound on the reach of the header [s], from the start of the force pattern.
double fastest_reach_s(const ContactGeometry& c, double f_ref_mn, double overshoot_fraction);

/// k and the gap of the simulated rig `params` on its Z axis at X = Y = 0 (start position
/// z = 0): lowers Z at 0.05 mm/s (quasi-static) from 0 until the true force passes 2 mN and
/// fits F = k·(z_c − z) to the samples above 0.2 mN by least squares: k is the slope, the gap
/// −z_c. The acceleration, latency and limits are left as in `base`. Throws
/// std::runtime_error if no contact is met within Z's travel below the start.
ContactGeometry measure_contact(const model::RigParams& params, ContactGeometry base = {});

}  // namespace ipamacs::tuning
