// The in-flight command replay (controller/in_flight_commands.h) against hand-computed profiles.
#include "controller/in_flight_commands.h"

#include <gtest/gtest.h>

namespace ipamacs::controller {
namespace {

constexpr double kTol = 1e-12;

// Nothing recorded: the profile keeps v_act (a move, the start).
TEST(InFlightCommands, NothingRecordedKeepsTheVelocity) {
  InFlightCommands f;
  f.reserve(4);
  const auto p = f.predict(1.0, 2.0, 50.0, 0.016);
  EXPECT_NEAR(p.distance_mm, 2.0 * 0.016, kTol);
  EXPECT_NEAR(p.velocity_mm_s, 2.0, kTol);
}

// One command that has acted (L < T): the ramp from v_act towards it over L. v_act = 0,
// target 1 mm/s, a = 50 mm/s²: 20 ms of ramp, so over L = 16 ms the profile reaches 0.8 mm/s
// and travels 0.8·0.016/2 = 6.4 µm.
TEST(InFlightCommands, AnActedCommandIsTheRampsTarget) {
  InFlightCommands f;
  f.reserve(4);
  f.record(0.5, 1.0);
  const auto p = f.predict(1.0, 0.0, 50.0, 0.016);
  EXPECT_NEAR(p.velocity_mm_s, 0.8, kTol);
  EXPECT_NEAR(p.distance_mm, 0.0064, kTol);
  EXPECT_EQ(f.size(), 1u);
}

// Pending commands act in turn. At now = 0: v_act = 2, acting target 2 (recorded at −0.01);
// pending 1 mm/s at 0.004, 0 at 0.010; a = 100, horizon 0.016:
//   [0, 0.004]      at 2:                       8 µm
//   [0.004, 0.010]  2 → 1 takes 10 ms: 6 ms of it, ends at 1.4 mm/s: (2 + 1.4)/2·0.006 = 10.2 µm
//   [0.010, 0.016]  1.4 → 0 takes 14 ms: ends at 0.8: (1.4 + 0.8)/2·0.006 = 6.6 µm
// 24.8 µm, 0.8 mm/s. The superseded −0.01 record is dropped once 0.004 has acted.
TEST(InFlightCommands, PendingCommandsActInTurn) {
  InFlightCommands f;
  f.reserve(8);
  f.record(-0.01, 2.0);
  f.record(0.004, 1.0);
  f.record(0.010, 0.0);
  const auto p = f.predict(0.0, 2.0, 100.0, 0.016);
  EXPECT_NEAR(p.distance_mm, 0.0248, kTol);
  EXPECT_NEAR(p.velocity_mm_s, 0.8, kTol);
  EXPECT_EQ(f.size(), 3u);
  f.predict(0.005, 2.0, 100.0, 0.016);
  EXPECT_EQ(f.size(), 2u);  // −0.01 superseded by 0.004
  f.clear();
  EXPECT_NEAR(f.predict(0.0, 3.0, 100.0, 0.01).distance_mm, 0.03, kTol);
}

// A full ring drops its oldest record and never allocates; unreserved, nothing is recorded.
TEST(InFlightCommands, AFullRingDropsTheOldest) {
  InFlightCommands f;
  f.record(0.0, 5.0);
  EXPECT_EQ(f.size(), 0u);
  f.reserve(2);
  f.record(0.001, 1.0);
  f.record(0.002, 2.0);
  f.record(0.003, 3.0);
  EXPECT_EQ(f.size(), 2u);
  // At 0.0035 both 0.002 and 0.003 have acted: the target is 3 mm/s.
  EXPECT_NEAR(f.predict(0.0035, 3.0, 100.0, 0.01).velocity_mm_s, 3.0, kTol);
}

}  // namespace
}  // namespace ipamacs::controller
