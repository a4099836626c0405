#include "controller/position_tracking.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "controller/velocity_correction.h"

namespace ipamacs::controller {

double braking_speed(double e_mm, double a_brake_mm_s2) {
  return std::copysign(std::sqrt(2.0 * a_brake_mm_s2 * std::fabs(e_mm)), e_mm);
}

std::array<double, kPreviewBlocks> preview_times(double period_s) {
  std::array<double, kPreviewBlocks> t{};
  const double block = std::max(period_s, 0.02);
  t[0] = period_s;
  for (int k = 1; k < kPreviewBlocks; ++k) t[k] = t[k - 1] + block;
  return t;
}

namespace {

constexpr int kN = kPreviewBlocks;

// Whether the preview's target out-accelerates a: |Δ²x*|/B² > a at three block ends or more
// (a corner, a velocity step at a pattern's end, gives one or two: case 2 rounds it as before).
// A preview with a value that is not finite plans nothing (cases 1 and 2 on x₁, V, A).
bool out_accelerates(const TrackingPreview& q, double a) {
  for (int k = 0; k < kN; ++k) {
    if (!std::isfinite(q.target_mm[k]) || !std::isfinite(q.times_s[k])) return false;  // no plan
  }
  int beyond = 0;
  for (int k = 2; k < kN; ++k) {
    const double h1 = q.times_s[k - 1] - q.times_s[k - 2], h2 = q.times_s[k] - q.times_s[k - 1];
    if (!(h1 > 0) || !(h2 > 0)) return false;
    const double d2 = 2.0 *
                      ((q.target_mm[k] - q.target_mm[k - 1]) / h2 -
                       (q.target_mm[k - 1] - q.target_mm[k - 2]) / h1) /
                      (h1 + h2);
    if (std::fabs(d2) > a && ++beyond >= 3) return true;
  }
  return false;
}

// Case 3's plan: the first block's acceleration α₀ of argmin ‖Mα − r‖², |α_k| ≤ a (header).
double plan_first_acceleration(const TrackingPreview& q, double p, double u, double a) {
  std::array<double, kN> h{}, r{};
  for (int k = 0; k < kN; ++k) {
    h[k] = q.times_s[k] - (k > 0 ? q.times_s[k - 1] : 0.0);
    r[k] = q.target_mm[k] - p - u * q.times_s[k];
  }
  // M[k][j] = h_j²/2 + h_j·(t_k − t_j) for j ≤ k; H = MᵀM, b = Mᵀr.
  std::array<std::array<double, kN>, kN> M{}, H{};
  for (int k = 0; k < kN; ++k) {
    for (int j = 0; j <= k; ++j) M[k][j] = 0.5 * h[j] * h[j] + h[j] * (q.times_s[k] - q.times_s[j]);
  }
  std::array<double, kN> b{};
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      double sum = 0.0;
      for (int k = 0; k < kN; ++k) sum += M[k][i] * M[k][j];
      H[i][j] = sum;
    }
    double sum = 0.0;
    for (int k = 0; k < kN; ++k) sum += M[k][i] * r[k];
    b[i] = sum;
  }
  // Jacobi scaling, α_i = β_i/s_i with s_i = √H_ii: a first block of one period at 1 kHz
  // weighs 10⁻³ of the others, and unscaled its α₀ would barely move in the iterations.
  std::array<double, kN> scale{}, bound{};
  for (int i = 0; i < kN; ++i) scale[i] = H[i][i] > 0 ? std::sqrt(H[i][i]) : 1.0;
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) H[i][j] /= scale[i] * scale[j];
    b[i] /= scale[i];
    bound[i] = a * scale[i];
  }
  const auto times_h = [&](const std::array<double, kN>& x) {
    std::array<double, kN> y{};
    for (int i = 0; i < kN; ++i) {
      double sum = 0.0;
      for (int j = 0; j < kN; ++j) sum += H[i][j] * x[j];
      y[i] = sum;
    }
    return y;
  };
  // The Lipschitz constant of the gradient: H's largest eigenvalue (power iteration, H ⪰ 0).
  std::array<double, kN> w{};
  w.fill(1.0 / std::sqrt(static_cast<double>(kN)));
  double lambda = 0.0;
  for (int it = 0; it < 40; ++it) {
    const std::array<double, kN> y = times_h(w);
    double norm = 0.0;
    for (double v : y) norm += v * v;
    norm = std::sqrt(norm);
    if (!(norm > 0)) break;
    lambda = norm;  // ‖Hw‖, ‖w‖ = 1
    for (int i = 0; i < kN; ++i) w[i] = y[i] / norm;
  }
  if (!(lambda > 0)) return 0.0;
  const double step = 1.0 / (1.1 * lambda);  // below 1/λ_max: the estimate comes from below
  // FISTA on ½αᵀHα − bᵀα over the box.
  std::array<double, kN> x{}, y{}, x_prev{};
  double t = 1.0;
  for (int it = 0; it < 300; ++it) {
    const std::array<double, kN> g = times_h(y);
    x_prev = x;
    for (int i = 0; i < kN; ++i) {
      x[i] = std::clamp(y[i] - step * (g[i] - b[i]), -bound[i], bound[i]);
    }
    const double t_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
    for (int i = 0; i < kN; ++i) y[i] = x[i] + (t - 1.0) / t_next * (x[i] - x_prev[i]);
    t = t_next;
  }
  return x[0] / scale[0];
}

}  // namespace

TrackingCommand track_position(const TrackingState& s, const TrackingLimits& l,
                               const TrackingPreview* preview) {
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
  // 3. A target the profile cannot follow: the first step of the best feasible plan.
  if (preview && out_accelerates(*preview, a)) {
    const double alpha = plan_first_acceleration(*preview, p, u, a);
    // At the bound the plan wants all the card can do: ask for more than a period's worth, so
    // the card ramps on every servo cycle of the period (asked for exactly a·T, a card that
    // steps its ramp on servo cycles reaches it one cycle early in some periods and holds:
    // at 1 kHz and 409.6 µs cycles 2 or 3 per period, 55 of 60 mm/s² on average).
    const double reach = std::fabs(alpha) >= a * (1 - 1e-9) ? 1.5 : 1.0;
    const double v = std::clamp(u + reach * alpha * T, -vmax, vmax);
    return {v, false, e - type2_distance(v, u, a, T)};
  }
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
