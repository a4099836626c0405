#include "controller/position_tracking.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller/velocity_correction.h"

namespace ipamacs::controller {

double braking_speed(double e_mm, double a_brake_mm_s2) {
  return std::copysign(std::sqrt(2.0 * a_brake_mm_s2 * std::fabs(e_mm)), e_mm);
}

TrackingCommand track_position(const TrackingState& s, const TrackingLimits& l) {
  const double p = s.position_mm, u = s.velocity_mm_s, x1 = s.target_mm;
  const double V = s.target_velocity_mm_s;
  const double a = l.accel_mm_s2, T = l.period_s, vmax = l.max_velocity_mm_s;
  const double A = s.target_accel_mm_s2;
  const double beta = l.braking_fraction, beta_min = l.min_braking_fraction;
  if (!std::isfinite(p) || !std::isfinite(u) || !std::isfinite(x1) || !std::isfinite(V) ||
      !std::isfinite(A) || !std::isfinite(a) || !std::isfinite(T) || !std::isfinite(vmax) ||
      !(a > 0) || !(T > 0) || !(vmax > 0) || !(beta_min > 0) || !(beta_min <= beta) ||
      !(beta <= 1)) {
    return {0.0, false, std::numeric_limits<double>::quiet_NaN()};
  }
  const double e = x1 - p;
  // 1. The exact root, when it lands on the target at a velocity the next period can absorb.
  const CorrectionResult r = correct_type2(e / T, u, a, T);
  const double v1 = l.distance_correction ? r.v_new_mm_s : e / T;
  if (r.exact && std::fabs(v1 - V) <= 0.5 * a * T && std::fabs(v1) <= vmax) {
    return {v1, true, e - type2_distance(v1, u, a, T)};
  }
  // 2. The braking curve: the root of φ(v) = (v − V) − σ(e − d₂(v)), φ strictly increasing.
  const double ab = std::clamp(a - std::fabs(A), beta_min * a, beta * a);
  auto phi = [&](double v) { return (v - V) - braking_speed(e - type2_distance(v, u, a, T), ab); };
  const double lo = u - a * T, hi = u + a * T;
  double v;
  if (phi(hi) <= 0) {  // ramps up all period: d₂ = d₂(hi) for every v ≥ hi
    v = V + braking_speed(e - type2_distance(hi, u, a, T), ab);
  } else if (phi(lo) >= 0) {  // ramps down all period
    v = V + braking_speed(e - type2_distance(lo, u, a, T), ab);
  } else {
    double a_lo = lo, a_hi = hi;
    for (int i = 0; i < 100 && a_hi - a_lo > 1e-12 * (1.0 + std::fabs(a_hi)); ++i) {
      const double mid = 0.5 * (a_lo + a_hi);
      (phi(mid) < 0 ? a_lo : a_hi) = mid;
    }
    v = 0.5 * (a_lo + a_hi);
  }
  v = std::clamp(v, -vmax, vmax);
  return {v, false, e - type2_distance(v, u, a, T)};
}

}  // namespace ipamacs::controller
