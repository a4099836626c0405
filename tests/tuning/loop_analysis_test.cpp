// The linearised sampled force loop against closed forms: poles, margins and the step response
// of the proportional loop, and the frequency domain agreeing with the closed-loop poles; the
// exact sampled-data plant with a fractional command delay and the amplifier against today's
// polynomial (no delay, no amplifier), the modified z-transform of a first-order lag, the
// phase of a half-period delay and the alias sum of the continuous plant.
#include "tuning/loop_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace ipamacs::tuning {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kT = 0.02, kDelta = 0.001;  // 50 Hz loop, 1 kHz DAQ

controller::ForcePidGains p_only(double g) {
  controller::ForcePidGains gains;
  gains.g = g;
  gains.ti = std::numeric_limits<double>::infinity();
  gains.td = 0.0;
  return gains;
}

TEST(LoopAnalysis, ProportionalLoopPolesAndGainMarginInClosedForm) {
  // P only, mean of the last 10 samples (D = 4.5 ms), T = T₀: L = K·q·(T/(1−q) − D), so the
  // closed loop is z² − (1 − K·(T − D))·z + K·D = 0, and at Nyquist (q = −1) L = −K·(T/2 − D):
  // a −180° crossing with gain margin 1/(K·(T/2 − D)).
  const double g = 0.3555, K = g / kT, D = 0.0045;
  const SmoothingCase mean{controller::SmoothingKind::kMean, 10, 10.0};
  const LinearLoop l = analyse_linear_loop(p_only(g), mean, kT, kT, kDelta);
  const double b = -(1.0 - K * (kT - D)), c = K * D;
  const std::complex<double> disc = std::sqrt(std::complex<double>(b * b - 4.0 * c));
  const double largest = std::max(std::abs((-b + disc) / 2.0), std::abs((-b - disc) / 2.0));
  EXPECT_NEAR(l.largest_pole, largest, 1e-12);
  EXPECT_NEAR(l.gain_margin, 1.0 / (K * (kT / 2.0 - D)), 1e-9);
  EXPECT_NEAR(l.phase_crossover_hz, 1.0 / (2.0 * kT), 1e-9);
  EXPECT_NEAR(l.critical_g, g * l.gain_margin, 1e-12);
  // |L| ≈ K/ω while ωT is small (the sampled integrator): crossover near ω_c = K = 17.8 rad/s
  // (within 5 %: at ω_c·T = 0.36 the sampled integrator's gain is 0.5 % above K/ω and the
  // window term −K·D lowers it).
  EXPECT_NEAR(l.crossover_hz, K / (2.0 * kPi), 0.05 * K / (2.0 * kPi));
}

TEST(LoopAnalysis, GainMarginPredictsThePoleLeavingTheUnitCircle) {
  // Frequency domain and closed-loop poles must agree: just below the critical G every pole
  // is inside the unit circle, just above one is outside — for the mean and the low-pass.
  const controller::ForcePidGains published;
  for (const SmoothingCase& c : {SmoothingCase{controller::SmoothingKind::kMean, 10, 10.0},
                                 SmoothingCase{controller::SmoothingKind::kLowPass, 10, 10.0}}) {
    const LinearLoop l = analyse_linear_loop(published, c, kT, kT, kDelta);
    ASSERT_TRUE(std::isfinite(l.critical_g)) << c.text();
    controller::ForcePidGains below = published, above = published;
    below.g = 0.98 * l.critical_g;
    above.g = 1.02 * l.critical_g;
    EXPECT_LT(analyse_linear_loop(below, c, kT, kT, kDelta).largest_pole, 1.0) << c.text();
    EXPECT_GT(analyse_linear_loop(above, c, kT, kT, kDelta).largest_pole, 1.0) << c.text();
  }
}

