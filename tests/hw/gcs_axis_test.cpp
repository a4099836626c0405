// GcsAxis (hw::MotionAxis over GCS) against the emulated reference stage: limits and
// acceleration read from the controller, explicit servo/referencing, move_to to the target,
// velocity contouring as a far target at the commanded speed, the profile-velocity replica
// against the controller's own profile, deferred refusals, stop, and a dropped link.
#include "hw/gcs/gcs_axis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hw/gcs/gcs_emulator.h"
#include "tests/hw/gcs_test_link.h"

namespace ipamacs::hw {
namespace {

using testing::Link;

constexpr double kServoCycleS = 409.6e-6;  // the reference stage's PMD servo cycle

// Axis 1 (X) with 20 mm of travel, so the limits visibly come from TMN?/TMX? (±10 mm), not
// from the defaults (±12.5 mm).
GcsEmulatorOptions options_with_short_x() {
  GcsEmulatorOptions o = emulator_options_for_rig(model::default_rig_params());
  o.stages[0].travel_mm = 20.0;
  return o;
}

class GcsAxisTest : public ::testing::TestWithParam<Link> {
 protected:
  GcsAxisTest() : emulator(options_with_short_x()) {}
  void SetUp() override {
    gcs = testing::connect(emulator, GetParam());
    axis = std::make_unique<GcsAxis>(gcs, GcsAxisOptions{});
  }
  void make_ready() {
    axis->servo_on();
    axis->reference();
    ASSERT_TRUE(axis->referenced());
  }
  // Average speed over `window_s` from two position readings [mm/s], and how well two
  // readings can measure it: each position was sampled somewhere inside its query's round
  // trip, at a model time rounded up to the next 409.6 µs servo cycle, so the window is known
  // to ±(rtt₀ + rtt₁ + 2 cycles); plus ±2 encoder counts of servo ripple.
  struct Speed {
    double mm_s, tolerance;
  };
  Speed speed_over(double window_s, double v_expected) {
    double t0 = testing::wall_s();
    const double p0 = axis->position_mm();
    const double rtt0 = testing::wall_s() - t0;
    std::this_thread::sleep_for(std::chrono::duration<double>(window_s));
    double t1 = testing::wall_s();
    const double p1 = axis->position_mm();
    const double rtt1 = testing::wall_s() - t1;
    t0 += 0.5 * rtt0;
    t1 += 0.5 * rtt1;
    const double window = t1 - t0;
    return {(p1 - p0) / window,
            std::fabs(v_expected) * (rtt0 + rtt1 + 2.0 * kServoCycleS) / window +
                2.0 * (1.0 / 8000.0) / window};
  }

