#include "model/low_pass_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace ipamacs::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

// First order: the step response is 1 − e^{−ω_c·t} at every sample, exactly (ZOH of a
// constant input is no approximation); 1e-12 is rounding of the 2×2 matrix exponential.
TEST(LowPassFilter, FirstOrderStepIsTheClosedForm) {
  LowPassFilter f(10.0, 1);
  f.reset(0.0);
  const double w = 2 * kPi * 10.0;
  for (int k = 1; k <= 200; ++k) {
    const double y = f.step(1.0, 1e-3);
    EXPECT_NEAR(y, 1.0 - std::exp(-w * k * 1e-3), 1e-12) << k;
  }
}

// The DC group delay: 1/(ω_c·sin(π/(2n))) in closed form, and what a ramp lags by once the
// transient has died (any unit-DC-gain filter follows u = t as y = t − τ(0)). Each 0.1 ms step
// holds the ramp's value at its midpoint, so the hold adds no lag of its own.
TEST(LowPassFilter, GroupDelayIsWhatARampLagsBy) {
  EXPECT_DOUBLE_EQ(group_delay_s(0.0, 2), 0.0);
  EXPECT_THROW(group_delay_s(5.0, 9), std::invalid_argument);
  for (int n = 1; n <= 8; ++n) {
    const double fc = 5.0, tau = group_delay_s(fc, n);
    EXPECT_NEAR(tau, 1.0 / (2 * kPi * fc * std::sin(kPi / (2 * n))), 1e-15) << n;
    LowPassFilter f(fc, n);
    f.reset(0.0);
    const double h = 1e-4;
    double y = 0.0, t = 0.0;
    for (int k = 0; k < 40000; ++k, t += h) y = f.step(t + h / 2, h);  // 4 s ≫ 1/ω_c
    EXPECT_NEAR(t - y, tau, 1e-6) << "order " << n;
  }
}

// Second order (ζ = sin(π/4) = 1/√2): the closed-form step response of
// ω²/(s² + 2ζωs + ω²), e(t) = 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²)·sin ω_d t).
TEST(LowPassFilter, SecondOrderStepIsTheClosedForm) {
  LowPassFilter f(50.0, 2);
  f.reset(0.0);
  const double w = 2 * kPi * 50.0, z = std::sqrt(0.5), wd = w * std::sqrt(1 - z * z);
  for (int k = 1; k <= 100; ++k) {
    const double t = k * 409.6e-6;
    const double y = f.step(1.0, 409.6e-6);
    const double truth =
        1 - std::exp(-z * w * t) * (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t));
    EXPECT_NEAR(y, truth, 1e-12) << t;
  }
}

// Butterworth: |H| = 1/√2 and arg H = −n·45° at the cutoff for every order; DC gain 1.
TEST(LowPassFilter, ButterworthGainAndPhaseAtTheCutoff) {
  for (int n = 1; n <= 8; ++n) {
    LowPassFilter f(30.0, n);
    EXPECT_NEAR(f.gain(30.0), 1 / std::sqrt(2.0), 1e-15) << n;
    EXPECT_NEAR(f.phase_rad(30.0), -n * kPi / 4, 1e-12) << n;
    EXPECT_DOUBLE_EQ(f.gain(0.0), 1.0);
  }
}

// The stepped filter driven by a sine settles to the closed-form gain and phase. The input is
// held per step (ZOH), which adds a delay of h/2 and a gain sinc(ωh/2): at f = 20 Hz, h = 10 µs
// these are 0.036° and 1 − 2e-7, so the fitted gain is within 1e-4 and the phase within 0.1°
// (a tolerance of the fit over whole periods, not of the filter).
TEST(LowPassFilter, SineResponseMatchesGainAndPhase) {
  for (int n : {1, 2, 3, 4, 5}) {
    LowPassFilter f(25.0, n);
    f.reset(0.0);
    const double fs = 20.0, h = 1e-5, w = 2 * kPi * fs;
    double t = 0, sc = 0, ss = 0;
    const int settle = static_cast<int>(1.0 / h), periods = 10;
    const int fit = static_cast<int>(periods / fs / h);
    for (int k = 0; k < settle + fit; ++k) {
      const double u = std::sin(w * (t + 0.5 * h));  // the held value: the step's midpoint
      const double y = f.step(u, h);
      t += h;
      if (k >= settle) sc += y * std::cos(w * t), ss += y * std::sin(w * t);
    }
    const double a = 2 * ss / fit, b = 2 * sc / fit;  // y ≈ a·sin + b·cos
    EXPECT_NEAR(std::hypot(a, b), f.gain(fs), 1e-4) << n;
    EXPECT_NEAR(std::atan2(b, a), f.phase_rad(fs), 0.1 * kPi / 180) << n;
  }
}