TEST(LoopAnalysis, LowPassTradesPhaseMarginForGainMarginAtNyquist) {
  // The low-pass lags at the crossover (less phase margin) and, where the phase crosses
  // −180° at Nyquist (q = −1), multiplies L by α/(2 − α): the gain margin grows by exactly
  // (2 − α)/α. α = T/(1/(2π·10 Hz) + T) = 0.5568.
  const controller::ForcePidGains published;
  const SmoothingCase mean{controller::SmoothingKind::kMean, 10, 10.0};
  const SmoothingCase lp{controller::SmoothingKind::kLowPass, 10, 10.0};
  const LinearLoop a = analyse_linear_loop(published, mean, kT, kT, kDelta);
  const LinearLoop b = analyse_linear_loop(published, lp, kT, kT, kDelta);
  const double alpha = kT / (1.0 / (2.0 * kPi * 10.0) + kT);
  EXPECT_LT(b.phase_margin_deg, a.phase_margin_deg - 5.0);
  EXPECT_NEAR(a.phase_crossover_hz, 25.0, 1e-9);
  EXPECT_NEAR(b.phase_crossover_hz, 25.0, 1e-9);
  EXPECT_NEAR(b.gain_margin / a.gain_margin, (2.0 - alpha) / alpha, 1e-9);
  // A command delay of d periods only removes phase: margins fall.
  const LinearLoop delayed = analyse_linear_loop(published, mean, kT, kT, kDelta, 1);
  EXPECT_LT(delayed.phase_margin_deg, a.phase_margin_deg - 10.0);
  EXPECT_LT(delayed.gain_margin, a.gain_margin);
}

TEST(LoopAnalysis, LinearStepResponseOfTheProportionalLoop) {
  // P only, one sample (D = 0): u_{n+1} = u_n + K·T·(r − u_n), so u_n = r − (r − u₀)(1 − K·T)^n.
  const double g = 0.3555, K = g / kT, u0 = 0.2, r = 1.0;
  const SmoothingCase one{controller::SmoothingKind::kMean, 1, 10.0};
  const std::vector<double> u = linear_step_response(p_only(g), one, kT, kT, kDelta, u0, r, 40);
  ASSERT_EQ(u.size(), 40u);
  for (std::size_t n = 0; n < u.size(); ++n) {
    EXPECT_NEAR(u[n], r - (r - u0) * std::pow(1.0 - K * kT, static_cast<double>(n)), 1e-12) << n;
  }
  // With a command delay of one period the first command acts a period later.
  const std::vector<double> d =
      linear_step_response(p_only(g), one, kT, kT, kDelta, u0, r, 3, 1e300, 1);
  EXPECT_EQ(d[1], u0);
  EXPECT_NEAR(d[2], u0 + K * kT * (r - u0), 1e-12);
}

// P(q) = ȳ/w without delay and amplifier, today's closed form q·(T − D_w + D_w·q)/(1 − q),
// evaluated at q = e^{−jωT}.
std::complex<double> todays_plant(double f_hz, double T, double Dw, int delay_periods) {
  const std::complex<double> q = std::polar(1.0, -2.0 * kPi * f_hz * T);
  return std::pow(q, 1 + delay_periods) * (T - Dw + Dw * q) / (1.0 - q);
}

