#include "controller/force_pid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/force_calibration.h"

namespace ipamacs::controller {
namespace {

// Hand-friendly gains: G = 0.5, Ti = 4 periods, Td = 0.01 s; stiffness k = 2 mN/mm.
constexpr ForcePidGains kHandGains{0.5, 4.0, 0.01};
constexpr double kK = 2.0;
// Error sequence err = F_ref − F_sense = 1, 3, 2, 0 mN (F_ref = 0, F_sense = −err).
const std::vector<double> kErrors = {1.0, 3.0, 2.0, 0.0};
// The hand values are sums of a few terms of order 1–100, rounded once or twice: 1e-12 mm/s.
constexpr double kHandTol = 1e-12;

TEST(ForcePid, PublishedFormMatchesHandCalculation) {
  // T = 20 ms, so Td/T = 0.5 and v = disp/0.02 = 50·disp.
  //   n  err  err_sum  i = sum/4  d = 0.5·Δerr  err+i+d  disp = 0.5·(…)/2   v
  //   1   1      1       0.25        0.5          1.75      0.4375        21.875
  //   2   3      4       1.0         1.0          5.0       1.25          62.5
  //   3   2      6       1.5        −0.5          3.0       0.75          37.5
  //   4   0      6       1.5        −1.0          0.5       0.125          6.25
  ForcePid pid(kHandGains, PidForm::kPublished, 0.02);
  const double expected[] = {21.875, 62.5, 37.5, 6.25};
  for (std::size_t n = 0; n < kErrors.size(); ++n) {
    EXPECT_NEAR(pid.update(0.0, -kErrors[n], kK), expected[n], kHandTol) << "period " << n + 1;
  }
  EXPECT_DOUBLE_EQ(pid.error_sum(), 6.0);
}

TEST(ForcePid, PublishedFormIsTiedToItsPeriod) {
  // Same law at T = 5 ms: err_sum still counts periods, Td/T = 2, v = 200·disp.
  //   1   1   1   0.25   2·1 = 2     3.25    0.8125   162.5
  //   2   3   4   1.0    2·2 = 4     8.0     2.0      400
  ForcePid pid(kHandGains, PidForm::kPublished, 0.005);
  EXPECT_NEAR(pid.update(0.0, -1.0, kK), 162.5, kHandTol);
  EXPECT_NEAR(pid.update(0.0, -3.0, kK), 400.0, kHandTol);
}

TEST(ForcePid, RateIndependentFormMatchesHandCalculation) {
  // T = 5 ms, T₀ = 20 ms: the sum gains err·T/T₀ = err/4 per period, Td/T = 2, and
  // v = G/(k·T₀)·(err + sum/Ti + d) = 0.5/(2·0.02)·(…) = 12.5·(…).
  //   n  err  sum    i = sum/4  d = 2·Δerr  err+i+d   v
  //   1   1   0.25   0.0625      2          3.0625     38.28125
  //   2   3   1.0    0.25        4          7.25       90.625
  //   3   2   1.5    0.375      −2          0.375       4.6875
  //   4   0   1.5    0.375      −4         −3.625     −45.3125
  ForcePid pid(kHandGains, PidForm::kRateIndependent, 0.005);
  const double expected[] = {38.28125, 90.625, 4.6875, -45.3125};
  for (std::size_t n = 0; n < kErrors.size(); ++n) {
    EXPECT_NEAR(pid.update(0.0, -kErrors[n], kK), expected[n], kHandTol) << "period " << n + 1;
  }
  EXPECT_DOUBLE_EQ(pid.error_sum(), 1.5);
}

TEST(ForcePid, ReferenceGainsFirstPeriodAtFiftyHertz) {
  // G = 0.3555, Ti = 107, Td = 0.01983, T = 20 ms, k = 3.3, err = 1 mN on the first period:
  // err + 1/107 + 0.01983/0.02 = 1 + 0.0093458 + 0.9915 = 2.0008458;
  // v = 0.3555·2.0008458/3.3/0.02 = 10.77728 mm/s.
  ForcePid pid(ForcePidGains{}, PidForm::kRateIndependent, 0.02);
  EXPECT_NEAR(pid.update(1.0, 0.0, 3.3), 10.77728, 1e-5);  // 7 digits of the hand value
}

TEST(ForcePid, FormsAreIdenticalAtTheReferencePeriod) {
  // At T = T₀ both forms perform the same floating-point operations: bit-identical outputs.
  ForcePid published(ForcePidGains{}, PidForm::kPublished, 0.02);
  ForcePid independent(ForcePidGains{}, PidForm::kRateIndependent, 0.02, 0.02);
  std::mt19937_64 rng(20080607);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int n = 0; n < 500; ++n) {
    const double f_sense = noise(rng);
    const double k = 3.0 + 0.001 * n;
    ASSERT_EQ(published.update(-1.0, f_sense, k), independent.update(-1.0, f_sense, k)) << n;
  }
  EXPECT_EQ(published.error_sum(), independent.error_sum());
}

// Ramp error e(t) = c·t, sampled at t_n = n·T, n = 1 … (err_prev = e(0) = 0 on the first period,
// so the backward difference is exact from the start). The continuous controller gives
//   v(t) = Kp·c·t + Ki·c·t²/2 + Kd·c,  Kp = G/(k·T₀), Ki = G/(k·Ti·T₀²), Kd = G·Td/(k·T₀);
// the rectangle-rule integral Σ c·t_j·T = c·(t_n² + t_n·T)/2 adds exactly Ki·c·t_n·T/2.
TEST(ForcePid, RateIndependentFormIsOneContinuousController) {
  const ForcePidGains gains;  // reference gains
  const double k = 3.3;
  const double c = 0.5;  // mN/s
  const double t0 = 0.02;
  const double kp = gains.g / (k * t0);
  const double ki = gains.g / (k * gains.ti * t0 * t0);
  const double kd = gains.g * gains.td / (k * t0);
  auto continuous = [&](double t) { return kp * c * t + ki * c * t * t / 2 + kd * c; };

  ForcePid fast(gains, PidForm::kRateIndependent, 0.001);  // 1 kHz
  ForcePid slow(gains, PidForm::kRateIndependent, 0.02);   // 50 Hz
  ForcePid fast_published(gains, PidForm::kPublished, 0.001);
  ForcePid slow_published(gains, PidForm::kPublished, 0.02);
  double v_fast = 0, v_slow = 0, v_fast_pub = 0, v_slow_pub = 0;
  for (int n = 1; n <= 2000; ++n) {  // 2 s at 1 kHz
    const double t = n * 0.001;
    v_fast = fast.update(c * t, 0.0, k);
    v_fast_pub = fast_published.update(c * t, 0.0, k);
    if (n % 20 == 0) {
      v_slow = slow.update(c * t, 0.0, k);
      v_slow_pub = slow_published.update(c * t, 0.0, k);
      // Each rate: the continuous value plus its rectangle-rule term, to rounding (1e-9 mm/s).
      EXPECT_NEAR(v_fast, continuous(t) + ki * c * t * 0.001 / 2, 1e-9) << t;
      EXPECT_NEAR(v_slow, continuous(t) + ki * c * t * 0.02 / 2, 1e-9) << t;
      // So the two rates differ only by the discretisation Ki·c·t·(T_slow − T_fast)/2, which is
      // below 0.4 % of the output here (largest near t = 0.3 s).
      EXPECT_NEAR(v_fast, v_slow, ki * c * t * (0.02 - 0.001) / 2 + 1e-9) << t;
      EXPECT_LT(std::abs(v_fast - v_slow), 4e-3 * std::abs(v_slow)) << t;
    }
  }
  // The published law is not rate independent: its proportional and derivative gains are 20×,
  // its integral gain 400×, larger at 1 kHz.
  EXPECT_GT(v_fast_pub, 19 * v_slow_pub);
  EXPECT_EQ(v_slow_pub, v_slow);  // and at 50 Hz it is the default form
}

TEST(ForcePid, BumplessStartHasNoDerivativeKick) {
  // First period, err = 1: kZeroPrevious has d = Td·1/T = 0.5 (T = 20 ms), kBumpless d = 0:
  //   v = 0.5·(1 + 0.25 + 0.5)/2/0.02 = 21.875   vs   0.5·(1 + 0.25)/2/0.02 = 15.625.
  ForcePid kick(kHandGains, PidForm::kRateIndependent, 0.02);
  ForcePid bumpless(kHandGains, PidForm::kRateIndependent, 0.02, 0.02, DerivativeStart::kBumpless);
  EXPECT_NEAR(kick.update(1.0, 0.0, kK), 21.875, kHandTol);
  EXPECT_NEAR(bumpless.update(1.0, 0.0, kK), 15.625, kHandTol);
  // Afterwards both differentiate the same way: err 3 → d = 0.5·2 = 1, sum 4, i = 1:
  //   v = 0.5·(3 + 1 + 1)/2/0.02 = 62.5.
  EXPECT_NEAR(bumpless.update(3.0, 0.0, kK), 62.5, kHandTol);
  // reset() makes the next period a first period again.
  bumpless.reset();
  EXPECT_NEAR(bumpless.update(1.0, 0.0, kK), 15.625, kHandTol);
  kick.reset();
  EXPECT_EQ(kick.error_sum(), 0.0);
  EXPECT_NEAR(kick.update(1.0, 0.0, kK), 21.875, kHandTol);
}

// The 2-DOF form by hand (rate-independent at T = T₀ = 20 ms, G = 0.5, Ti = 4, Td = 0.01 s,
// k = 2, b = 0.5, derivative on the measurement): reference r = −1 mN (pressing), readings
// y = 0 then −0.2 mN.
//   period 1: P on b·r − y = −0.5; Σe = −1; D bumpless (first reading): 0
//             v = 0.5/(2·0.02)·(−0.5 − 1/4) = −9.375 mm/s
//   period 2: e = −0.8, Σe = −1.8; P on −0.5 + 0.2 = −0.3; D on −y: Td·(0.2 − 0)/T = 0.1
//             v = 12.5·(−0.3 − 0.45 + 0.1) = −8.125 mm/s
// With b = 1 and the error derivative the same readings give the published law's numbers.
TEST(ForcePid, TwoDofFormMatchesHandCalculation) {
  ForcePidGains g = kHandGains;
  g.setpoint_weight = 0.5;
  g.derivative_on_measurement = true;
  ForcePid pid(g, PidForm::kRateIndependent, 0.02);
  EXPECT_NEAR(pid.update(-1.0, 0.0, kK), -9.375, kHandTol);
  EXPECT_NEAR(pid.update(-1.0, -0.2, kK), -8.125, kHandTol);
  // A step of the reference does not kick the derivative, and P sees half of it.
  ForcePid a(g, PidForm::kRateIndependent, 0.02), b(kHandGains, PidForm::kRateIndependent, 0.02);
  a.update(-1.0, -1.0, kK);
  b.update(-1.0, -1.0, kK);
  const double va = a.update(-2.0, -1.0, kK), vb = b.update(-2.0, -1.0, kK);
  // a: P on b·r − y = −1 + 1 = 0, Σe = −1, D on −y unchanged: 0 → 12.5·(0 − 0.25) = −3.125
  // b: P −1, Σe = −1, D Td·(−1 − 0)/T = −0.5 → 12.5·(−1 − 0.25 − 0.5) = −21.875
  EXPECT_NEAR(va, -3.125, kHandTol);
  EXPECT_NEAR(vb, -21.875, kHandTol);
  ForcePidGains bad = g;
  bad.setpoint_weight = 1.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = g, bad.feedforward_gain = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  EXPECT_TRUE(g.beyond_published());
  EXPECT_FALSE(kHandGains.beyond_published());
}

TEST(ForcePid, BadReadingsReturnZeroAndKeepTheState) {
  ForcePid pid(kHandGains, PidForm::kPublished, 0.02);
  EXPECT_NEAR(pid.update(0.0, -1.0, kK), 21.875, kHandTol);
  EXPECT_EQ(pid.update(0.0, NAN, kK), 0.0);
  EXPECT_EQ(pid.update(0.0, -3.0, 0.0), 0.0);
  EXPECT_EQ(pid.update(0.0, -3.0, -2.0), 0.0);
  EXPECT_EQ(pid.update(INFINITY, -3.0, kK), 0.0);
  EXPECT_DOUBLE_EQ(pid.error_sum(), 1.0);
  EXPECT_NEAR(pid.update(0.0, -3.0, kK), 62.5, kHandTol);  // continues as if nothing happened
}

TEST(ForcePid, OutputScalesWithTheInverseStiffness) {
  ForcePid soft(kHandGains, PidForm::kRateIndependent, 0.001);
  ForcePid stiff(kHandGains, PidForm::kRateIndependent, 0.001);
  EXPECT_NEAR(soft.update(1.0, 0.0, 2.0), 3.0 * stiff.update(1.0, 0.0, 6.0), 1e-12);
}

TEST(ForcePid, InvalidGainsAndPeriodsThrowNamingTheField) {
  auto message_of = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message_of([] {
              ForcePidGains{0.0, 107, 0.01}.validate();
            }).find("gain g"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              ForcePidGains{0.3, 0.0, 0.01}.validate();
            }).find("ti"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              ForcePidGains{0.3, NAN, 0.01}.validate();
            }).find("ti"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              ForcePidGains{0.3, 107, -1}.validate();
            }).find("td"),
            std::string::npos);
  EXPECT_NE(
      message_of([] { ForcePid(ForcePidGains{}, PidForm::kPublished, 0.0); }).find("period_s"),
      std::string::npos);
  EXPECT_NE(message_of([] {
              ForcePid(ForcePidGains{}, PidForm::kPublished, 0.02, -1);
            }).find("reference_period_s"),
            std::string::npos);
  EXPECT_NE(message_of([] {
              ForcePid(ForcePidGains{-1, 107, 0}, PidForm::kPublished, 0.02);
            }).find("gain g"),
            std::string::npos);
  EXPECT_NO_THROW(ForcePidGains{}.validate());
  EXPECT_NO_THROW((ForcePidGains{0.3, INFINITY, 0}.validate()));  // integral off
}

