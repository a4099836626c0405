// The GCS emulator as a controller: model stages advanced in real time behind the commands,
// referencing, moves, stops, servo state, several clients, and its ground truth. Driven
// through the client over TCP (the framing itself is covered in gcs_client_test.cpp).
#include "hw/gcs/gcs_emulator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "hw/gcs/gcs_client.h"
#include "tests/hw/gcs_test_link.h"

namespace ipamacs::hw {
namespace {

using testing::Link;

GcsEmulatorOptions reference_options() {
  return emulator_options_for_rig(model::default_rig_params());
}

bool on_target(GcsClient& gcs, const char* axis) {
  return gcs.query_bool(std::string("ONT? ") + axis, axis);
}

TEST(GcsEmulator, ModelTimeFollowsTheMonotonicClock) {
  GcsEmulator emu;
  // Each model-time reading is bracketed by wall-clock readings, so the interval the model
  // saw lies between the inner and the outer wall interval whatever the scheduler does between
  // the reads (on a busy machine a preemption there lasts milliseconds).
  const double b0 = testing::wall_s(), m0 = emu.axis(0).time_s, a0 = testing::wall_s();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double b1 = testing::wall_s(), m1 = emu.axis(0).time_s, a1 = testing::wall_s();
  // Within two servo cycles of that range (the model steps in 409.6 µs cycles).
  EXPECT_GE(m1 - m0, (b1 - a0) - 2 * 409.6e-6);
  EXPECT_LE(m1 - m0, (a1 - b0) + 2 * 409.6e-6);
  EXPECT_GT(m1 - m0, 0.09);  // it did follow the 100 ms
}

TEST(GcsEmulator, ReferenceSwitchAndLimitSwitchesSetThePositionCounter) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_position_mm = {0.3, -12.3, 12.4};  // true carriage positions
  GcsEmulator emu(o);
  auto gcs = testing::connect(emu, Link::kTcp);
  EXPECT_EQ(gcs->query_double("POS? 1", "1"), 0.0);  // the counter starts at 0 wherever it is
  EXPECT_NEAR(gcs->query_double("POS? 2", "2"), 0.0, 1e-6);
  gcs->command("SVO 1 1 2 1 3 1");
  gcs->command("FRF 1");
  gcs->command("FNL 2");
  gcs->command("FPL 3");
  EXPECT_FALSE(gcs->query_bool("FRF? 1", "1"));
  EXPECT_TRUE(emu.axis(0).referencing);
  ASSERT_TRUE(testing::wait_until(
      [&] {
        return gcs->query_bool("FRF? 1", "1") && gcs->query_bool("FRF? 2", "2") &&
               gcs->query_bool("FRF? 3", "3");
      },
      2.0));
  // Referenced: the counter reads the true position, 0 at the switch, TMN / TMX at the ends
  // (within the servo's settling at the end of the referencing move: 1 µm).
  ASSERT_TRUE(
      testing::wait_until([&] { return on_target(*gcs, "1") && on_target(*gcs, "2"); }, 1.0));
  EXPECT_NEAR(gcs->query_double("POS? 1", "1"), 0.0, 1e-3);
  EXPECT_NEAR(gcs->query_double("POS? 2", "2"), -12.5, 1e-3);
  EXPECT_NEAR(gcs->query_double("POS? 3", "3"), 12.5, 1e-3);
  EXPECT_NEAR(emu.axis(1).position_mm, -12.5, 1e-3);
  gcs->command("MOV 2 -12");  // now moves are allowed
}

TEST(GcsEmulator, MoveTakesTheTrapezoidsTimeAndEndsOnTarget) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_ready = true;
  GcsEmulator emu(o);
  auto gcs = testing::connect(emu, Link::kTcp);
  gcs->command("VEL 1 2\nACC 1 200\nDEC 1 200");
  const double t0 = testing::wall_s();
  gcs->command("MOV 1 0.2");
  EXPECT_FALSE(on_target(*gcs, "1"));
  EXPECT_EQ(gcs->query_double("MOV? 1", "1"), 0.2);
  ASSERT_TRUE(testing::wait_until([&] { return on_target(*gcs, "1"); }, 2.0));
  // 0.2 mm at 2 mm/s with 200 mm/s² ramps: 0.01 + 0.09 + 0.01 s. Real time cannot be beaten,
  // up to one servo cycle: the model steps in whole cycles until its time is ≥ the clock
  // (Stage::run_until), so it runs up to 409.6 µs ahead, and the profile's end can be seen that
  // much before the wall clock gets there (it failed so once under TSan: 0.109967 s).
  EXPECT_GE(testing::wall_s() - t0, 0.11 - 409.6e-6);
  EXPECT_NEAR(gcs->query_double("POS? 1", "1"), 0.2, o.on_target_window_mm);
  const GcsAxisSnapshot s = emu.axis(0);
  EXPECT_FALSE(s.moving);
  EXPECT_NEAR(s.commanded_mm, 0.2, 1e-6);  // the TG lands on the count (0.125 µm)
  EXPECT_NEAR(s.position_mm, gcs->query_double("POS? 1", "1"), 2e-4);  // same instant, ±servo
}