TEST(LoopAnalysis, PlantWithWholePeriodDelayAndNoAmplifierIsTodaysPolynomial) {
  // δ = 0: the exact sampled-data model must reduce to today's integer-delay plant. The
  // coefficients differ from today's only by the rounding of T − Σσ_i/N (σ_i = T − iΔ), a few
  // ulp of T: 1e-15·T; the frequency response to 1e-12 relative.
  const SmoothingCase mean{controller::SmoothingKind::kMean, 10, 10.0};
  const double Dw = 0.0045;
  for (int d = 0; d <= 3; ++d) {
    const SampledPlant P = sampled_plant(LoopPlant{d * kT, 0.0, 2, 0.0}, mean, kT, kDelta);
    ASSERT_EQ(P.den.size(), 2u);
    EXPECT_EQ(P.den[0], 1.0);
    EXPECT_EQ(P.den[1], -1.0);
    ASSERT_EQ(P.num.size(), static_cast<std::size_t>(d) + 3) << d;
    for (int k = 0; k <= d; ++k) EXPECT_EQ(P.num[static_cast<std::size_t>(k)], 0.0);
    EXPECT_NEAR(P.num[static_cast<std::size_t>(d) + 1], kT - Dw, 1e-15 * kT);
    EXPECT_NEAR(P.num[static_cast<std::size_t>(d) + 2], Dw, 1e-15 * kT);
    for (double f : {0.1, 1.0, 3.0, 10.0, 24.9}) {
      const std::complex<double> want = todays_plant(f, kT, Dw, d);
      EXPECT_LT(std::abs(P.at(f, kT) - want), 1e-12 * std::abs(want)) << d << " " << f;
    }
  }
  // And the loop built on it is today's (the figures of the closed-form tests above).
  const controller::ForcePidGains published;
  const LinearLoop a = analyse_linear_loop(published, mean, kT, kT, kDelta, 1);
  const LinearLoop b = analyse_linear_loop(published, mean, kT, kT, kDelta, LoopPlant{kT, 0, 2, 0});
  EXPECT_EQ(a.phase_margin_deg, b.phase_margin_deg);
  EXPECT_EQ(a.largest_pole, b.largest_pole);
}

TEST(LoopAnalysis, FirstOrderAmplifierWithFractionalDelayIsTheModifiedZTransform) {
  // Amplifier a/(s + a) (order 1), delay D = N·T + δ = 1.3·T, one sample at t_n. The plant
  // (1/s)·a/(s + a) = 1/s − 1/(s + a), so by hand, with m = 1 − δ/T and q = z⁻¹:
  //   integrator with ZOH and delay:  q^{N+1}·((T − δ) + δ·q)/(1 − q)
  //   a/(s + a) with ZOH and delay:   q^{N+1}·((1 − e^{−amT}) + (e^{−amT} − e^{−aT})·q)
  //                                   / (1 − e^{−aT}·q)   (the modified z-transform)
  //   P = first − second/a.
  // Tolerance: Φ, Γ from a 2×2 matrix exponential (Padé, ~1e-15 relative) and the
  // Faddeev–LeVerrier polynomials; no cancellation near these frequencies: 1e-12 relative.
  const double fa = 8.0, a = 2.0 * kPi * fa, D = 1.3 * kT, delta = 0.3 * kT, m = 1.0 - delta / kT;
  const SmoothingCase one{controller::SmoothingKind::kMean, 1, 10.0};
  const SampledPlant P = sampled_plant(LoopPlant{D, fa, 1, 0.0}, one, kT, kDelta);
  for (double f : {0.2, 1.0, 4.0, 12.0, 24.0}) {
    const std::complex<double> q = std::polar(1.0, -2.0 * kPi * f * kT);
    const std::complex<double> integ = q * q * ((kT - delta) + delta * q) / (1.0 - q);
    const double em = std::exp(-a * m * kT), e1 = std::exp(-a * kT);
    const std::complex<double> lag = q * q * ((1.0 - em) + (em - e1) * q) / (1.0 - e1 * q);
    const std::complex<double> want = integ - lag / a;
    EXPECT_LT(std::abs(P.at(f, kT) - want), 1e-12 * std::abs(want)) << f;
  }
}

