#include "tuning/loop_analysis.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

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

// a += s·q^shift·b
void add_scaled(Poly& a, const Poly& b, double s, std::size_t shift) {
  if (a.size() < b.size() + shift) a.resize(b.size() + shift, 0.0);
  for (std::size_t i = 0; i < b.size(); ++i) a[i + shift] += s * b[i];
}

std::complex<double> evaluate(const Poly& p, std::complex<double> q) {
  std::complex<double> v = 0.0;
  for (std::size_t i = p.size(); i-- > 0;) v = v * q + p[i];
  return v;
}

std::size_t window_samples(const SmoothingCase& c, double T, double spacing) {
  const auto per_period = static_cast<std::size_t>(std::lround(T / spacing));
  const std::size_t n = c.samples == 0 ? per_period : std::min(c.samples, per_period);
  return std::max<std::size_t>(n, 1);
}

// The exact sampled-data plant of the header comment in state-space form.
struct Discrete {
  Eigen::MatrixXd Phi;     // Φ(T)
  Eigen::VectorXd G0, G1;  // Γ(T − δ), Φ(T − δ)·Γ(δ)
  std::size_t Nd = 0;      // whole periods of the delay
  struct Tap {             // one DAQ sample of the window
    std::size_t j = 1;     // from x_{n−j}
    Eigen::RowVectorXd c;  // C·Φ(σ)
    double alpha = 0.0;    // on w_{n−j−N_d−1}
    double beta = 0.0;     // on w_{n−j−N_d}
  };
  std::vector<Tap> taps;
  Eigen::VectorXd rest;  // the state at rest for y = 1 (every section's output 1)
};

// ẋ = A·x + B·w: x[0] = y (ẏ = w), then the amplifier's sections as in model/low_pass_filter.h
// (second order: output o and o'/ω_c; first order: output), output C = the last section's.
struct Continuous {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  Eigen::VectorXd rest;  // the state at rest for y = 1: every output 1, every o'/ω_c 0
};

Continuous continuous_plant(const LoopPlant& p) {
  const int na = p.amplifier_cutoff_hz > 0.0 ? p.amplifier_order : 0;
  const int n = 1 + na;
  Continuous s{Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n), Eigen::RowVectorXd::Zero(n),
               Eigen::VectorXd::Ones(n)};
  s.B(0) = 1.0;
  const double wc = 2.0 * kPi * p.amplifier_cutoff_hz;
  int in = 0, k = 1;  // index of the section input, next free state
  for (int sec = 1; sec <= na / 2; ++sec) {
    const double zeta = std::sin((2.0 * sec - 1.0) * kPi / (2.0 * na));
    s.A(k, k + 1) = wc;   // o' = ω_c·v
    s.A(k + 1, in) = wc;  // v' = ω_c·(in − o) − 2ζ·ω_c·v
    s.A(k + 1, k) = -wc;
    s.A(k + 1, k + 1) = -2.0 * zeta * wc;
    s.rest(k + 1) = 0.0;
    in = k;
    k += 2;
  }
  if (na % 2 == 1) {
    s.A(k, in) = wc;  // o' = ω_c·(in − o)
    s.A(k, k) = -wc;
    in = k;
  }
  s.C(in) = 1.0;
  return s;
}

// Φ(h), Γ(h): closed forms without amplifier (Φ = 1, Γ = h, exact), else from the exponential
// of the augmented matrix.
void phi_gamma(const Continuous& s, double h, Eigen::MatrixXd& Phi, Eigen::VectorXd& Gam) {
  const Eigen::Index n = s.A.rows();
  if (n == 1) {
    Phi = Eigen::MatrixXd::Constant(1, 1, 1.0);
    Gam = Eigen::VectorXd::Constant(1, h);
    return;
  }
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  m.topLeftCorner(n, n) = s.A * h;
  m.topRightCorner(n, 1) = s.B * h;
  const Eigen::MatrixXd e = m.exp();
  Phi = e.topLeftCorner(n, n);
  Gam = e.topRightCorner(n, 1);
}

