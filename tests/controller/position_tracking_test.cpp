// Position tracking (controller/position_tracking.h) against closed forms, on an exact
// velocity-contouring profile: each period the profile ramps at ±a towards the command and
// holds it (what type2_distance describes).
#include "controller/position_tracking.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "controller/velocity_correction.h"

namespace ipamacs::controller {
namespace {

struct Profile {
  double p = 0, u = 0;
  void run(double v, double a, double T) {
    p += type2_distance(v, u, a, T);
    u = std::fabs(v - u) <= a * T ? v : u + std::copysign(a * T, v - u);
  }
};

// One period of the law on the exact profile, the target x*(t) given as a function.
TrackingCommand step(Profile& s, const std::function<double(double)>& x, double t,
                     const TrackingLimits& l) {
  const double T = l.period_s;
  const double x0 = x(t), x1 = x(t + T), x2 = x(t + 2 * T);
  const TrackingCommand c =
      track_position({s.p, s.u, x1, (x2 - x1) / T, (x2 - 2 * x1 + x0) / (T * T)}, l);
  s.run(c.v_new_mm_s, l.accel_mm_s2, T);
  return c;
}

TEST(PositionTracking, BrakingSpeedIsTheParabola) {
  EXPECT_DOUBLE_EQ(braking_speed(0.25, 100), std::sqrt(50.0));
  EXPECT_DOUBLE_EQ(braking_speed(-0.25, 100), -std::sqrt(50.0));
  EXPECT_EQ(braking_speed(0.0, 100), 0.0);
}

TEST(PositionTracking, OnTargetAtTheTargetVelocityCommandsItExactly) {
  const TrackingLimits l{200, 0.02, 15};
  // At p = 1 moving at 3 mm/s, the target 3·T ahead: command 3 mm/s, exact.
  const TrackingCommand c = track_position({1.0, 3.0, 1.06, 3.0, 0.0}, l);
  EXPECT_TRUE(c.exact);
  EXPECT_NEAR(c.v_new_mm_s, 3.0, 1e-12);
  EXPECT_NEAR(c.predicted_error_mm, 0.0, 1e-15);
}

TEST(PositionTracking, ConstantVelocityTargetIsReachedExactlyAndKept) {
  // From rest, a target moving at 3 mm/s from the stage's position: the stage falls behind
  // at first (it cannot start at 3 mm/s), catches up without passing the target and then
  // lands on it every period.
  const TrackingLimits l{200, 0.02, 15};
  const auto x = [](double t) { return 3.0 * t; };
  Profile s;
  int first_exact = -1;
  for (int k = 0; k < 100; ++k) {
    const double t = k * l.period_s;
    const TrackingCommand c = step(s, x, t, l);
    const double e = x(t + l.period_s) - s.p;
    EXPECT_GE(e, -1e-12) << "passed the target at period " << k;
    if (c.exact && first_exact < 0) first_exact = k;
    if (first_exact >= 0) {
      EXPECT_TRUE(c.exact) << k;
      EXPECT_NEAR(e, 0.0, 1e-12) << k;
    }
  }
  ASSERT_GE(first_exact, 0);
  // Time-optimal catch-up bound: the lag of a start from rest is (3 mm/s)²/(2a) = 22.5 µm;
  // closing it at a' = a/2 on top of the ramp takes well under 0.3 s.
  EXPECT_LT(first_exact * l.period_s, 0.3);
  EXPECT_NEAR(s.u, 3.0, 1e-12);
}

TEST(PositionTracking, StepIsApproachedOnTheBangBangProfileWithoutOvershoot) {
  // A step of 1 mm (target at rest): accelerate at a, brake at a' = a/2 (|A| = 0), never past
  // the target, monotone, arriving by the time-optimal time of that profile plus a few
  // periods: v_peak = √(2·e·a·a'/(a + a')), t = v_peak/a + v_peak/a'.
  const double a = 200, T = 0.02, e0 = 1.0, ab = 0.5 * a;
  const TrackingLimits l{a, T, 15};
  const auto x = [&](double) { return e0; };
  Profile s;
  const double v_peak = std::sqrt(2 * e0 * a * ab / (a + ab));
  const double t_opt = v_peak / a + v_peak / ab;
  double prev = 0;
  int arrived = -1;
  for (int k = 0; k < 200; ++k) {
    step(s, x, k * T, l);
    EXPECT_LE(s.p, e0 + 1e-12) << "overshoot at period " << k;
    EXPECT_GE(s.p, prev - 1e-12) << "moved back at period " << k;
    EXPECT_LE(std::fabs(s.u), 15.0 + 1e-12);
    prev = s.p;
    if (arrived < 0 && std::fabs(s.p - e0) < 1e-9 && std::fabs(s.u) < 1e-9) arrived = k + 1;
  }
  ASSERT_GT(arrived, 0);
  // The discrete approach lands only once the exact root arrives slowly enough (|v| ≤ a·T/2,
  // 2 mm/s here), and each period ends on the curve rather than following it continuously:
  // measured 13 periods (t_opt + 4.3·T).
  EXPECT_LE(arrived * T, t_opt + 5 * T);
  EXPECT_GE(arrived * T, t_opt - T);  // not faster than the profile allows
}

TEST(PositionTracking, VelocityLimitIsKeptOnALongStep) {
  // 20 mm at v_max = 5 mm/s: the cruise is at the limit, the approach never beyond it.
  const TrackingLimits l{200, 0.02, 5};
  const auto x = [](double) { return 20.0; };
  Profile s;
  for (int k = 0; k < 400; ++k) {
    const TrackingCommand c = step(s, x, k * l.period_s, l);
    EXPECT_LE(std::fabs(c.v_new_mm_s), 5.0);
    EXPECT_LE(s.p, 20.0 + 1e-12);
  }
  EXPECT_NEAR(s.p, 20.0, 1e-9);  // 4 s cruise + ramps: there
}

TEST(PositionTracking, RecoversAfterSkippedPeriodsAtAReversal) {
  // Sawtooth ±0.5 mm/s reversing at t = 1 s; the commands of 5 periods (0.1 s) around the
  // reversal are lost (the profile keeps its velocity): 50 µm behind. Recovered within 0.3 s
  // of the stall's end, no overshoot of the recovery (the error keeps its sign), exact after.
  const TrackingLimits l{200, 0.02, 15};
  const auto x = [](double t) { return t < 1.0 ? 0.5 * t : 0.5 - 0.5 * (t - 1.0); };
  Profile s;
  const double T = l.period_s;
  int k = 0;
  for (; k * T < 0.96 - 1e-9; ++k) step(s, x, k * T, l);
  ASSERT_NEAR(s.p, x(k * T), 1e-12);
  for (int j = 0; j < 5; ++j, ++k) s.run(s.u, l.accel_mm_s2, T);  // stalled: no command
  const double e_stall = x(k * T) - s.p;
  EXPECT_NEAR(e_stall, -0.5 * 0.06 - 0.5 * 0.06, 1e-9);  // ran 60 ms on past the reversal
  const double t_end = k * T;
  double back = -1;
  for (; k * T < 3.0; ++k) {
    step(s, x, k * T, l);
    const double e = x((k + 1) * T) - s.p;
    EXPECT_LE(e, 1e-12) << "overshot the recovery at " << (k + 1) * T;
    if (back < 0 && std::fabs(e) < 0.25e-3) back = (k + 1) * T - t_end;
  }
  ASSERT_GE(back, 0);
  EXPECT_LE(back, 0.3);
  EXPECT_NEAR(s.p, x(k * T), 1e-12);
}

TEST(PositionTracking, TargetFasterThanTheProfileDoesNotOscillate) {
  // sine 0.1·sin(30 t) (peak acceleration 90 mm/s²) on a 60 mm/s² profile: no exact tracking
  // is possible; the approach must stay bounded (no growing oscillation): the stage's
  // amplitude stays below the target's plus the braking margin.
  const TrackingLimits l{60, 0.02, 15};
  const auto x = [](double t) { return 0.1 * std::sin(30 * t); };
  Profile s;
  double late_max = 0;
  for (int k = 0; k < 500; ++k) {
    step(s, x, k * l.period_s, l);
    if (k > 250) late_max = std::max(late_max, std::fabs(s.p));
  }
  EXPECT_LT(late_max, 0.12);
  EXPECT_GT(late_max, 0.05);
}

TEST(PositionTracking, InvalidArgumentsHoldStill) {
  const TrackingLimits ok{200, 0.02, 15};
  const TrackingCommand c = track_position({NAN, 0, 0, 0, 0}, ok);
  EXPECT_EQ(c.v_new_mm_s, 0.0);
  EXPECT_FALSE(c.exact);
  EXPECT_TRUE(std::isnan(c.predicted_error_mm));
  EXPECT_TRUE(std::isnan(track_position({0, 0, 1, 0, 0}, {0, 0.02, 15}).predicted_error_mm));
  EXPECT_TRUE(std::isnan(track_position({0, 0, 1, 0, 0}, {200, 0.02, 15, 0.05, 0.1})
                             .predicted_error_mm));  // min above max fraction
}

}  // namespace
}  // namespace ipamacs::controller