  GcsEmulator emulator;
  std::shared_ptr<GcsClient> gcs;
  std::unique_ptr<GcsAxis> axis;
};

TEST_P(GcsAxisTest, ReadsTravelAndAccelerationFromTheController) {
  EXPECT_EQ(axis->travel_limits().min_mm, -10.0);
  EXPECT_EQ(axis->travel_limits().max_mm, 10.0);
  EXPECT_EQ(axis->acceleration_mm_s2(), 200.0);  // ACC? of the reference stage
  EXPECT_EQ(axis->max_velocity_mm_s(), 15.0);
  EXPECT_FALSE(axis->servo_enabled());  // the constructor moved nothing, switched nothing
  EXPECT_FALSE(axis->referenced());
  GcsAxisOptions y;
  y.axis_id = "2";
  y.stage_name = "IPAMACS-REF-Y";
  y.acceleration_mm_s2 = 150.0;  // the rig file's value wins over ACC?
  const GcsAxis axis_y(gcs, y);
  EXPECT_EQ(axis_y.travel_limits().max_mm, 12.5);
  EXPECT_EQ(axis_y.acceleration_mm_s2(), 150.0);
  // Per mode, the rig file's [stage] accelerations where given (as the simulated rig), else
  // the axis' own.
  EXPECT_EQ(axis_y.mode_acceleration_mm_s2(MotionMode::kForce), 150.0);
  GcsAxisOptions z;
  z.axis_id = "3";
  z.formula_acceleration_mm_s2 = 246.0;
  z.force_acceleration_mm_s2 = 60.0;
  const GcsAxis axis_z(gcs, z);
  EXPECT_EQ(axis_z.mode_acceleration_mm_s2(MotionMode::kFormula), 246.0);
  EXPECT_EQ(axis_z.mode_acceleration_mm_s2(MotionMode::kForce), 60.0);
  EXPECT_EQ(axis_z.mode_acceleration_mm_s2(MotionMode::kAbsolute), 200.0);
  z.force_acceleration_mm_s2 = -1.0;
  EXPECT_THROW(GcsAxis(gcs, z), std::invalid_argument);
}

TEST_P(GcsAxisTest, RefusesAnAxisOrStageTheControllerDoesNotHave) {
  GcsAxisOptions o;
  o.axis_id = "4";
  try {
    GcsAxis bad(gcs, o);
    ADD_FAILURE() << "axis 4 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has no axis '4' (its axes: 1, 2, 3)"), std::string::npos)
        << e.what();
  }
  o.axis_id = "1";
  o.stage_name = "M-111.1DG";
  try {
    GcsAxis bad(gcs, o);
    ADD_FAILURE() << "wrong stage accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the controller has stage 'IPAMACS-REF-X' configured, "
                                         "the rig file expects 'M-111.1DG'"),
              std::string::npos)
        << e.what();
  }
}

TEST_P(GcsAxisTest, MoveToReachesTheTargetOnceServoIsOnAndTheAxisReferenced) {
  try {
    axis->move_to(0.3, 3.0, 200.0, 200.0);
    ADD_FAILURE() << "moved before servo on and referencing";
  } catch (const GcsError& e) {
    EXPECT_EQ(e.code(), kGcsMoveWithoutRefOrNoServo);
  }
  make_ready();
  axis->move_to(0.3, 3.0, 200.0, 200.0);
  EXPECT_GT(axis->velocity_mm_s(), 0.0);
  ASSERT_TRUE(testing::wait_until([&] { return axis->on_target(); }, 2.0));
  EXPECT_NEAR(axis->position_mm(), 0.3, GcsEmulatorOptions().on_target_window_mm);
  // The replica's trapezoid (0.115 s) has ended too: velocity exactly 0, as the control
  // program's "arrived" test requires.
  EXPECT_TRUE(testing::wait_until([&] { return axis->velocity_mm_s() == 0.0; }, 0.1));
  EXPECT_THROW(axis->move_to(0.3, 16.0, 200.0, 200.0), std::invalid_argument);  // > 15 mm/s
  EXPECT_THROW(axis->move_to(11.0, 1.0, 200.0, 200.0), GcsError);  // beyond TMX: error 7
}