Discrete discretise(const LoopPlant& p, const SmoothingCase& c, double T, double spacing) {
  p.validate();
  const Continuous s = continuous_plant(p);
  Discrete d;
  // D = N_d·T + δ; a δ within rounding of T is a whole period more.
  double whole = std::floor(p.command_delay_s / T);
  double delta = p.command_delay_s - whole * T;
  if (delta > T * (1.0 - 1e-12)) {
    whole += 1.0;
    delta = 0.0;
  }
  d.Nd = static_cast<std::size_t>(whole);
  Eigen::MatrixXd PhiA, PhiB;
  Eigen::VectorXd GamA, GamB;
  phi_gamma(s, T, d.Phi, GamA);
  phi_gamma(s, T - delta, PhiA, d.G0);
  phi_gamma(s, delta, PhiB, GamB);
  d.G1 = PhiA * GamB;
  const std::size_t N = window_samples(c, T, spacing);
  for (std::size_t i = 0; i < N; ++i) {
    const double si = p.sample_age_s + static_cast<double>(i) * spacing;
    Discrete::Tap tap;
    tap.j = static_cast<std::size_t>(std::floor(si / T)) + 1;
    const double sigma = static_cast<double>(tap.j) * T - si;
    Eigen::MatrixXd Ps;
    Eigen::VectorXd Gs;
    phi_gamma(s, sigma, Ps, Gs);
    tap.c = s.C * Ps;
    if (sigma <= delta) {
      tap.alpha = s.C * Gs;
    } else {
      Eigen::MatrixXd Pr;
      Eigen::VectorXd Gr;
      phi_gamma(s, sigma - delta, Pr, Gr);
      tap.alpha = s.C * (Pr * GamB);
      tap.beta = s.C * Gr;
    }
    d.taps.push_back(tap);
  }
  d.rest = s.rest;
  return d;
}

SampledPlant plant_polys(const Discrete& d) {
  const Eigen::Index n = d.Phi.rows();
  // Faddeev–LeVerrier: Δ(q) = det(I − qΦ) = Σ c_k q^k, adj(I − qΦ) = Σ E_k q^k,
  // E_0 = I, c_k = −tr(Φ·E_{k−1})/k, E_k = Φ·E_{k−1} + c_k·I.
  Poly det(static_cast<std::size_t>(n) + 1, 0.0);
  det[0] = 1.0;
  std::vector<Eigen::MatrixXd> E{Eigen::MatrixXd::Identity(n, n)};
  for (Eigen::Index k = 1; k <= n; ++k) {
    const Eigen::MatrixXd PE = d.Phi * E.back();
    det[static_cast<std::size_t>(k)] = -PE.trace() / static_cast<double>(k);
    if (k < n) E.push_back(PE + det[static_cast<std::size_t>(k)] * Eigen::MatrixXd::Identity(n, n));
  }
  // adj·(Γ₀ + Γ₁q) as a polynomial vector: Σ_k q^k·E_k·Γ₀ + q^{k+1}·E_k·Γ₁.
  std::vector<Eigen::VectorXd> adjg(static_cast<std::size_t>(n) + 1, Eigen::VectorXd::Zero(n));
  for (std::size_t k = 0; k < E.size(); ++k) {
    adjg[k] += E[k] * d.G0;
    adjg[k + 1] += E[k] * d.G1;
  }
  SampledPlant P;
  P.den = det;
  const double w = 1.0 / static_cast<double>(d.taps.size());
  for (const Discrete::Tap& t : d.taps) {
    const std::size_t shift = t.j + d.Nd;
    Poly term(adjg.size(), 0.0);
    for (std::size_t k = 0; k < adjg.size(); ++k) term[k] = t.c.dot(adjg[k]);
    add_scaled(P.num, term, w, shift + 1);
    add_scaled(P.num, det, w * t.alpha, shift + 1);
    add_scaled(P.num, det, w * t.beta, shift);
  }
  while (P.num.size() > 1 && P.num.back() == 0.0) P.num.pop_back();
  return P;
}

