// Position tracking (controller/position_tracking.h) against closed forms, on an exact
// velocity-contouring profile: each period the profile ramps at ±a towards the command and
// holds it (what type2_distance describes).
#include "controller/position_tracking.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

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

// Case 3 against known optima. A target that accelerates at A = ±2a for the whole preview
// (every second difference 2a > a) runs away from any feasible motion, so more acceleration
// always helps: the box-constrained optimum is α_k = ±a everywhere, and the command asks for
// 1.5 periods' worth, u ± 1.5·a·T. A target the profile can follow (A = a/2) is case 1's.
TEST(PositionTracking, PreviewOfARunawayTargetPlansFullAcceleration) {
  const TrackingLimits l{60, 0.02, 15};
  const double p = 0.01, u = 0.3, T = l.period_s;
  for (double sign : {1.0, -1.0}) {
    const double A = sign * 2 * l.accel_mm_s2;
    const auto x = [&](double t) { return p + u * t + 0.5 * A * t * t; };
    TrackingPreview q;
    q.times_s = preview_times(T);
    for (int k = 0; k < kPreviewBlocks; ++k) q.target_mm[k] = x(q.times_s[k]);
    const TrackingState s{p, u, x(T), (x(2 * T) - x(T)) / T, A};
    const TrackingCommand c = track_position(s, l, &q);
    EXPECT_NEAR(c.v_new_mm_s, u + sign * 1.5 * l.accel_mm_s2 * T, 1e-9) << sign;
    EXPECT_FALSE(c.exact);
  }
  // Blocks: one period, then max(T, 20 ms) each.
  const auto t50 = preview_times(0.02), t1k = preview_times(0.001);
  EXPECT_DOUBLE_EQ(t50[0], 0.02);
  EXPECT_NEAR(t50[kPreviewBlocks - 1], 0.32, 1e-12);
  EXPECT_DOUBLE_EQ(t1k[0], 0.001);
  EXPECT_NEAR(t1k[1] - t1k[0], 0.02, 1e-12);
  // Followable (a/2): the exact root, with or without the preview.
  const double A = 0.5 * l.accel_mm_s2;
  const auto x = [&](double t) { return p + u * t + 0.5 * A * t * t; };
  TrackingPreview q;
  q.times_s = preview_times(T);
  for (int k = 0; k < kPreviewBlocks; ++k) q.target_mm[k] = x(q.times_s[k]);
  const TrackingState s{p, u, x(T), (x(2 * T) - x(T)) / T, A};
  EXPECT_EQ(track_position(s, l, &q).v_new_mm_s, track_position(s, l).v_new_mm_s);
  // A preview value that is not finite plans nothing: cases 1 and 2 as without one.
  TrackingPreview bad = q;
  for (int k = 0; k < kPreviewBlocks; ++k) bad.target_mm[k] = 0.5 * 2 * l.accel_mm_s2 * k * k;
  bad.target_mm[5] = std::nan("");
  EXPECT_EQ(track_position(s, l, &bad).v_new_mm_s, track_position(s, l).v_new_mm_s);
}

// sine 0.1·sin(30 t) (90 mm/s² peak) on a 60 mm/s² profile with the preview: no motion with
// |x''| ≤ 60 mm/s² of period P = 2π/30 s swings more than a·P²/32 = 0.0822 mm, and the plan
// settles into a steady motion that comes near it, centred (mean within 1 µm) — where the
// chase of case 2 wanders (cycle amplitudes 0.059–0.095 mm on the rig). The plan can switch
// its acceleration only at the 20 ms period boundaries, 10.47 of them a cycle, so each cycle's
// best swing differs a little: measured 0.0771–0.0812 mm (94–99 % of the bound, spread 5 %);
// tested ≥ 93 % and a spread below 6 %. The profile is followed within each
// period too (type2_distance over part of it), 1 ms apart, so a cycle's extremes and mean are
// the motion's, not those of 10.5 samples a cycle.
TEST(PositionTracking, PreviewOfATargetFasterThanTheProfileGivesTheLargestSteadySwing) {
  const TrackingLimits l{60, 0.02, 15};
  const double T = l.period_s, a = l.accel_mm_s2, w = 30, P = 2 * 3.14159265358979323846 / w;
  const auto x = [&](double t) { return 0.1 * std::sin(w * t); };
  const double bound = a * P * P / 32;
  Profile s;
  std::vector<double> dense;  // every 1 ms
  for (int k = 0; k < 500; ++k) {
    const double t = k * T;
    TrackingPreview q;
    q.times_s = preview_times(T);
    for (int j = 0; j < kPreviewBlocks; ++j) q.target_mm[j] = x(t + q.times_s[j]);
    const double x0 = x(t), x1 = x(t + T), x2 = x(t + 2 * T);
    const TrackingCommand c =
        track_position({s.p, s.u, x1, (x2 - x1) / T, (x2 - 2 * x1 + x0) / (T * T)}, l, &q);
    for (int m = 0; m < 20; ++m)
      dense.push_back(s.p + type2_distance(c.v_new_mm_s, s.u, a, m * 1e-3));
    s.run(c.v_new_mm_s, a, T);
  }
  double lo_amp = 1e9, hi_amp = 0, sum = 0;
  int n = 0;
  for (int cycle = 10; cycle < 45; ++cycle) {
    double lo = 1e9, hi = -1e9;
    for (std::size_t k = 0; k < dense.size(); ++k) {
      const double t = static_cast<double>(k) * 1e-3;
      if (t < cycle * P || t >= (cycle + 1) * P) continue;
      lo = std::min(lo, dense[k]), hi = std::max(hi, dense[k]), sum += dense[k], ++n;
    }
    const double amp = 0.5 * (hi - lo);
    lo_amp = std::min(lo_amp, amp), hi_amp = std::max(hi_amp, amp);
    EXPECT_LE(amp, bound * 1.001) << "cycle " << cycle;  // the profile's own bound
  }
  EXPECT_LT(std::fabs(sum / n), 1e-3);  // centred
  EXPECT_GT(lo_amp, 0.93 * bound);
  EXPECT_LT(hi_amp - lo_amp, 0.06 * bound);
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