TEST_P(GcsAxisTest, SetVelocityMovesAtTheCommandedSpeedTowardsTheTravelLimit) {
  make_ready();
  GcsAxisOptions no_deadman;
  no_deadman.deadman_s = 0.0;  // the far target is the travel limit
  axis.reset();
  axis = std::make_unique<GcsAxis>(gcs, no_deadman);
  axis->set_velocity(2.0, 200.0, 200.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(40));  // past the 10 ms ramp
  GcsAxisSnapshot s = emulator.axis(0);
  EXPECT_EQ(s.target_mm, 10.0);  // the far target: TMX
  // The controller's profile runs at the commanded speed (Fixed16 rounding: 1e-6 relative).
  EXPECT_NEAR(s.profile_velocity_mm_s, 2.0, 1e-5);
  EXPECT_EQ(axis->velocity_mm_s(), 2.0);
  // The stage itself, from two POS? readings 0.2 s apart.
  const Speed forward = speed_over(0.2, 2.0);
  EXPECT_NEAR(forward.mm_s, 2.0, forward.tolerance);
  EXPECT_NEAR(axis->measured_velocity_mm_s(), 2.0, forward.tolerance);
  // Reverse: the far target becomes TMN.
  axis->set_velocity(-1.0, 200.0, 200.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(40));
  s = emulator.axis(0);
  EXPECT_EQ(s.target_mm, -10.0);
  EXPECT_NEAR(s.profile_velocity_mm_s, -1.0, 1e-5);
  const Speed backward = speed_over(0.2, -1.0);
  EXPECT_NEAR(backward.mm_s, -1.0, backward.tolerance);
  // v = 0: a ramp-down at d to the replica's stopping point, where the controller stops too
  // (apart from the replica's timing error, ≤ 10 ms at 1 mm/s = 10 µm).
  axis->set_velocity(0.0, 200.0, 200.0);
  ASSERT_TRUE(testing::wait_until([&] { return axis->on_target(); }, 1.0));
  s = emulator.axis(0);
  EXPECT_NEAR(s.target_mm, s.commanded_mm, 0.5 / 8000.0 + 1e-9);  // the TG lands on a count
  EXPECT_EQ(axis->velocity_mm_s(), 0.0);
  EXPECT_NEAR(axis->position_mm(), s.commanded_mm, GcsEmulatorOptions().on_target_window_mm);
}

TEST_P(GcsAxisTest, ProfileReplicaFollowsTheControllersRamp) {
  make_ready();
  // A slow ramp (20 mm/s² to 8 mm/s: 0.4 s), sampled every 10 ms: the replica's velocity
  // against the emulator's trajectory generator, both read within [t₀, t₁]. The replica
  // starts the ramp at the command's write + rtt/2 (rtt: the running typical POS? round trip,
  // at most the largest one measured), so somewhere in [c₀, c₁ + rtt_max/2] around the call;
  // the emulator reports when its thread really took the MOV up (on a busy machine, ms
  // late). The replica's error is a times the difference of the two starts (gcs_axis.h), plus
  // a·(t₁ − t₀) for the reads and a·(one 0.41 ms servo cycle) for the controller's cycle.
  const double rtt_max = axis->position_round_trips().max_s;
  const double c0 = testing::wall_s();
  axis->set_velocity(8.0, 20.0, 20.0);
  const double c1 = testing::wall_s();
  int compared = 0;
  for (int k = 0; k < 100 && compared < 10; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const double t0 = testing::wall_s();
    const double replica = axis->velocity_mm_s();
    const GcsAxisSnapshot controller = emulator.axis(0);
    const double read_s = testing::wall_s() - t0;
    const double v = controller.profile_velocity_mm_s;
    if (v < 0.1 || v > 7.9) continue;  // only inside the ramp
    ASSERT_GT(controller.move_started_s, 0.0);
    const double start_error_s =
        std::max(std::fabs(controller.move_started_s - c0),
                 std::fabs(c1 + 0.5 * rtt_max - controller.move_started_s));
    EXPECT_NEAR(replica, v, 20.0 * (start_error_s + read_s + kServoCycleS))
        << "sample " << k << ", the controller took the command up "
        << controller.move_started_s - c1 << " s after it was sent";
    ++compared;
  }
  EXPECT_GE(compared, 1);  // the ramp lasts 0.4 s
  axis->stop(200.0);       // HLT: error 10 is expected, not thrown
  ASSERT_TRUE(testing::wait_until([&] { return !emulator.axis(0).moving; }, 1.0));
  EXPECT_TRUE(testing::wait_until([&] { return axis->velocity_mm_s() == 0.0; }, 0.2));
}

