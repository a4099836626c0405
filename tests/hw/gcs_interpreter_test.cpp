// The GCS command interpreter alone, without sockets, threads or a clock: command lines in,
// the replies and error codes GCS specifies out (hw/gcs/gcs_interpreter.h), with model time
// advanced by hand.
#include "hw/gcs/gcs_interpreter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hw/gcs/gcs_client.h"

namespace ipamacs::hw {
namespace {

GcsEmulatorOptions reference_options() {
  return emulator_options_for_rig(model::default_rig_params());
}

// The error code ERR? reports (reading it clears it).
int error_of(GcsInterpreter& gcs) { return std::stoi(gcs.execute("ERR?")); }

TEST(GcsInterpreter, QueriesAnswerInGcsFraming) {
  GcsInterpreter gcs(reference_options());
  EXPECT_EQ(gcs.execute("*IDN?"), reference_options().idn + "\n");
  EXPECT_EQ(gcs.execute("SAI?"), "1 \n2 \n3\n");
  EXPECT_EQ(gcs.execute("CST? 2"), "2=IPAMACS-REF-Y\n");
  // Travel ±25/2 mm, power-on VEL 1 mm/s, servo off and not referenced at power-on.
  EXPECT_EQ(gcs.execute("TMN? 1 3"), "1=-12.500000 \n3=-12.500000\n");
  EXPECT_EQ(gcs.execute("TMX? 2"), "2=12.500000\n");
  EXPECT_EQ(gcs.execute("VEL? 1"), "1=1.000000\n");
  EXPECT_EQ(gcs.execute("SVO?"), "1=0 \n2=0 \n3=0\n");
  EXPECT_EQ(gcs.execute("FRF? 3"), "3=0\n");
  EXPECT_EQ(gcs.execute("  "), "");  // blank: nothing, but counted
  EXPECT_EQ(gcs.execute("ERR?"), "0\n");
  EXPECT_EQ(gcs.commands(), 10);
}

TEST(GcsInterpreter, RefusalsSetTheErrorCodeAndRefusedQueriesStaySilent) {
  GcsInterpreter gcs(reference_options());
  EXPECT_EQ(gcs.execute("MOV 1 1"), "");  // servo off
  EXPECT_EQ(error_of(gcs), kGcsMoveWithoutRefOrNoServo);
  EXPECT_EQ(error_of(gcs), kGcsNoError);  // ERR? cleared it
  EXPECT_EQ(gcs.execute("POS? 4"), "");   // unknown axis: no answer
  EXPECT_EQ(error_of(gcs), kGcsInvalidAxisIdentifier);
  gcs.execute("FOO 1");
  EXPECT_EQ(error_of(gcs), kGcsUnknownCommand);
  gcs.execute("SVO 1");  // a value missing
  EXPECT_EQ(error_of(gcs), kGcsParamSyntax);
  gcs.execute("SVO 1 2");  // only 0 or 1
  EXPECT_EQ(error_of(gcs), kGcsParamSyntax);
  gcs.execute("VEL 1 15.5");  // above max_velocity_mm_s = 15
  EXPECT_EQ(error_of(gcs), kGcsVelOutOfLimits);
  gcs.execute("ACC 1 0");
  EXPECT_EQ(error_of(gcs), kGcsParamOutOfRange);
  gcs.execute("FRF 1");  // servo off
  EXPECT_EQ(error_of(gcs), kGcsMoveWithoutRefOrNoServo);
  // A later error replaces an unread one; the transport's own code goes the same way.
  gcs.execute("FOO");
  gcs.set_error(3);
  EXPECT_EQ(error_of(gcs), 3);
  // The refused commands changed nothing.
  EXPECT_EQ(gcs.execute("VEL? 1"), "1=1.000000\n");
  EXPECT_FALSE(gcs.axis(0).servo);
}

TEST(GcsInterpreter, MoveReachesItsTargetInModelTime) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_ready = true;  // servo on, referenced
  GcsInterpreter gcs(o);
  gcs.execute("MOV 1 13");  // beyond TMX = 12.5
  EXPECT_EQ(error_of(gcs), kGcsPosOutOfLimits);
  EXPECT_EQ(gcs.execute("MOV 1 2"), "");
  EXPECT_EQ(error_of(gcs), kGcsNoError);
  EXPECT_EQ(gcs.execute("MOV? 1"), "1=2.000000\n");
  EXPECT_EQ(gcs.execute("ONT? 1"), "1=0\n");  // the profile has not run yet
  // 2 mm at VEL 1 mm/s with 200 mm/s² ramps: 2.005 s; at 3 s the profile has long ended.
  gcs.advance_to(3.0);
  EXPECT_EQ(gcs.execute("ONT? 1"), "1=1\n");
  const GcsAxisSnapshot x = gcs.axis(0);
  EXPECT_NEAR(x.time_s, 3.0, 1e-3);  // the model steps in 409.6 µs servo cycles
  EXPECT_FALSE(x.moving);
  EXPECT_NEAR(x.position_mm, 2.0, o.on_target_window_mm);
  EXPECT_EQ(x.target_mm, 2.0);
  gcs.execute("HLT 1");  // a stop always sets error 10, as PI controllers do
  EXPECT_EQ(error_of(gcs), kGcsStop);
}

TEST(GcsInterpreter, ReferencingSetsThePositionCounter) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_position_mm = {2.0, 0.0, 0.0};  // true carriage positions
  GcsInterpreter gcs(o);
  EXPECT_NEAR(gcs.axis(0).position_mm, 0.0, o.on_target_window_mm);  // the counter starts at 0
  gcs.execute("SVO 1 1");
  gcs.execute("FRF 1");
  EXPECT_EQ(error_of(gcs), kGcsNoError);
  EXPECT_TRUE(gcs.axis(0).referencing);
  gcs.execute("MOV 1 1");  // not while referencing
  EXPECT_EQ(error_of(gcs), kGcsMoveWithoutRefOrNoServo);
  // 2 mm to the switch at reference_velocity_mm_s = 5: 0.4 s and the ramps; 1.5 s is ample.
  gcs.advance_to(1.5);
  EXPECT_EQ(gcs.execute("FRF? 1"), "1=1\n");
  const GcsAxisSnapshot x = gcs.axis(0);
  EXPECT_FALSE(x.referencing);
  EXPECT_TRUE(x.referenced);
  EXPECT_NEAR(x.position_mm, 0.0, o.on_target_window_mm);  // at the switch, true frame
}

