// Step metrics against closed forms: a first-order and an underdamped second-order
// step response, sampled finely.
#include "tuning/step_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ipamacs::tuning {
namespace {

TEST(StepMetrics, FirstOrderStepHasItsClosedForms) {
  // y = y0 + h(1 − e^{−(t−t0)/τ}) from t0 = 1 s: rise 10–90 % = τ·ln 9, 2 % settling
  // τ·ln 50, no overshoot; MSE the geometric sum of the squared errors.
  const double tau = 0.1, t0 = 1.0, y0 = 0.2, r = 1.0, h = r - y0, dt = 1e-4, w = 3.0;
  std::vector<double> t, y;
  const long n = std::lround(w / dt) + 1;  // samples from t0 on
  for (long k = -std::lround(t0 / dt); k < n; ++k) {
    t.push_back(t0 + k * dt);
    y.push_back(k < 0 ? y0 : y0 + h * (1 - std::exp(-k * dt / tau)));
  }
  const StepMetrics m = step_metrics(t, y, t0, y0, r, 0.02, 0.0);
  EXPECT_NEAR(m.rise_time_s, tau * std::log(9.0), 2 * dt);
  EXPECT_NEAR(m.settling_time_s, tau * std::log(50.0), 2 * dt);
  EXPECT_NEAR(m.time_to_reach_s, tau * std::log(50.0), 2 * dt);
  EXPECT_EQ(m.overshoot_pct, 0.0);
  // The sampled sum exactly: (1/n)·Σ h²·q^k, q = e^{−2Δt/τ}.
  const double q = std::exp(-2 * dt / tau);
  EXPECT_NEAR(m.mse, h * h * (1 - std::pow(q, n)) / (1 - q) / n, 1e-9 * m.mse);
  // ITAE = h·τ² (∫ t e^{−t/τ} dt to ∞).
  EXPECT_NEAR(m.itae, h * tau * tau, 1e-3 * h * tau * tau);
  EXPECT_NEAR(m.steady_state_error, 0.0, 1e-9);
}

TEST(StepMetrics, UnderdampedOvershootAndDownwardSteps) {
  // Second order, ζ = 0.3: overshoot e^{−ζπ/√(1−ζ²)} = 37.2 %; the same for a step down.
  const double zeta = 0.3, wn = 20.0, wd = wn * std::sqrt(1 - zeta * zeta), dt = 1e-4;
  const double expected = 100.0 * std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta));
  for (double sign : {1.0, -1.0}) {
    std::vector<double> t, y;
    for (double s = 0; s <= 3.0; s += dt) {
      const double unit =
          1 - std::exp(-zeta * wn * s) * (std::cos(wd * s) + zeta * wn / wd * std::sin(wd * s));
      t.push_back(s);
      y.push_back(5.0 + sign * 2.0 * unit);
    }
    const StepMetrics m = step_metrics(t, y, 0.0, 5.0, 5.0 + sign * 2.0, 0.02, 0.0);
    EXPECT_NEAR(m.overshoot_pct, expected, 0.05) << sign;
    // The envelope e^{−ζωn t} falls to 2 % at about 4/(ζωn) ≈ 0.65 s.
    EXPECT_GT(m.settling_time_s, 0.4);
    EXPECT_LT(m.settling_time_s, 0.7);
  }
}

TEST(StepMetrics, NoiseAloneIsNotUnsettledWithTheMovingMean) {
  // An ideal step plus ±1.5 % alternating noise: raw, it never leaves a 1 % band check…
  std::vector<double> t, y;
  for (int k = 0; k <= 500; ++k) {
    t.push_back(k * 0.02);
    y.push_back(k == 0 ? 0.0 : 1.0 + (k % 2 ? 0.015 : -0.015));
  }
  EXPECT_GT(step_metrics(t, y, 0.0, 0.0, 1.0, 0.01, 0.0).settling_time_s, 9.9);
  EXPECT_LT(step_metrics(t, y, 0.0, 0.0, 1.0, 0.01, 0.2).settling_time_s, 0.2);
}

TEST(StepMetrics, RejectsBadInput) {
  EXPECT_THROW(step_metrics({0, 1}, {0, 1}, 0, 0, 1), std::invalid_argument);
  EXPECT_THROW(step_metrics({0, 1, 2}, {0, 1}, 0, 0, 1), std::invalid_argument);
  EXPECT_THROW(step_metrics({0, 1, 2}, {0, 1, 1}, 0, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::tuning