TEST_P(GcsAxisTest, SendsOnlyWhenTheVelocityChangesAndOneQueryPerPosition) {
  make_ready();
  long c0 = emulator.commands_received();
  axis->position_mm();
  EXPECT_EQ(emulator.commands_received() - c0, 1);  // POS?
  c0 = emulator.commands_received();
  axis->set_velocity(0.0, 200.0, 200.0);   // standing: nothing to stop
  axis->set_velocity(1e-9, 200.0, 200.0);  // below VEL's resolution: a stop, not "VEL 1 0"
  axis->position_mm();
  EXPECT_EQ(emulator.commands_received() - c0, 1);
  c0 = emulator.commands_received();
  axis->set_velocity(1.5, 200.0, 200.0);  // ACC/DEC first sent: ACC, DEC, VEL, MOV, ERR?
  axis->position_mm();                    // waits for its answer, so all of it has arrived
  EXPECT_EQ(emulator.commands_received() - c0, 6);
  c0 = emulator.commands_received();
  axis->set_velocity(1.5, 200.0, 200.0);  // unchanged: nothing
  axis->position_mm();
  EXPECT_EQ(emulator.commands_received() - c0, 1);
  c0 = emulator.commands_received();
  axis->set_velocity(1.25, 200.0, 200.0);  // VEL, MOV, ERR?
  axis->position_mm();
  EXPECT_EQ(emulator.commands_received() - c0, 4);
  EXPECT_EQ(axis->position_round_trips().count, 7);  // 5 here, the constructor's, reference()'s
  EXPECT_GT(axis->position_round_trips().last_s, 0.0);
  axis->stop(200.0);
}