TEST(LoopAnalysis, HalfPeriodCommandDelayHasThePhaseOfAPureDelay) {
  // Without amplifier, one sample at t_n: the held rate delayed by δ = T/2 splits each value
  // half and half over two intervals, P_D/P_0 = q^{N_d}·(1 + q)/2 = e^{−jω(N_d·T + T/2)}·cos(ωT/2)
  // — the phase of the pure delay e^{−jωD} exactly (to rounding) at every ω below Nyquist, and
  // the gain of the held value's linear interpolation. A whole-period delay is e^{−jωD} exactly.
  const SmoothingCase one{controller::SmoothingKind::kMean, 1, 10.0};
  const SampledPlant P0 = sampled_plant(LoopPlant{}, one, kT, kDelta);
  for (double D : {0.5 * kT, 1.5 * kT, 2.0 * kT}) {
    const SampledPlant P = sampled_plant(LoopPlant{D, 0.0, 2, 0.0}, one, kT, kDelta);
    for (double f : {0.5, 2.0, 7.0, 15.0, 22.0}) {
      const double w = 2.0 * kPi * f;
      const std::complex<double> r = P.at(f, kT) / P0.at(f, kT);
      const double want_phase = std::remainder(-w * D, 2.0 * kPi);
      EXPECT_NEAR(std::remainder(std::arg(r) - want_phase, 2.0 * kPi), 0.0, 1e-12) << D << " " << f;
      const bool half = std::fabs(std::remainder(D / kT, 1.0)) > 0.25;
      EXPECT_NEAR(std::abs(r), half ? std::cos(w * kT / 2.0) : 1.0, 1e-12) << D << " " << f;
    }
  }
}

TEST(LoopAnalysis, AmplifierPlantIsTheAliasSumOfTheContinuousPlant) {
  // An independent derivation in the frequency domain: sampling m(t_n − s) of the continuous
  // plant G(s) = (1/s)·H_a(s)·e^{−sD} driven through a ZOH gives
  //   P(e^{jωT}) = (1/T)·Σ_k G(jω_k)·(1 − e^{−jω_kT})/(jω_k)·e^{−jω_k·s},  ω_k = ω + 2πk/T,
  // averaged over the window's s_i. 2nd-order Butterworth at 5 Hz, D = 1.37·T, 10 samples with
  // the newest 15 ms old (so the window reaches into the interval before: j = 2). The terms fall
  // as ω_k⁻⁴: truncated at |k| ≤ 4000 the tail is < 1e-13 of the sum; the exact model is good
  // to ~1e-14: 1e-9 relative leaves room for the sum's rounding.
  const double fa = 5.0, wc = 2.0 * kPi * fa, D = 1.37 * kT, age = 0.015;
  const SmoothingCase mean{controller::SmoothingKind::kMean, 10, 10.0};
  const SampledPlant P = sampled_plant(LoopPlant{D, fa, 2, age}, mean, kT, kDelta);
  const double zeta = std::sin(kPi / 4.0);
  for (double f : {0.3, 2.0, 6.0, 13.0, 24.5}) {
    std::complex<double> sum = 0.0;
    for (int k = -4000; k <= 4000; ++k) {
      const double wk = 2.0 * kPi * f + 2.0 * kPi * k / kT;
      const std::complex<double> s(0.0, wk);
      const std::complex<double> G = wc * wc / (s * (s * s + 2.0 * zeta * wc * s + wc * wc));
      const std::complex<double> zoh = (1.0 - std::exp(-s * kT)) / s;
      std::complex<double> window = 0.0;
      for (int i = 0; i < 10; ++i) window += std::exp(-s * (D + age + i * kDelta));
      sum += G * zoh * window / 10.0;
    }
    sum /= kT;
    EXPECT_LT(std::abs(P.at(f, kT) - sum), 1e-9 * std::abs(sum)) << f;
  }
}

