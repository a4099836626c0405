#include "tuning/loop_analysis.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>

#include "core/number_format.h"

namespace ipamacs::tuning {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

using Poly = std::vector<double>;  // coefficients in ascending powers of q = z⁻¹

Poly multiply(const Poly& a, const Poly& b) {
  Poly c(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}

std::complex<double> evaluate(const Poly& p, std::complex<double> q) {
  std::complex<double> v = 0.0;
  for (std::size_t i = p.size(); i-- > 0;) v = v * q + p[i];
  return v;
}

// The loop of the header comment as polynomials in q: L = K·N/Dn.
struct LoopPolys {
  double K = 0.0;  // G/T₀
  Poly N, Dn;
  // For the step response.
  double ci = 0.0, cd = 0.0, alpha = 1.0, D = 0.0;
  bool lowpass = false;
};

double window_delay_s(const SmoothingCase& c, double T, double spacing) {
  const auto per_period = static_cast<std::size_t>(std::lround(T / spacing));
  std::size_t n = c.samples == 0 ? per_period : std::min(c.samples, per_period);
  n = std::max<std::size_t>(n, 1);
  return 0.5 * static_cast<double>(n - 1) * spacing;
}

LoopPolys loop_polys(const controller::ForcePidGains& g, const SmoothingCase& c, double T,
                     double T0, double spacing, int delay_periods) {
  LoopPolys L;
  L.K = g.g / T0;
  L.ci = std::isfinite(g.ti) ? T / (g.ti * T0) : 0.0;
  L.cd = g.td / T;
  L.D = window_delay_s(c, T, spacing);
  L.lowpass = c.kind == controller::SmoothingKind::kLowPass;
  L.alpha = L.lowpass ? T / (1.0 / (2.0 * kPi * c.cutoff_hz) + T) : 1.0;
  // PID = (G/T₀)·((1 − q)·(1 + c_d·(1 − q)) + c_i)/(1 − q); without integral (Ti = ∞) the
  // (1 − q) cancels, and must, or the closed loop would show its unobservable pole at z = 1.
  const Poly nc =
      L.ci > 0.0 ? Poly{1.0 + L.cd + L.ci, -(1.0 + 2.0 * L.cd), L.cd} : Poly{1.0 + L.cd, -L.cd};
  const Poly dc = L.ci > 0.0 ? Poly{1.0, -1.0} : Poly{1.0};
  Poly np(static_cast<std::size_t>(std::max(0, delay_periods)), 0.0);
  np.insert(np.end(), {0.0, T - L.D, L.D});  // q^(1+d)·(T − D + D·q)
  const Poly dp = {1.0, -1.0};
  const Poly nh = {L.alpha}, dh = L.lowpass ? Poly{1.0, -(1.0 - L.alpha)} : Poly{1.0};
  L.N = multiply(multiply(nc, np), nh);
  L.Dn = multiply(multiply(dc, dp), dh);
  return L;
}

std::string number(double v) { return core::format("%g", v); }

}  // namespace

std::string SmoothingCase::text() const {
  const std::string n = samples == 0 ? std::string("all") : std::to_string(samples);
  switch (kind) {
    case controller::SmoothingKind::kMean:
      return "mean " + n;
    case controller::SmoothingKind::kMedian:
      return "median " + n;
    case controller::SmoothingKind::kLowPass:
      return "lowpass " + number(cutoff_hz) + " Hz (on the mean " + n + ")";
  }
  return "?";
}

LinearLoop analyse_linear_loop(const controller::ForcePidGains& g, const SmoothingCase& c, double T,
                               double T0, double spacing, int delay_periods) {
  const LoopPolys P = loop_polys(g, c, T, T0, spacing, delay_periods);
  LinearLoop r;
  auto L = [&](double w) {
    const std::complex<double> q = std::polar(1.0, -w * T);
    return P.K * evaluate(P.N, q) / evaluate(P.Dn, q);
  };
  // Scan from far below the PI zero to Nyquist, unwrapping the phase (−180° at DC: the PI's
  // integral and the stage's integrator).
  const double w_lo = 1e-4, w_hi = kPi / T;
  const int steps = 40000;
  double prev_w = w_lo, prev_mag = std::abs(L(w_lo)), prev_phase = std::arg(L(w_lo));
  if (prev_phase > 0.0) prev_phase -= 2.0 * kPi;
  double wc = kNaN, phase_c = kNaN;
  double w180 = kNaN, mag180 = kNaN;
  for (int i = 1; i <= steps; ++i) {
    const double w = w_lo * std::pow(w_hi / w_lo, static_cast<double>(i) / steps);
    const std::complex<double> l = L(w);
    const double mag = std::abs(l);
    double phase = std::arg(l);
    while (phase - prev_phase > kPi) phase -= 2.0 * kPi;
    while (phase - prev_phase < -kPi) phase += 2.0 * kPi;
    if (prev_mag >= 1.0 && mag < 1.0) {  // gain crossover (the last one wins)
      const double f = (prev_mag - 1.0) / (prev_mag - mag);
      wc = prev_w + f * (w - prev_w);
      phase_c = prev_phase + f * (phase - prev_phase);
      w180 = kNaN;  // look for the phase crossover above this crossover
    }
    // At Nyquist L is real: a phase of exactly −180° there (within rounding) is a crossover.
    if (std::isfinite(wc) && std::isnan(w180) && prev_phase > -kPi && phase <= -kPi + 1e-9) {
      const double f = (prev_phase + kPi) / (prev_phase - phase);
      w180 = prev_w + f * (w - prev_w);
      mag180 = prev_mag + f * (mag - prev_mag);
    }
    prev_w = w;
    prev_mag = mag;
    prev_phase = phase;
  }
  r.crossover_hz = wc / (2.0 * kPi);
  r.phase_margin_deg = (phase_c + kPi) * 180.0 / kPi;
  r.phase_crossover_hz = std::isfinite(w180) ? w180 / (2.0 * kPi) : kNaN;
  r.gain_margin = std::isfinite(w180) ? 1.0 / mag180 : kInf;
  r.critical_g = g.g * r.gain_margin;
  // Closed-loop poles: Dn + K·N = 0 in q, i.e. z^m·(…) — a monic polynomial in z.
  Poly ch(std::max(P.N.size(), P.Dn.size()), 0.0);
  for (std::size_t i = 0; i < P.Dn.size(); ++i) ch[i] += P.Dn[i];
  for (std::size_t i = 0; i < P.N.size(); ++i) ch[i] += P.K * P.N[i];
  while (ch.size() > 1 && ch.back() == 0.0) ch.pop_back();
  const int m = static_cast<int>(ch.size()) - 1;
  r.pair_damping = 1.0;
  if (m >= 1) {
    Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(m, m);
    for (int i = 0; i < m; ++i) companion(0, i) = -ch[static_cast<std::size_t>(i) + 1] / ch[0];
    for (int i = 1; i < m; ++i) companion(i, i - 1) = 1.0;
    const Eigen::VectorXcd poles = companion.eigenvalues();
    for (int i = 0; i < m; ++i) {
      const std::complex<double> z = poles[i];
      r.largest_pole = std::max(r.largest_pole, std::abs(z));
      if (std::fabs(z.imag()) < 1e-9 || std::abs(z) == 0.0) continue;
      const std::complex<double> s = std::log(z) / T;
      const double zeta = -s.real() / std::abs(s);
      if (zeta < r.pair_damping) {
        r.pair_damping = zeta;
        r.pair_frequency_hz = std::fabs(s.imag()) / (2.0 * kPi);
      }
    }
  }
  return r;
}

std::vector<double> linear_step_response(const controller::ForcePidGains& g, const SmoothingCase& c,
                                         double T, double T0, double spacing, double preload,
                                         double reference, long periods, double max_rate_mn_s,
                                         int delay_periods) {
  const LoopPolys P = loop_polys(g, c, T, T0, spacing, delay_periods);
  std::vector<double> u_out;
  u_out.reserve(static_cast<std::size_t>(std::max(0L, periods)));
  // Commands computed in period n act in period n + d: a queue of the last d + 1.
  const std::size_t d = static_cast<std::size_t>(std::max(0, delay_periods));
  std::vector<double> queue(d + 1, 0.0);
  double y = preload, w_prev = 0.0, u_prev = preload, sum = 0.0, e_prev = 0.0;
  for (long n = 0; n < periods; ++n) {
    const double y_mean = y - P.D * w_prev;  // w_prev: what moved the stage last period
    const double u = P.lowpass ? P.alpha * y_mean + (1.0 - P.alpha) * u_prev : y_mean;
    const double e = reference - u;
    sum += e;
    const double w =
        std::clamp(P.K * (e + P.ci * sum + P.cd * (e - e_prev)), -max_rate_mn_s, max_rate_mn_s);
    u_out.push_back(u);
    std::rotate(queue.begin(), queue.begin() + 1, queue.end());
    queue.back() = w;
    const double acting = queue.front();  // computed d periods ago
    y += T * acting;
    w_prev = acting;
    u_prev = u;
    e_prev = e;
  }
  return u_out;
}

}  // namespace ipamacs::tuning