TEST(GcsEmulator, SeveralAxesInOneCommandAndSeveralClients) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_ready = true;
  GcsEmulator emu(o);
  auto a = testing::connect(emu, Link::kTcp);
  auto b = GcsClient::open(emu.open_pty());  // a second client, on the pty
  a->command("VEL 1 5 2 5\nMOV 1 0.05 2 -0.05");
  ASSERT_TRUE(testing::wait_until([&] { return on_target(*b, "1") && on_target(*b, "2"); }, 2.0));
  EXPECT_NEAR(b->query_double("POS? 1", "1"), 0.05, o.on_target_window_mm);
  EXPECT_NEAR(b->query_double("POS? 2", "2"), -0.05, o.on_target_window_mm);
  EXPECT_EQ(a->query_double("VEL? 2", "2"), 5.0);
  EXPECT_EQ(emu.connections_accepted(), 1);  // TCP clients only
}

TEST(GcsEmulator, HaltStopsSmoothlyAtDecAndSetsError10) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_ready = true;
  GcsEmulator emu(o);
  auto gcs = testing::connect(emu, Link::kTcp);
  gcs->command("VEL 1 4\nDEC 1 100\nMOV 1 5");
  // 4 mm/s in the TG's Fixed16 counts/cycle rounds to 3.9999978 mm/s.
  ASSERT_TRUE(
      testing::wait_until([&] { return emu.axis(0).profile_velocity_mm_s >= 4.0 - 1e-5; }, 1.0));
  gcs->send("HLT 1");
  EXPECT_EQ(gcs->error_code(), kGcsStop);
  const double x_halt = emu.axis(0).commanded_mm;
  ASSERT_TRUE(testing::wait_until([&] { return !emu.axis(0).moving; }, 1.0));
  // From 4 mm/s at 100 mm/s²: v²/(2d) = 0.08 mm of braking, plus v·cycle/2 for the TG's
  // discrete stop (0.8 µm), less what passed before the snapshot — far short of 5 mm.
  const double x_stop = emu.axis(0).commanded_mm;
  EXPECT_GT(x_stop, x_halt);
  EXPECT_LE(x_stop - x_halt, 0.08 + 4.0 * 409.6e-6);
  EXPECT_LT(x_stop, 1.0);
  ASSERT_TRUE(testing::wait_until([&] { return on_target(*gcs, "1"); }, 1.0));
  // STP: every axis at once (velocity 0 in one servo cycle).
  gcs->command("MOV 1 3\nMOV 2 -3");
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  gcs->send("STP");
  EXPECT_EQ(gcs->error_code(), kGcsStop);
  const GcsAxisSnapshot x = emu.axis(0), y = emu.axis(1);
  EXPECT_EQ(x.profile_velocity_mm_s, 0.0);
  EXPECT_EQ(y.profile_velocity_mm_s, 0.0);
  EXPECT_LT(x.commanded_mm, 3.0);
}

TEST(GcsEmulator, ServoOffRefusesMovesAndServoOnHoldsWhereTheStageIs) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_ready = true;
  GcsEmulator emu(o);
  auto gcs = testing::connect(emu, Link::kTcp);
  EXPECT_TRUE(gcs->query_bool("SVO? 1", "1"));
  gcs->command("SVO 1 0");
  EXPECT_FALSE(gcs->query_bool("SVO? 1", "1"));
  EXPECT_FALSE(on_target(*gcs, "1"));
  EXPECT_FALSE(emu.axis(0).servo);
  try {
    gcs->command("MOV 1 0.1");
    ADD_FAILURE() << "moved with the servo off";
  } catch (const GcsError& e) {
    EXPECT_EQ(e.code(), kGcsMoveWithoutRefOrNoServo);
  }
  gcs->command("SVO 1 1");
  EXPECT_TRUE(emu.axis(0).referenced);  // switching the servo does not lose the reference
  ASSERT_TRUE(testing::wait_until([&] { return on_target(*gcs, "1"); }, 1.0));
  gcs->command("MOV 1 0.01");
}

}  // namespace
}  // namespace ipamacs::hw
