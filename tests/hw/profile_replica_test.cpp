// The host's replica of a controller's trapezoidal profile, against hand-computed trapezoids.
// Every phase has constant acceleration and advance() integrates it exactly, so the tolerance
// is rounding (1e-12 mm, mm/s).
#include "hw/gcs/profile_replica.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace ipamacs::hw {
namespace {

constexpr double kTol = 1e-12;

TEST(ProfileReplica, TrapezoidMatchesHandComputedPhases) {
  // 1 mm at 2 mm/s, a = d = 100 mm/s²: ramps of 0.02 s covering 0.02 mm each, cruise of
  // 0.96 mm for 0.48 s; 0.52 s in all.
  ProfileReplica p(0.0, 0.0);
  p.move(0.0, 1.0, 2.0, 100.0, 100.0);
  EXPECT_FALSE(p.at_rest());
  p.advance(0.01);
  EXPECT_NEAR(p.velocity_mm_s(), 1.0, kTol);
  EXPECT_NEAR(p.position_mm(), 0.005, kTol);
  p.advance(0.3);
  EXPECT_NEAR(p.velocity_mm_s(), 2.0, kTol);
  EXPECT_NEAR(p.position_mm(), 0.02 + 2.0 * 0.28, kTol);
  p.advance(0.51);
  EXPECT_NEAR(p.velocity_mm_s(), 1.0, kTol);
  EXPECT_NEAR(p.position_mm(), 1.0 - 0.005, kTol);
  p.advance(0.52 + 1e-9);
  EXPECT_TRUE(p.at_rest());
  EXPECT_EQ(p.velocity_mm_s(), 0.0);  // exactly: "the profile has ended"
  EXPECT_EQ(p.position_mm(), 1.0);
}

TEST(ProfileReplica, ShortMoveIsATriangle) {
  // 0.01 mm with a = d = 100: peak sqrt(a·R) = 1 mm/s after 0.01 s, at rest after 0.02 s.
  ProfileReplica p(1.0, -0.5);
  p.move(1.0, -0.49, 2.0, 100.0, 100.0);
  p.advance(1.01);
  EXPECT_NEAR(p.velocity_mm_s(), 1.0, kTol);
  EXPECT_NEAR(p.position_mm(), -0.495, kTol);
  p.advance(1.02 + 1e-9);
  EXPECT_TRUE(p.at_rest());
  EXPECT_EQ(p.position_mm(), -0.49);
}

TEST(ProfileReplica, BrakesAtTheDecelerationWhenItDiffersFromTheAcceleration) {
  // Negative direction, a = 100, d = 50, v_max = 5: ramp 0.05 s (0.125 mm), cruise, brake
  // 0.1 s over 0.25 mm; target −2 mm: cruise covers 1.625 mm in 0.325 s.
  ProfileReplica p(0.0, 0.0);
  p.move(0.0, -2.0, 5.0, 100.0, 50.0);
  p.advance(0.05);
  EXPECT_NEAR(p.velocity_mm_s(), -5.0, kTol);
  EXPECT_NEAR(p.position_mm(), -0.125, kTol);
  p.advance(0.05 + 0.325);
  EXPECT_NEAR(p.velocity_mm_s(), -5.0, kTol);
  EXPECT_NEAR(p.position_mm(), -1.75, kTol);
  p.advance(0.05 + 0.325 + 0.05);  // half way through the brake: 2.5 mm/s
  EXPECT_NEAR(p.velocity_mm_s(), -2.5, kTol);
  EXPECT_NEAR(p.position_mm(), -1.75 - (5.0 * 0.05 - 0.5 * 50.0 * 0.05 * 0.05), kTol);
  p.advance(0.5);
  EXPECT_TRUE(p.at_rest());
  EXPECT_EQ(p.position_mm(), -2.0);
}

TEST(ProfileReplica, AStoppingPointTargetIsAPureRampDown) {
  // Cruising at 2 mm/s; the GcsAxis' v = 0 command: target p + v²/(2d), v_max = |v|.
  ProfileReplica p(0.0, 0.0);
  p.move(0.0, 10.0, 2.0, 1e6, 1e6);  // near-instant ramp to 2 mm/s
  p.advance(0.1);
  ASSERT_NEAR(p.velocity_mm_s(), 2.0, kTol);
  const double x0 = p.position_mm();
  p.move(0.1, x0 + 4.0 / (2.0 * 100.0), 2.0, 100.0, 100.0);
  p.advance(0.11);
  EXPECT_NEAR(p.velocity_mm_s(), 1.0, 1e-9);
  p.advance(0.12 + 1e-9);
  EXPECT_TRUE(p.at_rest());
  EXPECT_NEAR(p.position_mm(), x0 + 0.02, kTol);
}

TEST(ProfileReplica, ReversalSlowsAtDecelThenSpeedsUpAtAccel) {
  ProfileReplica p(0.0, 0.0);
  p.move(0.0, 10.0, 2.0, 1e6, 1e6);
  p.advance(0.1);
  const double x0 = p.position_mm();
  p.move(0.1, -10.0, 3.0, 100.0, 50.0);  // moving away from the new target at 2 mm/s
  p.advance(0.1 + 0.04);                 // 2/d = 0.04 s to stand still
  EXPECT_NEAR(p.velocity_mm_s(), 0.0, 1e-9);
  EXPECT_NEAR(p.position_mm(), x0 + 4.0 / (2.0 * 50.0), 1e-9);
  p.advance(0.1 + 0.04 + 0.01);  // then a = 100 towards −10
  EXPECT_NEAR(p.velocity_mm_s(), -1.0, 1e-9);
}

TEST(ProfileReplica, LowerSpeedLimitSlowsAtDecel) {
  ProfileReplica p(0.0, 0.0);
  p.move(0.0, 10.0, 4.0, 1e6, 1e6);
  p.advance(0.1);
  p.move(0.1, 10.0, 1.0, 100.0, 60.0);
  p.advance(0.1 + 0.025);  // (4 − 1)/60 = 0.05 s to reach 1 mm/s: half way, 2.5 mm/s
  EXPECT_NEAR(p.velocity_mm_s(), 2.5, 1e-9);
  p.advance(0.2);
  EXPECT_NEAR(p.velocity_mm_s(), 1.0, 1e-9);
}

TEST(ProfileReplica, BadArgumentsThrowAndLeaveTheStateAlone) {
  ProfileReplica p(0.0, 1.0);
  EXPECT_THROW(p.move(0.0, 2.0, 0.0, 100.0, 100.0), std::invalid_argument);
  EXPECT_THROW(p.move(0.0, 2.0, 1.0, -1.0, 100.0), std::invalid_argument);
  EXPECT_THROW(p.move(0.0, std::numeric_limits<double>::quiet_NaN(), 1.0, 100.0, 100.0),
               std::invalid_argument);
  EXPECT_TRUE(p.at_rest());
  EXPECT_EQ(p.position_mm(), 1.0);
  p.move(0.0, 2.0, 1.0, 100.0, 100.0);
  p.advance(0.5);
  const double x = p.position_mm();
  p.advance(0.2);  // the past: ignored
  EXPECT_EQ(p.position_mm(), x);
  EXPECT_EQ(p.time_s(), 0.5);
}

}  // namespace
}  // namespace ipamacs::hw
