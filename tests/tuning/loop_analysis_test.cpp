// The linearised sampled force loop against closed forms: poles, margins and the step response
// of the proportional loop, and the frequency domain agreeing with the closed-loop poles.
#include "tuning/loop_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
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

}  // namespace
}  // namespace ipamacs::tuning
