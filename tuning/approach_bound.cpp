#include "tuning/approach_bound.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::tuning {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("approach bound: " + what);
}

}  // namespace

void ContactGeometry::validate() const {
  require(std::isfinite(stiffness_mn_per_mm) && stiffness_mn_per_mm > 0,
          "stiffness_mn_per_mm must be finite and > 0");
  require(std::isfinite(gap_mm) && gap_mm >= 0, "gap_mm must be finite and >= 0");
  require(std::isfinite(acceleration_mm_s2) && acceleration_mm_s2 > 0,
          "acceleration_mm_s2 must be finite and > 0");
  require(std::isfinite(latency_s) && latency_s >= 0, "latency_s must be finite and >= 0");
  require(std::isfinite(sensing_delay_s) && sensing_delay_s >= 0,
          "sensing_delay_s must be finite and >= 0");
  require(std::isfinite(velocity_limit_mm_s) && velocity_limit_mm_s > 0,
          "velocity_limit_mm_s must be finite and > 0");
  require(reach_fraction > 0 && reach_fraction <= 1, "reach_fraction must be in (0, 1]");
}

double safe_approach_velocity(const ContactGeometry& c, double f_ref_mn,
                              double overshoot_fraction) {
  c.validate();
  require(std::isfinite(f_ref_mn) && f_ref_mn > 0, "the reference must be finite and > 0 mN");
  require(std::isfinite(overshoot_fraction) && overshoot_fraction >= 0,
          "the overshoot fraction must be finite and >= 0");
  const double a = c.acceleration_mm_s2, L = c.latency_s + c.sensing_delay_s;
  const double budget = (1 + overshoot_fraction) * f_ref_mn / c.stiffness_mn_per_mm;  // mm
  // v·L + v²/(2a) = budget; the positive root, written without cancellation for small budgets:
  // a·(−L + √(L² + 2b/a)) = 2b / (L + √(L² + 2b/a)).
  return 2 * budget / (L + std::sqrt(L * L + 2 * budget / a));
}

double fastest_reach_s(const ContactGeometry& c, double f_ref_mn, double overshoot_fraction) {
  const double v0 =
      std::fmin(safe_approach_velocity(c, f_ref_mn, overshoot_fraction), c.velocity_limit_mm_s);
  const double a = c.acceleration_mm_s2, L = c.latency_s, k = c.stiffness_mn_per_mm;
  // The approach: from rest over the gap at ≤ v0.
  const double ramp = v0 * v0 / (2 * a);
  const double approach =
      c.gap_mm <= ramp ? std::sqrt(2 * c.gap_mm / a) : v0 / a + (c.gap_mm - ramp) / v0;
  // Pressing: x from 0 to q·F/k at ≤ min(v_max, v_b(B − x)), B = (1 + m)·F/k; 1/v is smooth
  // and bounded there (B − x ≥ (1 + m − q)·F/k > 0), so Simpson's rule on 400 intervals.
  const double budget = (1 + overshoot_fraction) * f_ref_mn / k;
  const double depth = c.reach_fraction * f_ref_mn / k;
  const auto slowness = [&](double x) {
    const double d = budget - x;
    const double v_b = 2 * d / (L + std::sqrt(L * L + 2 * d / a));
    return 1 / std::fmin(v_b, c.velocity_limit_mm_s);
  };
  const int n = 400;
  const double h = depth / n;
  double sum = slowness(0) + slowness(depth);
  for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4 : 2) * slowness(i * h);
  return L + approach + sum * h / 3;
}

ContactGeometry measure_contact(const model::RigParams& params, ContactGeometry base) {
  model::Rig rig(params);
  const double v = 0.1, a = 100.0, dt = 0.005;            // mm/s, mm/s², s
  const double depth = 0.5 * params.stages[2].travel_mm;  // the travel below the zero
  rig.set_velocity(model::Axis::kZ, -v, a, a);
  // Least squares of F on z over the samples in (0.2, 2] mN (pressing force F = −F_z).
  double n = 0, sz = 0, sf = 0, szz = 0, szf = 0;
  for (double t = dt;; t += dt) {
    rig.advance_to(t);
    const double z = rig.stage(model::Axis::kZ).actual_position_mm();
    const double f = -rig.true_force_z_mn();
    if (f > 2.0) break;
    if (-z > depth) {
      throw std::runtime_error("measure_contact: no contact within the Z travel, " +
                               std::to_string(depth) + " mm below the start");
    }
    if (f > 0.2) {
      n += 1, sz += z, sf += f, szz += z * z, szf += z * f;
    }
  }
  if (n < 3) throw std::runtime_error("measure_contact: too few samples in contact");
  const double slope = (n * szf - sz * sf) / (n * szz - sz * sz);  // dF/dz < 0
  const double intercept = (sf - slope * sz) / n;                  // F at z = 0
  base.stiffness_mn_per_mm = -slope;
  base.gap_mm = -intercept / base.stiffness_mn_per_mm;  // F(0) = k·z_c, gap = −z_c
  return base;
}

}  // namespace ipamacs::tuning
