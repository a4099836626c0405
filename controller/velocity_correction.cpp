#include "controller/velocity_correction.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ipamacs::controller {
namespace {

bool valid_arguments(double v_ref, double v_act, double a, double frame) {
  return std::isfinite(v_ref) && std::isfinite(v_act) && std::isfinite(a) && std::isfinite(frame) &&
         a > 0 && frame > 0;
}

CorrectionResult invalid_result(double v_ref) {
  return {v_ref, false, std::numeric_limits<double>::quiet_NaN()};
}

double sign_of(double x) { return x < 0 ? -1.0 : 1.0; }

// The root of A·v² + B·v + C = 0 closer to `prefer`, computed without cancellation. The caller
// knows a root exists, so a discriminant that rounding made slightly negative counts as zero.
double root_closer_to(double A, double B, double C, double prefer) {
  if (A == 0) return B != 0 ? -C / B : prefer;
  const double disc = std::max(0.0, B * B - 4 * A * C);
  const double q = -0.5 * (B + sign_of(B) * std::sqrt(disc));
  if (q == 0) return 0;  // B = 0 and C = 0: double root at 0
  const double r1 = q / A;
  const double r2 = C / q;
  return std::abs(r1 - prefer) <= std::abs(r2 - prefer) ? r1 : r2;
}

}  // namespace

double type2_distance(double v_new, double v_act, double a, double T) {
  const double dv = v_new - v_act;
  if (std::abs(dv) > a * T) return v_act * T + sign_of(dv) * a * T * T / 2;
  return v_new * T - dv * std::abs(dv) / (2 * a);
}

double type1_distance(double v_new, double v_act, double a, double t_exc) {
  const double dv = v_new - v_act;
  const double ramps_s = (std::abs(dv) + std::abs(v_new)) / a;
  const double t = std::max(t_exc, ramps_s);  // no cruise when the ramps do not fit
  return v_new * t - dv * std::abs(dv) / (2 * a) - v_new * std::abs(v_new) / (2 * a);
}

CorrectionResult correct_type2(double v_ref, double v_act, double accel, double frame_s) {
  if (!valid_arguments(v_ref, v_act, accel, frame_s)) return invalid_result(v_ref);
  const double a = accel;
  const double T = frame_s;
  const double target = v_ref * T;
  const double s = sign_of(v_ref - v_act);
  const double u = std::abs(v_ref - v_act);
  const double ratio = 2 * u / (a * T);  // ≤ 1 iff reachable
  CorrectionResult r;
  if (ratio <= 1) {
    r.v_new_mm_s = v_act + s * 2 * u / (1 + std::sqrt(1 - ratio));
    r.exact = true;
  } else {
    r.v_new_mm_s = v_act + s * a * T;
    r.exact = false;
  }
  r.distance_error_mm = type2_distance(r.v_new_mm_s, v_act, a, T) - target;
  return r;
}

CorrectionResult correct_type1(double v_ref, double v_act, double accel, double t_exc_s) {
  if (!valid_arguments(v_ref, v_act, accel, t_exc_s)) return invalid_result(v_ref);
  const double a = accel;
  const double t = t_exc_s;
  const double target = v_ref * t;
  CorrectionResult r;
  if (std::abs(v_act) > a * t) {  // cannot be at rest by t_exc: brake at once
    r.v_new_mm_s = 0;
    r.exact = false;
    r.distance_error_mm = type1_distance(0, v_act, a, t) - target;
    return r;
  }
  const double v_lo = (v_act - a * t) / 2;
  const double v_hi = (v_act + a * t) / 2;
  const double d_lo = type1_distance(v_lo, v_act, a, t);
  const double d_hi = type1_distance(v_hi, v_act, a, t);
  if (target > d_hi || target < d_lo) {  // no real root: the triangular extreme
    r.v_new_mm_s = target > d_hi ? v_hi : v_lo;
    r.exact = false;
    r.distance_error_mm = type1_distance(r.v_new_mm_s, v_act, a, t) - target;
    return r;
  }
  // Pick the sign case from the breakpoints v_new = min(0, v_act) ≤ max(0, v_act) (d₁ is
  // non-decreasing), then d₁ = v·t − sΔ·(v − v_act)²/(2a) − sv·v²/(2a) with the case's signs.
  const double b_low = std::min(0.0, v_act);
  const double b_high = std::max(0.0, v_act);
  double s_dv = 0;  // sign of v_new − v_act
  double s_v = 0;   // sign of v_new
  double lo = 0;
  double hi = 0;
  if (target <= type1_distance(b_low, v_act, a, t)) {  // P2
    s_dv = -1, s_v = -1, lo = v_lo, hi = b_low;
  } else if (target <= type1_distance(b_high, v_act, a, t)) {  // P3 or P3' (linear)
    s_dv = v_act >= 0 ? -1 : 1, s_v = -s_dv, lo = b_low, hi = b_high;
  } else {  // P1
    s_dv = 1, s_v = 1, lo = b_high, hi = v_hi;
  }
  const double A = -(s_dv + s_v) / (2 * a);
  const double B = t + s_dv * v_act / a;
  const double C = -s_dv * v_act * v_act / (2 * a) - target;
  // B = 0 only in the degenerate middle case |v_act| = a·t, where d₁ is constant over it.
  r.v_new_mm_s = std::clamp(root_closer_to(A, B, C, v_ref), lo, hi);
  r.exact = true;
  r.distance_error_mm = type1_distance(r.v_new_mm_s, v_act, a, t) - target;
  return r;
}

}  // namespace ipamacs::controller
