#include "model/linear_drive_solution.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "model/backlash.h"

namespace ipamacs::model {

std::optional<LinearDriveSolution> LinearDriveSolution::make(const DriveParams& p) {
  LinearDriveSolution s;
  s.r_ = p.resistance_ohm;
  s.l_ = p.inductance_h;
  s.ke_ = p.back_emf_v_s_per_rad;
  s.km_ = p.torque_constant_nm_per_a;
  s.j_ = p.total_inertia_kg_m2();
  s.mu_ = p.friction.viscous_nm_s_per_rad;
  // A = [[a, b], [c, d]]; real distinct eigenvalues iff (a − d)² + 4·b·c > 0.
  const double a = -s.r_ / s.l_, b = -s.ke_ / s.l_, c = s.km_ / s.j_, d = -s.mu_ / s.j_;
  const double disc = (a - d) * (a - d) + 4.0 * b * c;
  const double root = std::sqrt(std::max(disc, 0.0));
  if (!(disc > 1e-12 * (a + d) * (a + d))) return std::nullopt;  // complex or repeated
  s.lambda_[0] = 0.5 * (a + d + root);                           // slow (mechanical)
  s.lambda_[1] = 0.5 * (a + d - root);                           // fast (electrical)
  if (!(s.lambda_[0] < 0.0)) return std::nullopt;
  // Eigenvector for λ: (b, λ − a) (b = −Ke/L ≠ 0).
  Eigen::Matrix2d v;
  v << b, b, s.lambda_[0] - a, s.lambda_[1] - a;
  const Eigen::Matrix2d v_inv = v.inverse();
  for (int k = 0; k < 2; ++k) {
    for (int row = 0; row < 2; ++row) {
      s.v_[row][k] = v(row, k);
      s.v_inv_[k][row] = v_inv(k, row);
    }
  }
  return s;
}

const LinearDriveSolution::Exponentials& LinearDriveSolution::exponentials(double h) const {
  // Interval lengths that differ only by the rounding of k·T are the same interval.
  for (Exponentials& e : cache_) {
    if (std::fabs(h - e.h) <= 1e-13 * h) {
      ++e.hits;
      return e;
    }
  }
  // Evict the less used slot; on a tie the one filled last (a one-off length).
  int slot = cache_[0].hits < cache_[1].hits ? 0 : 1;
  if (cache_[0].hits == cache_[1].hits) slot = last_filled_;
  last_filled_ = slot;
  Exponentials& e = cache_[slot];
  e.h = h;
  e.hits = 1;
  for (int k = 0; k < 2; ++k) {
    const double lh = lambda_[k] * h;
    e.exp[k] = std::exp(lh);
    // (e^{λh} − 1)/λ; expm1 only where the subtraction would lose digits that matter
    // (above 1e-5 the cancellation costs at most 1e-11 relative).
    e.integral[k] = (std::fabs(lh) < 1e-5 ? std::expm1(lh) : e.exp[k] - 1.0) / lambda_[k];
  }
  return e;
}

LinearDriveSolution::Modes LinearDriveSolution::modes(const State& x0, double u_eff_v,
                                                      double opposing_nm) const {
  // Steady state of the (i, ω) subsystem, A·x_ss = −c:
  //   U − Ke·ω − R·i = 0,   Km·i − µ·ω − T = 0.
  Modes m;
  m.w_ss = (km_ * u_eff_v - r_ * opposing_nm) / (r_ * mu_ + ke_ * km_);
  m.i_ss = (u_eff_v - ke_ * m.w_ss) / r_;
  const double d0 = x0.current_a - m.i_ss, d1 = x0.omega_rad_s - m.w_ss;
  for (int k = 0; k < 2; ++k) {
    m.z[k] = v_inv_[k][0] * d0 + v_inv_[k][1] * d1;
    m.c[k] = v_[1][k] * m.z[k];
  }
  return m;
}

double LinearDriveSolution::omega_at(const Modes& m, double t) const {
  return m.w_ss + m.c[0] * std::exp(lambda_[0] * t) + m.c[1] * std::exp(lambda_[1] * t);
}

double LinearDriveSolution::angle_at(const Modes& m, double t) const {
  double a = m.w_ss * t;
  for (int k = 0; k < 2; ++k) a += m.c[k] * std::expm1(lambda_[k] * t) / lambda_[k];
  return a;
}

double LinearDriveSolution::level_time(const Modes& m, double lo, double hi, double level,
                                       double s) const {
  auto f = [&](double t) { return s * (omega_at(m, t) - level); };
  double t = 0.5 * (lo + hi);
  for (int it = 0; it < 100 && hi - lo > 1e-15 * (1.0 + hi); ++it) {
    const double ft = f(t);
    if (ft < 0.0) {
      lo = t;
    } else {
      hi = t;
    }
    const double slope = s * (m.c[0] * lambda_[0] * std::exp(lambda_[0] * t) +
                              m.c[1] * lambda_[1] * std::exp(lambda_[1] * t));
    double next = slope != 0.0 ? t - ft / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    t = next;
  }
  return hi;
}

double LinearDriveSolution::played_angle(const State& x0, double u_eff_v, double opposing_nm,
                                         double h, double half_width, double* play_output) const {
  const Modes md = modes(x0, u_eff_v, opposing_nm);
  const double t_ext = extremum_time(md, h);
  const double cuts[3] = {0.0, t_ext > 0.0 ? t_ext : h, h};
  double y = *play_output;
  double angle = 0.0;
  for (int piece = 0; piece < 2; ++piece) {
    const double ta = cuts[piece], tb = cuts[piece + 1];
    if (!(tb > ta)) continue;
    const double wa = omega_at(md, ta), wb = omega_at(md, tb);
    const double s = wb > wa ? 1.0 : (wb < wa ? -1.0 : 0.0);
    const double edge = y + s * half_width;  // where ω engages the play
    if (s == 0.0 || s * (wb - edge) <= 0.0) {
      // ω stays inside the band (or engages only at tb): the output holds.
      const double out = s == 0.0 ? PlayOperator::engaged_output(y, wa, half_width) : y;
      angle += out * (tb - ta);
    } else {
      const double tc = s * (wa - edge) >= 0.0 ? ta : level_time(md, ta, tb, edge, s);
      angle += y * (tc - ta) + (angle_at(md, tb) - angle_at(md, tc)) - s * half_width * (tb - tc);
    }
    y = PlayOperator::engaged_output(y, wb, half_width);
  }
  *play_output = y;
  return angle;
}

double LinearDriveSolution::extremum_time(const Modes& m, double h) const {
  const double ratio = -(m.c[1] * lambda_[1]) / (m.c[0] * lambda_[0]);
  if (!(ratio > 0.0) || !std::isfinite(ratio)) return -1.0;
  const double t = std::log(ratio) / (lambda_[0] - lambda_[1]);
  return t > 0.0 && t < h ? t : -1.0;
}

LinearDriveSolution::State LinearDriveSolution::slipping(const State& x0, double u_eff_v,
                                                         double opposing_nm, double h,
                                                         int direction,
                                                         double* min_directed_speed) const {
  const Exponentials& ex = exponentials(h);
  const Modes md = modes(x0, u_eff_v, opposing_nm);
  const double* c = md.c;
  State x{md.i_ss, md.w_ss, x0.angle_rad + md.w_ss * h};
  for (int k = 0; k < 2; ++k) {
    x.current_a += v_[0][k] * md.z[k] * ex.exp[k];
    x.omega_rad_s += c[k] * ex.exp[k];
    x.angle_rad += c[k] * ex.integral[k];
  }
  if (min_directed_speed) {
    const double s = direction;
    double m = std::min(s * x0.omega_rad_s, s * x.omega_rad_s);
    // An interior extremum needs ω̇ to change sign between the ends.
    const double acc0 = c[0] * lambda_[0] + c[1] * lambda_[1];
    const double acc1 = c[0] * lambda_[0] * ex.exp[0] + c[1] * lambda_[1] * ex.exp[1];
    if (acc0 * acc1 < 0.0) {
      const double t_star = extremum_time(md, h);
      if (t_star > 0.0) m = std::min(m, s * omega_at(md, t_star));
    }
    *min_directed_speed = m;
  }
  return x;
}

double LinearDriveSolution::stop_time(const State& x0, double u_eff_v, double opposing_nm, double h,
                                      int direction) const {
  const Modes md = modes(x0, u_eff_v, opposing_nm);
  const double s = direction;
  auto f = [&](double t) { return s * omega_at(md, t); };
  auto df = [&](double t) {
    return s * (md.c[0] * lambda_[0] * std::exp(lambda_[0] * t) +
                md.c[1] * lambda_[1] * std::exp(lambda_[1] * t));
  };
  const double t_ext = extremum_time(md, h);  // the one possible extremum of ω
  // Bracket [lo, hi] with f(lo) > 0 ≥ f(hi), f monotone on it.
  double lo = 0.0, hi = h;
  if (f(0.0) > 0.0) {
    if (t_ext > 0.0 && f(t_ext) <= 0.0) hi = t_ext;
  } else {
    if (t_ext < 0.0) return 0.0;  // starts at 0 with no rise: stops at once
    lo = t_ext;                   // rises to the maximum first
  }
  if (!(f(lo) > 0.0)) return lo;
  if (f(hi) > 0.0) return h + 1.0;  // keeps its sign
  double t = 0.5 * (lo + hi);
  for (int it = 0; it < 100 && hi - lo > 1e-15 * (1.0 + h); ++it) {
    const double ft = f(t);
    if (ft > 0.0) {
      lo = t;
    } else {
      hi = t;
    }
    const double slope = df(t);
    double next = slope != 0.0 ? t - ft / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket
    t = next;
  }
  return hi;  // the side where ω has reached (or just passed) zero
}

double LinearDriveSolution::stuck_current(double i0, double u_eff_v, double h) const {
  const double i_ss = u_eff_v / r_;
  return i_ss + (i0 - i_ss) * std::exp(-r_ * h / l_);
}

}  // namespace ipamacs::model