// The loop of the header comment as polynomials in q: L = K·N/Dn.
struct LoopPolys {
  double K = 0.0;  // G/T₀
  Poly N, Dn;
  double ci = 0.0, cd = 0.0, alpha = 1.0;
  bool lowpass = false;
};

LoopPolys loop_polys(const controller::ForcePidGains& g, const SmoothingCase& c, double T,
                     double T0, const SampledPlant& plant) {
  LoopPolys L;
  L.K = g.g / T0;
  L.ci = std::isfinite(g.ti) ? T / (g.ti * T0) : 0.0;
  L.cd = g.td / T;
  L.lowpass = c.kind == controller::SmoothingKind::kLowPass;
  L.alpha = L.lowpass ? T / (1.0 / (2.0 * kPi * c.cutoff_hz) + T) : 1.0;
  // PID = (G/T₀)·((1 − q)·(1 + c_d·(1 − q)) + c_i)/(1 − q); without integral (Ti = ∞) the
  // (1 − q) cancels, and must, or the closed loop would show its unobservable pole at z = 1.
  const Poly nc =
      L.ci > 0.0 ? Poly{1.0 + L.cd + L.ci, -(1.0 + 2.0 * L.cd), L.cd} : Poly{1.0 + L.cd, -L.cd};
  const Poly dc = L.ci > 0.0 ? Poly{1.0, -1.0} : Poly{1.0};
  const Poly nh = {L.alpha}, dh = L.lowpass ? Poly{1.0, -(1.0 - L.alpha)} : Poly{1.0};
  L.N = multiply(multiply(nc, plant.num), nh);
  L.Dn = multiply(multiply(dc, plant.den), dh);
  return L;
}

std::string number(double v) { return core::format("%g", v); }

}  // namespace

void LoopPlant::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("loop plant: " + what); };
  if (!(command_delay_s >= 0.0) || !std::isfinite(command_delay_s)) {
    fail("command_delay_s must be a finite number >= 0");
  }
  if (!(amplifier_cutoff_hz >= 0.0) || !std::isfinite(amplifier_cutoff_hz)) {
    fail("amplifier_cutoff_hz must be a finite number >= 0 (0: none)");
  }
  if (amplifier_cutoff_hz > 0.0 && (amplifier_order < 1 || amplifier_order > 8)) {
    fail("amplifier_order must be 1 … 8");
  }
  if (!(sample_age_s >= 0.0) || !std::isfinite(sample_age_s)) {
    fail("sample_age_s must be a finite number >= 0");
  }
}

std::string LoopPlant::text() const {
  std::string t = command_delay_s > 0.0 ? "delay " + number(command_delay_s * 1e3) + " ms"
                                        : std::string("no delay");
  t += amplifier_cutoff_hz > 0.0 ? ", amplifier " + number(amplifier_cutoff_hz) + " Hz order " +
                                       std::to_string(amplifier_order)
                                 : std::string(", no amplifier");
  if (sample_age_s > 0.0) t += ", sample age " + number(sample_age_s * 1e3) + " ms";
  return t;
}

std::complex<double> SampledPlant::at(double f_hz, double T) const {
  const std::complex<double> q = std::polar(1.0, -2.0 * kPi * f_hz * T);
  return evaluate(num, q) / evaluate(den, q);
}

SampledPlant sampled_plant(const LoopPlant& plant, const SmoothingCase& c, double T,
                           double spacing) {
  return plant_polys(discretise(plant, c, T, spacing));
}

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
  return analyse_linear_loop(g, c, T, T0, spacing,
                             LoopPlant{std::max(0, delay_periods) * T, 0.0, 2, 0.0});
}

