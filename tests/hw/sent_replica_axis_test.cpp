// The host's view of an axis behind a GCS controller (hw/gcs/sent_replica_axis.h), on a manual
// clock and an inner axis that does not move by itself (as a stage behind a command path that
// has not yet delivered the command): velocity and profile position are the trapezoid of the
// commands sent, acting when sent, hand-computed; every command reaches the inner axis; the
// following error and the re-anchoring of a replica at rest are GcsAxis's.
#include "hw/gcs/sent_replica_axis.h"

#include <gtest/gtest.h>

#include <array>
#include <stdexcept>

namespace ipamacs::hw {
namespace {

constexpr double kTol = 1e-12;

struct ManualClock final : Clock {
  double t = 0.0;
  double now_s() override { return t; }
  void wait_until(double t_s) override { t = t_s; }
};

// Records the last command; its position is whatever the test sets (the stage "lags").
struct StillAxis final : MotionAxis {
  double x = 1.0, v = 0.0, target = 0.0;
  int commands = 0;
  void move_to(double t, double vel, double a, double d) override {
    if (!(vel > 0 && a > 0 && d > 0)) throw std::invalid_argument("bad move");
    target = t;
    ++commands;
  }
  void set_velocity(double vel, double a, double d) override {
    if (!(a > 0 && d > 0)) throw std::invalid_argument("bad velocity");
    v = vel;
    ++commands;
  }
  void stop(double) override { ++commands; }
  double position_mm() const override { return x; }
  double velocity_mm_s() const override { return 0.0; }  // nothing has acted yet
  TravelLimits travel_limits() const override { return {-5.0, 5.0}; }
  double max_velocity_mm_s() const override { return 15.0; }
  double acceleration_mm_s2() const override { return 200.0; }
  double encoder_resolution_mm() const override { return 1.25e-4; }
};

TEST(SentReplicaAxis, VelocityIsTheTrapezoidOfTheCommandsSentNotTheStagesState) {
  ManualClock clock;
  StillAxis stage;
  SentReplicaAxis axis(stage, clock);
  EXPECT_TRUE(axis.profile_is_sent_replica());
  EXPECT_FALSE(stage.profile_is_sent_replica());
  EXPECT_EQ(axis.profile_position_mm(), 1.0);  // at rest where the stage is
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);

  // 2 mm/s at a = 100 mm/s²: 1 mm/s and 1 + ½·100·0.01² = 1.005 mm after 10 ms, whatever the
  // stage has done; 2 mm/s from 20 ms on (1.02 mm), 1.04 mm at 30 ms.
  axis.set_velocity(2.0, 100.0, 50.0);
  EXPECT_EQ(stage.v, 2.0);
  clock.t = 0.01;
  EXPECT_NEAR(axis.velocity_mm_s(), 1.0, kTol);
  EXPECT_NEAR(axis.profile_position_mm(), 1.005, kTol);
  EXPECT_EQ(stage.velocity_mm_s(), 0.0);
  clock.t = 0.03;
  EXPECT_NEAR(axis.velocity_mm_s(), 2.0, kTol);
  EXPECT_NEAR(axis.profile_position_mm(), 1.04, kTol);

  // Stop at d = 50 mm/s²: the stopping point 1.04 + 2·2/(2·50) = 1.08 mm, 1 mm/s after 20 ms,
  // at rest there after 40 ms. A second stop while stopping changes nothing.
  axis.set_velocity(0.0, 100.0, 50.0);
  clock.t = 0.05;
  EXPECT_NEAR(axis.velocity_mm_s(), 1.0, kTol);
  EXPECT_NEAR(axis.profile_position_mm(), 1.08 - 0.5 * 50.0 * 0.02 * 0.02, kTol);
  axis.set_velocity(0.0, 100.0, 25.0);
  clock.t = 0.1;
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  EXPECT_NEAR(axis.profile_position_mm(), 1.08, kTol);
  EXPECT_EQ(stage.commands, 3);  // every command reached the stage