TEST(ForcePid, VelocityScalesWithTheInverseStiffnessAtTheLeverArm) {
  // The PID's velocity follows: the same error asks 3.3036/2.5539 = 1.29× faster at Y = +5
  // (k of the reference Z channel, core/force_calibration.h; tests/core/force_calibration_test).
  const core::ChannelCalibration z = core::reference_calibration_z();
  const double k0 = z.stiffness_mn_per_mm(z.lever_arm_mm(0.0));
  const double k5 = z.stiffness_mn_per_mm(z.lever_arm_mm(5.0));
  ForcePid at0(ForcePidGains{}, PidForm::kRateIndependent, 0.02);
  ForcePid at5(ForcePidGains{}, PidForm::kRateIndependent, 0.02);
  EXPECT_NEAR(at5.update(-1.0, 0.0, k5) / at0.update(-1.0, 0.0, k0), k0 / k5, 1e-12);
}

}  // namespace
}  // namespace ipamacs::controller

namespace ipamacs::controller {
namespace {

// Conditional integration: while the asked velocity exceeds the limit in the error's
// direction, the integral does not grow; off, it grows by err·T/T₀ every period.
TEST(ForcePidExtensions, AntiWindupHoldsTheIntegralAtTheLimit) {
  ForcePidGains g;
  g.anti_windup = true;
  ForcePid on(g, PidForm::kRateIndependent, 0.02);
  g.anti_windup = false;
  ForcePid off(g, PidForm::kRateIndependent, 0.02);
  // err = 5 mN at k = 3.3 mN/mm: v = G/(k·T₀)·(err + …) ≈ 27 mm/s > 10 mm/s limit.
  for (int n = 0; n < 10; ++n) {
    on.update(-5.0, 0.0, 3.3, 10.0);
    off.update(-5.0, 0.0, 3.3, 10.0);
  }
  EXPECT_EQ(on.error_sum(), 0.0);
  EXPECT_DOUBLE_EQ(off.error_sum(), -50.0);
  // Inside the limit it integrates as usual (the derivative kick of the error's jump
  // from −5 to −0.1 mN still drives this period past the limit, the wrong way for
  // windup: v·err < 0).
  on.update(-0.1, 0.0, 3.3, 10.0);
  EXPECT_DOUBLE_EQ(on.error_sum(), -0.1);
  const double v = on.update(-0.1, 0.0, 3.3, 10.0);
  EXPECT_DOUBLE_EQ(on.error_sum(), -0.2);
  EXPECT_LT(std::abs(v), 10.0);
}

// Gain schedule: G_eff = G·(1 + (s − 1)·min(1, |err|/e_s)) on all three terms.
TEST(ForcePidExtensions, ScheduleScalesTheGainWithTheError) {
  ForcePidGains plain;
  plain.td = 0.0;
  plain.ti = HUGE_VAL;  // P only: v = G·err/(k·T₀)
  ForcePidGains scheduled = plain;
  scheduled.schedule_factor = 3.0;
  scheduled.schedule_band_mn = 2.0;
  const double k = 3.3, t0 = 0.02;
  for (double err : {0.0, 0.5, 1.0, 2.0, 4.0}) {
    ForcePid p(plain, PidForm::kRateIndependent, 0.02);
    ForcePid s(scheduled, PidForm::kRateIndependent, 0.02);
    const double factor = 1 + 2.0 * std::min(1.0, err / 2.0);
    EXPECT_NEAR(p.update(err, 0.0, k), plain.g * err / (k * t0), 1e-12);
    EXPECT_NEAR(s.update(err, 0.0, k), factor * plain.g * err / (k * t0), 1e-12) << err;
  }
  ForcePidGains bad = plain;
  bad.schedule_factor = 0.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = plain;
  bad.schedule_band_mn = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::controller

namespace ipamacs::controller {
namespace {

// Integral separation, β = 0.5: the integral grows by err·T/T₀ only while |err| ≤ β·|F_ref|.
// F_ref = −2 mN, readings 0, −0.5, −1.2, −1.8, −2.3 mN: err = −2, −1.5, −0.8, −0.2, +0.3;
// the band is |err| ≤ 1, so the first two periods do not integrate: Σ = 0, 0, −0.8, −1.0,
// −0.7 (at T = T₀ each period adds err). P only from the integral's view: Td = 0, G = 0.5,
// Ti = 4, k = 2: v = 12.5·(err + Σ/4) = −25, −18.75, −12.5, −5.625, +1.5625 mm/s.
TEST(ForcePidExtensions, IntegralSeparationIntegratesOnlyInsideTheBand) {
  ForcePidGains g{0.5, 4.0, 0.0};
  g.integral_band = 0.5;
  ForcePid pid(g, PidForm::kRateIndependent, 0.02);
  const double readings[] = {0.0, -0.5, -1.2, -1.8, -2.3};
  const double sums[] = {0.0, 0.0, -0.8, -1.0, -0.7};
  const double v[] = {-25.0, -18.75, -12.5, -5.625, 1.5625};
  for (int n = 0; n < 5; ++n) {
    EXPECT_NEAR(pid.update(-2.0, readings[n], kK), v[n], kHandTol) << n;
    EXPECT_NEAR(pid.error_sum(), sums[n], kHandTol) << n;
  }
  // At 1 kHz each period adds err·T/T₀ inside the band, nothing outside it.
  ForcePid fast(g, PidForm::kRateIndependent, 0.001);
  fast.update(-2.0, 0.0, kK);
  EXPECT_EQ(fast.error_sum(), 0.0);
  fast.update(-2.0, -1.5, kK);
  EXPECT_NEAR(fast.error_sum(), -0.5 * 0.05, 1e-15);
  // β = 0 integrates always (the published law), bit for bit.
  ForcePid off(ForcePidGains{0.5, 4.0, 0.0}, PidForm::kRateIndependent, 0.02);
  ForcePidGains zero{0.5, 4.0, 0.0};
  zero.integral_band = 0.0;
  ForcePid same(zero, PidForm::kRateIndependent, 0.02);
  for (double y : readings) EXPECT_EQ(off.update(-2.0, y, kK), same.update(-2.0, y, kK));
  EXPECT_FALSE(zero.beyond_published());
  EXPECT_TRUE(g.beyond_published());
  ForcePidGains bad = g;
  bad.integral_band = -0.1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad.integral_band = NAN;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::controller

namespace ipamacs::controller {
namespace {

// The braking curve: v_b(d) = 2d/(D + √(D² + 2d/a)) is the root of v·D + v²/(2a) = d. With
// D = 20 ms and a = 50 mm/s²: d = 0.12 mm gives √13 − 1 (v² + 2v − 12 = 0), d = 0.15 mm
// gives exactly 3 (√(0.0004 + 0.006) = 0.08), d = 0.6 mm gives 6.8102497.
TEST(ForcePidExtensions, BrakingVelocityIsTheRootOfTheStoppingDistance) {
  EXPECT_NEAR(ForcePid::braking_velocity(0.12, 50, 0.02), std::sqrt(13.0) - 1, 1e-12);
  EXPECT_NEAR(ForcePid::braking_velocity(0.15, 50, 0.02), 3.0, 1e-12);
  for (double d : {1e-6, 0.01, 0.6, 3.0}) {
    const double v = ForcePid::braking_velocity(d, 50, 0.02);
    EXPECT_NEAR(v * 0.02 + v * v / 100, d, 1e-12 * (1 + d)) << d;
  }
  EXPECT_EQ(ForcePid::braking_velocity(0.0, 50, 0.02), 0.0);
  EXPECT_EQ(ForcePid::braking_velocity(-1.0, 50, 0.02), 0.0);
  EXPECT_NEAR(ForcePid::braking_velocity(0.12, 50, 0.0), std::sqrt(12.0), 1e-12);  // √(2ad)
}

// F_ref = −1 mN (pressing reads negative), k = 2 mN/mm, margin 0.2, band 0.5, a = 50, D = 20 ms.
//  - far below (F = 0): d = 1.2/2 = 0.6 mm, v = −v_b(0.6) = −6.8102497 whatever the PID asks,
//    and the integral does not grow; with a lead of 0.1 mm, d = 0.5 mm: −6.1414284;
//  - near (F = −0.9): d = 0.3/2 = 0.15 mm, v_b = 3; hand gains G = 0.5 (12.5 mm/s per mN at
//    k = 2, T₀ = 20 ms), Ti = 4: the PID asks 12.5·(−0.1 − 0.025) = −1.5625, inside the curve,
//    so that, and the integral grows by −0.1; at G = 2 it asks 50·(−0.1 − 0.025) = −6.25:
//    clamped to −3, the integral unchanged;
//  - pressing too hard (F = −1.5): the PID's retraction 12.5·(0.5 + 0.125) = +7.8125 stands;
//  - without set_braking() the gains' curve does nothing.
// The unseen motion, δ = 30 ms, on the far branch of the case below (B = 0.6 mm, a = 50,
// D = 20 ms): from rest it is counted at the command itself, v = v_b(0.6; D + δ) =
// 5.6394103 (the root of v·(D + δ) + v²/(2a) = 0.6); moving at u = 10 mm/s, faster than that,
// at u: v = v_b(0.6 − 10·0.03; D) = 4.5677644; at u = 5.6394103 both give the same. Counting u
// alone, from rest it would command v_b(0.6; D) = 6.8102, faster than the steady approach,
// and at speed less: the map whose slope −δ·v_b′ the header discusses.
TEST(ForcePidExtensions, BrakingCurveCountsTheUnseenMotionAtTheFasterOfNowAndTheCommand) {
  ForcePidGains g{0.5, 4.0, 0.0};
  g.braking_curve = true;
  g.braking_margin = 0.2;
  g.braking_band = 0.5;
  const auto far = [&](double u) {
    ForcePid pid(g, PidForm::kRateIndependent, 0.02);
    pid.set_braking(50, 0.02);
    return pid.update(-1.0, 0.0, kK, HUGE_VAL, 0.0, {u, 0.03});
  };
  EXPECT_NEAR(far(0.0), -5.639410298049853, 1e-12);
  EXPECT_NEAR(far(-3.0), -5.639410298049853, 1e-12);  // moving away: nothing unseen towards it
  EXPECT_NEAR(far(10.0), -4.567764362830022, 1e-12);
  EXPECT_NEAR(far(5.639410298049853), -5.639410298049853, 1e-9);
  EXPECT_NEAR(far(5.639410298049853 + 1e-9), -5.639410298049853, 1e-8);  // continuous at u = v₂
  // Without unseen motion (δ = 0) it is the lead-only curve of the case below.
  ForcePid pid(g, PidForm::kRateIndependent, 0.02);
  pid.set_braking(50, 0.02);
  EXPECT_NEAR(pid.update(-1.0, 0.0, kK, HUGE_VAL, 0.0, {10.0, 0.0}), -6.810249675906654, 1e-12);
}

TEST(ForcePidExtensions, BrakingCurveDrivesFarAndLimitsNear) {
  ForcePidGains g{0.5, 4.0, 0.0};
  g.braking_curve = true;
  g.braking_margin = 0.2;
  g.braking_band = 0.5;
  {
    ForcePid pid(g, PidForm::kRateIndependent, 0.02);
    pid.set_braking(50, 0.02);
    EXPECT_NEAR(pid.update(-1.0, 0.0, kK), -6.810249675906654, 1e-12);
    EXPECT_EQ(pid.error_sum(), 0.0);
    EXPECT_NEAR(pid.update(-1.0, 0.0, kK, HUGE_VAL, 0.1), -6.1414284285428495, 1e-12);
    EXPECT_EQ(pid.error_sum(), 0.0);
  }
  {
    ForcePid pid(g, PidForm::kRateIndependent, 0.02);
    pid.set_braking(50, 0.02);
    EXPECT_NEAR(pid.update(-1.0, -0.9, kK), -1.5625, 1e-12);
    EXPECT_NEAR(pid.error_sum(), -0.1, 1e-15);
  }
  {
    ForcePidGains strong = g;
    strong.g = 2.0;
    ForcePid pid(strong, PidForm::kRateIndependent, 0.02);
    pid.set_braking(50, 0.02);
    EXPECT_NEAR(pid.update(-1.0, -0.9, kK), -3.0, 1e-12);
    EXPECT_EQ(pid.error_sum(), 0.0);
  }
  {
    ForcePid pid(g, PidForm::kRateIndependent, 0.02);
    pid.set_braking(50, 0.02);
    EXPECT_NEAR(pid.update(-1.0, -1.5, kK), 7.8125, 1e-12);
  }
  {
    ForcePid pid(g, PidForm::kRateIndependent, 0.02);  // no plant: the PID alone
    EXPECT_NEAR(pid.update(-1.0, 0.0, kK), 12.5 * (-1.0 - 0.25), 1e-12);
  }
  ForcePid pid(g, PidForm::kRateIndependent, 0.02);
  EXPECT_THROW(pid.set_braking(-1, 0.02), std::invalid_argument);
  EXPECT_THROW(pid.set_braking(50, NAN), std::invalid_argument);
  ForcePidGains bad = g;
  bad.braking_margin = -0.1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = g, bad.braking_band = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = g, bad.braking_band = 1.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  EXPECT_TRUE(g.beyond_published());
}

}  // namespace
}  // namespace ipamacs::controller