TEST(LoopAnalysis, StepResponseRingsAtTheLeastDampedClosedLoopPair) {
  // The time-domain state-space run and the polynomial closed loop are two codings of the same
  // model: with the amplifier (5 Hz, 2nd order) and 1.5 periods of delay the mean-smoothed loop
  // is lightly damped; the step response's ringing (seen in Δu_n, which removes the slow PI
  // mode) must have the least-damped pair's frequency and decay. The frequency from the zero
  // crossings of Δu over 8…28 s (±1 crossing in ~120: 1 %) within 2 %; ζ from the envelope
  // of Δu's peaks 10 s apart within 10 % (the faster modes have decayed by then; the peaks
  // sample the envelope at 50 Hz, ≤ 1 % off).
  const controller::ForcePidGains published;
  const SmoothingCase mean{controller::SmoothingKind::kMean, 10, 10.0};
  const LoopPlant plant{1.5 * kT, 5.0, 2, 0.0};
  const LinearLoop l = analyse_linear_loop(published, mean, kT, kT, kDelta, plant);
  ASSERT_LT(l.largest_pole, 1.0);
  ASSERT_LT(l.pair_damping, 0.1);
  const std::vector<double> u =
      linear_step_response(published, mean, kT, kT, kDelta, 0.2, 1.0, 2000, 1e300, plant);
  std::vector<double> du(u.size(), 0.0);
  for (std::size_t n = 1; n < u.size(); ++n) du[n] = u[n] - u[n - 1];
  auto t_of = [](std::size_t n) { return static_cast<double>(n) * kT; };
  int crossings = 0;
  double first = 0.0, last = 0.0;
  for (std::size_t n = 401; n < 1400; ++n) {
    if ((du[n - 1] < 0.0) != (du[n] < 0.0)) {
      if (crossings == 0) first = t_of(n);
      last = t_of(n);
      ++crossings;
    }
  }
  ASSERT_GT(crossings, 20);
  const double f_est = 0.5 * (crossings - 1) / (last - first);
  EXPECT_NEAR(f_est, l.pair_frequency_hz, 0.02 * l.pair_frequency_hz);
  auto peak = [&](std::size_t from) {
    double p = 0.0;
    for (std::size_t n = from; n < from + 50; ++n) p = std::max(p, std::fabs(du[n]));
    return p;
  };
  const double w =
      2.0 * kPi * l.pair_frequency_hz / std::sqrt(1.0 - l.pair_damping * l.pair_damping);
  const double zeta_est = std::log(peak(500) / peak(1000)) / (w * 10.0);
  EXPECT_NEAR(zeta_est, l.pair_damping, 0.1 * l.pair_damping);
}

TEST(LoopAnalysis, UnstableLoopHasAGainMarginBelowOne) {
  // Low-pass smoothing, amplifier 5 Hz 2nd order, 2 periods of delay: phase margin < 0, a pole
  // outside the unit circle. The −180° crossing lies below the gain crossover, GM < 1, and the
  // poles confirm it: just below the critical G stable, just above unstable.
  const controller::ForcePidGains published;
  const SmoothingCase lp{controller::SmoothingKind::kLowPass, 10, 10.0};
  const LoopPlant plant{2.0 * kT, 5.0, 2, 0.0};
  const LinearLoop l = analyse_linear_loop(published, lp, kT, kT, kDelta, plant);
  ASSERT_LT(l.phase_margin_deg, 0.0);
  ASSERT_GT(l.largest_pole, 1.0);
  EXPECT_LT(l.gain_margin, 1.0);
  EXPECT_LT(l.phase_crossover_hz, l.crossover_hz);
  controller::ForcePidGains below = published, above = published;
  below.g = 0.98 * l.critical_g;
  above.g = 1.02 * l.critical_g;
  EXPECT_LT(analyse_linear_loop(below, lp, kT, kT, kDelta, plant).largest_pole, 1.0);
  EXPECT_GT(analyse_linear_loop(above, lp, kT, kT, kDelta, plant).largest_pole, 1.0);
}

TEST(LoopAnalysis, BadPlantsAreRefusedByName) {
  const SmoothingCase mean{controller::SmoothingKind::kMean, 10, 10.0};
  auto error_of = [&](const LoopPlant& p) {
    try {
      sampled_plant(p, mean, kT, kDelta);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of({-0.01, 0.0, 2, 0.0}).find("command_delay_s"), std::string::npos);
  EXPECT_NE(error_of({0.0, 5.0, 9, 0.0}).find("amplifier_order"), std::string::npos);
  EXPECT_NE(error_of({0.0, -1.0, 2, 0.0}).find("amplifier_cutoff_hz"), std::string::npos);
  EXPECT_NE(error_of({0.0, 0.0, 2, std::nan("")}).find("sample_age_s"), std::string::npos);
  EXPECT_EQ(error_of({0.0, 0.0, 9, 0.0}), "");  // the order is not read without a cutoff
}

}  // namespace
}  // namespace ipamacs::tuning