  // A reading: the following error is replica − reading; a replica at rest is re-anchored.
  stage.x = 1.07;
  EXPECT_EQ(axis.position_mm(), 1.07);
  EXPECT_NEAR(axis.following_error_mm(), 0.01, kTol);
  EXPECT_EQ(axis.profile_position_mm(), 1.07);
}

TEST(SentReplicaAxis, MovesStopsAndRefusalsAreTheGcsAxisOnes) {
  ManualClock clock;
  StillAxis stage;
  SentReplicaAxis axis(stage, clock);
  // A negative velocity runs towards the lower travel limit: after 10 ms at a = 100 mm/s²,
  // −1 mm/s.
  axis.set_velocity(-3.0, 100.0, 100.0);
  clock.t = 0.01;
  EXPECT_NEAR(axis.velocity_mm_s(), -1.0, kTol);
  // stop(d) ramps down at d from there: 0.5 mm/s after 5 ms at d = 100.
  axis.stop(100.0);
  clock.t = 0.015;
  EXPECT_NEAR(axis.velocity_mm_s(), -0.5, kTol);
  clock.t = 1.0;
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  // move_to: the trapezoid to the target, 0.5 mm at 1 mm/s, a = d = 100: cruising at 0.25 s
  // (0.005 + 0.24 mm on), at rest on the target from 0.51 s on.
  const double p0 = axis.profile_position_mm();
  axis.move_to(p0 + 0.5, 1.0, 100.0, 100.0);
  EXPECT_EQ(stage.target, p0 + 0.5);
  clock.t = 1.25;
  EXPECT_NEAR(axis.velocity_mm_s(), 1.0, kTol);
  EXPECT_NEAR(axis.profile_position_mm(), p0 + 0.245, 1e-9);
  clock.t = 1.6;
  EXPECT_NEAR(axis.profile_position_mm(), p0 + 0.5, 1e-9);
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  // A command the stage refuses leaves the replica as it was.
  EXPECT_THROW(axis.set_velocity(2.0, 0.0, 100.0), std::invalid_argument);
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  // The rest is the stage's.
  EXPECT_EQ(axis.max_velocity_mm_s(), 15.0);
  EXPECT_EQ(axis.acceleration_mm_s2(), 200.0);
  EXPECT_EQ(axis.encoder_resolution_mm(), 1.25e-4);
  EXPECT_EQ(axis.travel_limits().max_mm, 5.0);
}

// The view: the flagged axes behind a replica each, the others, the clock and the rest as given.
TEST(SentReplicaAxis, TheViewWrapsTheFlaggedAxesOnly) {
  ManualClock clock;
  StillAxis x, y, z;
  RigHandles h;
  h.axes = {&x, &y, &z};
  h.clock = &clock;
  const SentReplicaView view(h, {false, false, true});
  EXPECT_EQ(view.handles().axes[0], &x);
  EXPECT_EQ(view.handles().axes[1], &y);
  ASSERT_NE(view.handles().axes[2], &z);
  EXPECT_TRUE(view.handles().axes[2]->profile_is_sent_replica());
  EXPECT_EQ(view.handles().clock, &clock);
  EXPECT_EQ(view.handles().force, nullptr);
  // Asked back, the view's handles say which axes are replicas.
  EXPECT_EQ(sent_replica_axes(view.handles()), (std::array<bool, 3>{false, false, true}));
  EXPECT_EQ(sent_replica_axes(h), (std::array<bool, 3>{false, false, false}));
  // Commands reach the stage behind it; its velocity is the replica's (1 mm/s after 10 ms).
  view.handles().axes[2]->set_velocity(2.0, 100.0, 100.0);
  EXPECT_EQ(z.v, 2.0);
  clock.t = 0.01;
  EXPECT_NEAR(view.handles().axes[2]->velocity_mm_s(), 1.0, kTol);
  const SentReplicaView none(h, {});
  EXPECT_EQ(none.handles().axes[2], &z);
}

}  // namespace
}  // namespace ipamacs::hw
