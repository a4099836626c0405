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
  const double a = c.acceleration_mm_s2, L = c.latency_s;
  const double budget = (1 + overshoot_fraction) * f_ref_mn / c.stiffness_mn_per_mm;  // mm
  // v·L + v²/(2a) = budget; the positive root, written without cancellation for small budgets:
  // a·(−L + √(L² + 2b/a)) = 2b / (L + √(L² + 2b/a)).
  return 2 * budget / (L + std::sqrt(L * L + 2 * budget / a));
}

double fastest_reach_s(const ContactGeometry& c, double f_ref_mn, double overshoot_fraction) {
  const double v_cap =
      std::fmin(safe_approach_velocity(c, f_ref_mn, overshoot_fraction), c.velocity_limit_mm_s);
  const double a = c.acceleration_mm_s2;
  const double d = c.gap_mm + c.reach_fraction * f_ref_mn / c.stiffness_mn_per_mm;
  const double ramp = v_cap * v_cap / (2 * a);
  const double t = d <= ramp ? std::sqrt(2 * d / a) : v_cap / a + (d - ramp) / v_cap;
  return c.latency_s + t;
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