// VEL accepts any speed > 0 to its printed 1e-6 mm/s, below what the emulated card's trajectory
// generator represents (1/65536 count per 409.6 µs cycle: on the reference stage
// 1/(65536 · counts_per_mm · 409.6e-6 s) ≈ 2.5e-6 mm/s). Such a move runs at the card's
// smallest speed; it once threw out of the emulator's server thread and ended the process.
TEST(GcsInterpreter, ASpeedBelowTheCardsResolutionMovesAtItsSmallestSpeed) {
  GcsInterpreter gcs(reference_options());
  gcs.execute("SVO 1 1");
  gcs.execute("FRF 1");
  gcs.advance_to(3.0);
  ASSERT_EQ(gcs.execute("FRF? 1"), "1=1\n");
  gcs.execute("VEL 1 0.000001");
  EXPECT_EQ(error_of(gcs), kGcsNoError);
  const double before = gcs.axis(0).position_mm;
  EXPECT_NO_THROW(gcs.execute("MOV 1 1"));
  EXPECT_EQ(error_of(gcs), kGcsNoError);
  EXPECT_TRUE(gcs.axis(0).moving);
  gcs.advance_to(13.0);  // 10 s at ≤ 2.6e-6 mm/s: under 30 nm, and it moved
  EXPECT_LT(gcs.axis(0).position_mm - before, 1e-4);
}

}  // namespace
}  // namespace ipamacs::hw

namespace ipamacs::hw {
namespace {

// The rig's command path on the emulated controller: MOV and HLT act at the first servo cycle
// at or after issue + latency, queries at once; STP acts at once and drops what is pending.
TEST(GcsInterpreter, TheCommandPathDelaysMovesAndStopsButNotQueriesOrSTP) {
  GcsEmulatorOptions o = reference_options();
  o.power_on_ready = true;
  o.command_path.latency_s = 0.016;
  GcsInterpreter gcs(o);
  const double cycle = o.stages[0].units.cycle_s;
  gcs.advance_to(0.1);
  const double issued = gcs.axis(0).time_s;
  gcs.execute("VEL 1 5");
  gcs.execute("MOV 1 1");
  EXPECT_EQ(gcs.execute("MOV? 1"), "1=1.000000\n");  // the target is the controller's at once
  EXPECT_EQ(gcs.execute("ONT? 1"), "1=0\n");         // pending counts as moving
  EXPECT_TRUE(gcs.axis(0).moving);
  // Until the latency has passed the profile stands.
  gcs.advance_to(issued + 0.016 - 2 * cycle);
  EXPECT_EQ(gcs.axis(0).commanded_mm, 0.0);
  EXPECT_EQ(gcs.axis(0).move_started_s, 0.0);
  gcs.advance_to(issued + 0.05);
  const double acts = std::ceil((issued + 0.016) / cycle - 1e-9) * cycle;  // a cycle start
  EXPECT_NEAR(gcs.axis(0).move_started_s - gcs.axis(0).time_s, acts - (issued + 0.05), 1.5 * cycle);
  EXPECT_GT(gcs.axis(0).commanded_mm, 0.0);
  // HLT is as late: the profile still runs for the latency after it.
  gcs.advance_to(0.2);
  gcs.execute("HLT 1");
  const double v_at_halt = gcs.axis(0).profile_velocity_mm_s;
  EXPECT_GT(v_at_halt, 4.9);
  gcs.advance_to(0.2 + 0.016 - 2 * cycle);
  EXPECT_NEAR(gcs.axis(0).profile_velocity_mm_s, v_at_halt, 1e-9);
  gcs.advance_to(0.3);
  EXPECT_FALSE(gcs.axis(0).moving);
  // STP at once, and a MOV pending behind it never acts.
  gcs.execute("MOV 1 -1");
  gcs.execute("STP");
  gcs.advance_to(0.5);
  EXPECT_FALSE(gcs.axis(0).moving);
  // Where the HLT left it, by hand: the MOV acts at 0.116 s (5 mm/s after 25 ms at 200 mm/s²,
  // 62.5 µm), cruises to the HLT's 0.216 s (0.4375 mm), brakes over 5²/400 = 62.5 µm: 0.5 mm
  // (an HLT acting at once would leave it at 0.42 mm), to within a servo cycle at 5 mm/s.
  EXPECT_NEAR(gcs.axis(0).commanded_mm, 0.5, 2 * 5.0 * cycle);
}

}  // namespace
}  // namespace ipamacs::hw