// Every order against the cascade of sections integrated independently (RK4 on the ODE of each
// section, h = 0.2 µs, which divides every step; ω_c·h = 1e-4: RK4's error ~ (ω_c·h)⁴ per unit time
// is far below 1e-12) for a unit step, sampled at uneven steps as the rig steps it (the modal form
// is exact for any h). 1e-10: rounding of the partial-fraction sum at order 8.
TEST(LowPassFilter, EveryOrderMatchesTheCascadeIntegratedIndependently) {
  for (int n = 1; n <= 8; ++n) {
    const double fc = 80.0, w = 2 * kPi * fc;
    LowPassFilter f(fc, n);
    f.reset(0.0);
    std::vector<double> zeta;
    for (int k = 1; k <= n / 2; ++k) zeta.push_back(std::sin((2 * k - 1) * kPi / (2 * n)));
    // State: per second-order section (y, ẏ), then the first-order one's y.
    std::vector<double> x(static_cast<std::size_t>(n), 0.0);
    auto deriv = [&](const std::vector<double>& s, double u) {
      std::vector<double> d(s.size());
      double in = u;
      std::size_t i = 0;
      for (double z : zeta) {
        d[i] = s[i + 1];
        d[i + 1] = w * w * (in - s[i]) - 2 * z * w * s[i + 1];
        in = s[i];
        i += 2;
      }
      if (n % 2 == 1) d[i] = w * (in - s[i]);
      return d;
    };
    const double h = 0.2e-6;
    double t = 0;
    for (int k = 0; k < 60; ++k) {
      const double step = (k % 3 == 0) ? 180.8e-6 : (k % 3 == 1 ? 228.8e-6 : 409.6e-6);
      const double y = f.step(1.0, step);
      const int m = static_cast<int>(std::lround(step / h));
      for (int q = 0; q < m; ++q) {
        auto add = [](std::vector<double> a, const std::vector<double>& b, double c) {
          for (std::size_t i = 0; i < a.size(); ++i) a[i] += c * b[i];
          return a;
        };
        const auto k1 = deriv(x, 1.0), k2 = deriv(add(x, k1, h / 2), 1.0);
        const auto k3 = deriv(add(x, k2, h / 2), 1.0), k4 = deriv(add(x, k3, h), 1.0);
        for (std::size_t i = 0; i < x.size(); ++i) {
          x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        }
      }
      t += step;
      const double truth = n % 2 == 1 ? x.back() : x[x.size() - 2];
      ASSERT_NEAR(y, truth, 1e-10) << "order " << n << " t " << t;
    }
    EXPECT_GT(f.output(), 0.5) << n;  // well into the step: the comparison is not of zeros
  }
}

TEST(LowPassFilter, ResetIsTheSteadyStateAndBadInputIsRefused) {
  LowPassFilter f(100.0, 4);
  f.reset(2.5);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(f.step(2.5, 1e-3), 2.5, 1e-12);
  EXPECT_THROW(LowPassFilter(100.0, 0), std::invalid_argument);
  EXPECT_THROW(LowPassFilter(100.0, 9), std::invalid_argument);
  EXPECT_THROW(LowPassFilter(0.0, 2), std::invalid_argument);
  EXPECT_THROW(LowPassFilter(NAN, 2), std::invalid_argument);
  EXPECT_THROW(f.step(1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