TEST_P(GcsAxisTest, ARefusedVelocityCommandSurfacesWithTheNextExchange) {
  axis->set_velocity(1.0, 200.0, 200.0);  // servo off: refused, but not waited for
  try {
    axis->position_mm();
    ADD_FAILURE() << "the refusal went unnoticed";
  } catch (const GcsError& e) {
    EXPECT_EQ(e.code(), kGcsMoveWithoutRefOrNoServo);
    EXPECT_NE(
        std::string(e.what()).find("DEC 1 200.000000; VEL 1 1.000000; MOV 1 0.252500' failed"),
        std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(axis->position_mm());
  EXPECT_THROW(axis->set_velocity(20.0, 200.0, 200.0), std::invalid_argument);
  // The refused far target is not taken for running: the same command goes out again.
  make_ready();
  axis->set_velocity(1.0, 200.0, 200.0);
  axis->position_mm();
  EXPECT_NEAR(emulator.axis(0).target_mm, 0.2525, 1e-6);  // the dead-man target, 1·0.25 + 1/400
  axis->stop(200.0);
}

TEST_P(GcsAxisTest, ReferencesAtTheNegativeLimitWhenConfigured) {
  GcsEmulatorOptions o = options_with_short_x();
  o.power_on_position_mm[0] = -9.8;
  GcsEmulator emu(o);
  auto link = testing::connect(emu, GetParam());
  GcsAxisOptions a;
  a.reference_method = parse_reference_method("fnl");
  GcsAxis x(link, a);
  EXPECT_NEAR(x.position_mm(), 0.0, 1e-6);  // counter at power-on
  x.servo_on();
  x.reference();
  ASSERT_TRUE(testing::wait_until([&] { return x.on_target(); }, 1.0));
  EXPECT_NEAR(x.position_mm(), -10.0, 1e-3);
  EXPECT_THROW(parse_reference_method("home"), std::invalid_argument);
}

TEST_P(GcsAxisTest, TheDeadManTargetKeepsTheSpeedWhileUpdatesArrive) {
  // The far target is renewed (to v·D + v²/(2d) ahead) at the first update after half the
  // horizon D is used up, and the controller brakes only when it gets within v²/(2d) of it,
  // a whole D after the renewal: so the speed holds exactly when no two updates are more than
  // D/2 apart. With D = 1 s that is a precondition a busy machine still meets (it is checked
  // below); the renewal logic does not depend on D.
  GcsAxisOptions o;
  o.deadman_s = 1.0;
  axis = std::make_unique<GcsAxis>(gcs, o);
  make_ready();
  // 2 mm/s at d = 200 mm/s²: the target runs 2·1 + 2²/400 = 2.01 mm ahead of the profile.
  const double p0 = axis->position_mm();
  axis->set_velocity(2.0, 200.0, 200.0);
  axis->position_mm();
  EXPECT_NEAR(emulator.axis(0).target_mm, p0 + 2.01, 1e-6);
  // Updated every 20 ms for 2.5 s (5 mm, 2.5 horizons: four renewals), the speed never drops.
  double min_speed = 1e9, longest_gap_s = 0, last_call_s = testing::wall_s();
  for (int k = 0; k < 125; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    axis->position_mm();
    const double now = testing::wall_s();
    longest_gap_s = std::max(longest_gap_s, now - last_call_s);
    last_call_s = now;
    axis->set_velocity(2.0, 200.0, 200.0);
    if (k >= 2) min_speed = std::min(min_speed, emulator.axis(0).profile_velocity_mm_s);
  }
  ASSERT_LT(longest_gap_s, 0.5 * o.deadman_s) << "the precondition did not hold";
  EXPECT_NEAR(min_speed, 2.0, 1e-5);
  // Not renewed at the last update: at least half a horizon (plus v²/(2d), which covers the
  // replica's few ms of timing error) was left then, less what the stage ran since. The POS?
  // first: its answer comes after the update was executed (set_velocity does not wait).
  axis->position_mm();
  const GcsAxisSnapshot s = emulator.axis(0);
  const double since_s = testing::wall_s() - last_call_s;
  EXPECT_GT(s.target_mm - s.commanded_mm, 0.5 * 2.0 * o.deadman_s - 2.0 * since_s);
  axis->stop(200.0);
}

TEST_P(GcsAxisTest, ADroppedLinkMidRunIsReportedAndTheDeadManStopsTheStage) {
  make_ready();
  axis->set_velocity(1.0, 200.0, 200.0);
  const double p_sent = axis->position_mm();  // the replica's start: target = p + 0.2525
  emulator.drop_connections();
  EXPECT_THROW(
      {
        for (int k = 0; k < 3; ++k) axis->position_mm();
      },
      TransportError);
  EXPECT_THROW(axis->stop(200.0), TransportError);  // the HLT cannot be delivered either
  axis.reset();                                     // and nothing hangs on the way out
  gcs.reset();
  // The controller, unaware, runs on to the dead-man target and stops there by itself:
  // 1·0.25 + 1²/400 = 0.2525 mm from where the command started.
  ASSERT_TRUE(testing::wait_until([&] { return !emulator.axis(0).moving; }, 2.0));
  EXPECT_NEAR(emulator.axis(0).commanded_mm, p_sent + 0.2525, 1e-3);
}

TEST_P(GcsAxisTest, WithoutTheDeadManALostLinkLeavesTheStageRunningToTheTravelLimit) {
  make_ready();
  GcsAxisOptions no_deadman;
  no_deadman.deadman_s = 0.0;
  axis.reset();
  axis = std::make_unique<GcsAxis>(gcs, no_deadman);
  axis->set_velocity(1.0, 200.0, 200.0);
  axis->position_mm();
  emulator.drop_connections();
  EXPECT_THROW(axis->position_mm(), TransportError);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_TRUE(emulator.axis(0).moving);  // why the dead-man is on by default
  EXPECT_EQ(emulator.axis(0).target_mm, 10.0);
}

INSTANTIATE_TEST_SUITE_P(Links, GcsAxisTest, ::testing::Values(Link::kTcp, Link::kPty),
                         [](const ::testing::TestParamInfo<Link>& i) {
                           return testing::link_name(i.param);
                         });

}  // namespace
}  // namespace ipamacs::hw