LinearLoop analyse_linear_loop(const controller::ForcePidGains& g, const SmoothingCase& c, double T,
                               double T0, double spacing, const LoopPlant& plant) {
  const LoopPolys P = loop_polys(g, c, T, T0, sampled_plant(plant, c, T, spacing));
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
  // The last −180° crossing below the gain crossover: where the phase margin is negative
  // (an unstable loop), that is the gain margin's crossing (GM < 1).
  double w180_below = kNaN, mag180_below = kNaN, last180 = kNaN, last180_mag = kNaN;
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
      w180_below = last180;
      mag180_below = last180_mag;
    }
    // At Nyquist L is real: a phase of exactly −180° there (within rounding) is a crossover.
    if (prev_phase > -kPi && phase <= -kPi + 1e-9) {
      const double f = (prev_phase + kPi) / (prev_phase - phase);
      last180 = prev_w + f * (w - prev_w);
      last180_mag = prev_mag + f * (mag - prev_mag);
    }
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
  if (std::isnan(w180) && phase_c < -kPi && std::isfinite(w180_below)) {
    w180 = w180_below;
    mag180 = mag180_below;
  }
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
  return linear_step_response(g, c, T, T0, spacing, preload, reference, periods, max_rate_mn_s,
                              LoopPlant{std::max(0, delay_periods) * T, 0.0, 2, 0.0});
}

std::vector<double> linear_step_response(const controller::ForcePidGains& g, const SmoothingCase& c,
                                         double T, double T0, double spacing, double preload,
                                         double reference, long periods, double max_rate_mn_s,
                                         const LoopPlant& plant) {
  const Discrete d = discretise(plant, c, T, spacing);
  const LoopPolys P = loop_polys(g, c, T, T0, SampledPlant{{0.0}, {1.0}});  // gains and filter
  const std::size_t count = static_cast<std::size_t>(std::max(0L, periods));
  std::vector<double> u_out;
  u_out.reserve(count);
  // The state-space form of the header comment in the time domain: x_m for m ≤ 0 is the plant
  // at rest at the preload, w_m = 0 for m < 0 (w_at, x_at below).
  std::vector<Eigen::VectorXd> x(count + 1);
  x[0] = preload * d.rest;
  std::vector<double> w(count, 0.0);
  auto w_at = [&](long m) { return m >= 0 ? w[static_cast<std::size_t>(m)] : 0.0; };
  auto x_at = [&](long m) -> const Eigen::VectorXd& {
    return x[static_cast<std::size_t>(std::max(0L, m))];
  };
  const long Nd = static_cast<long>(d.Nd);
  const double inv_n = 1.0 / static_cast<double>(d.taps.size());
  double u_prev = preload, sum = 0.0, e_prev = 0.0;
  for (long n = 0; n < periods; ++n) {
    double y_mean = 0.0;
    for (const Discrete::Tap& t : d.taps) {
      const long j = static_cast<long>(t.j);
      y_mean += t.c.dot(x_at(n - j)) + t.alpha * w_at(n - j - Nd - 1) + t.beta * w_at(n - j - Nd);
    }
    y_mean *= inv_n;
    const double u = P.lowpass ? P.alpha * y_mean + (1.0 - P.alpha) * u_prev : y_mean;
    const double e = reference - u;
    sum += e;
    w[static_cast<std::size_t>(n)] =
        std::clamp(P.K * (e + P.ci * sum + P.cd * (e - e_prev)), -max_rate_mn_s, max_rate_mn_s);
    u_out.push_back(u);
    x[static_cast<std::size_t>(n) + 1] =
        d.Phi * x[static_cast<std::size_t>(n)] + d.G0 * w_at(n - Nd) + d.G1 * w_at(n - Nd - 1);
    u_prev = u;
    e_prev = e;
  }
  return u_out;
}

}  // namespace ipamacs::tuning
