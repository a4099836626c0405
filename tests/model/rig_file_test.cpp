#include "model/rig_file.h"

#include <gtest/gtest.h>

#include <string>

namespace ipamacs::model {
namespace {

const std::string kReference = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/reference.toml";

TEST(RigFile, ReferenceFileHoldsSpecValues) {
  const StageParams z = load_stage_params(kReference, Axis::kZ);
  EXPECT_DOUBLE_EQ(z.units.cycle_s, 409.6e-6);
  EXPECT_DOUBLE_EQ(z.supply_v, 24.0);
  EXPECT_DOUBLE_EQ(z.counts_per_mm(), 8000.0);
  EXPECT_DOUBLE_EQ(z.travel_mm, 25.0);
  EXPECT_DOUBLE_EQ(z.max_velocity_mm_s, 15.0);
  EXPECT_DOUBLE_EQ(z.drive.resistance_ohm, 4.0);
  EXPECT_DOUBLE_EQ(z.drive.inductance_h, 0.4e-3);
  EXPECT_DOUBLE_EQ(z.drive.back_emf_v_s_per_rad, 0.041);
  EXPECT_DOUBLE_EQ(z.drive.rotor_inertia_kg_m2, 4.2e-6);
  EXPECT_DOUBLE_EQ(z.drive.pitch_rev_per_mm, 2.0);
  EXPECT_DOUBLE_EQ(z.drive.lost_motion_mm, 0.001);
  EXPECT_TRUE(z.drive.vertical);
  EXPECT_FALSE(load_stage_params(kReference, Axis::kX).drive.vertical);
  // The file and the built-in defaults agree (the file documents the defaults).
  const StageParams d = default_stage_params(true);
  EXPECT_EQ(z.servo.kp, d.servo.kp);
  EXPECT_EQ(z.servo.ki, d.servo.ki);
  EXPECT_EQ(z.servo.kd, d.servo.kd);
  EXPECT_EQ(z.servo.kvff, d.servo.kvff);
  EXPECT_EQ(z.servo.kaff, d.servo.kaff);
  EXPECT_EQ(z.servo.integration_limit, d.servo.integration_limit);
  EXPECT_DOUBLE_EQ(z.drive.carried_mass_kg, d.drive.carried_mass_kg);
}

TEST(RigFile, AxisTablesOverrideCommonTables) {
  const std::string text = R"(
[motor]
resistance_ohm = 5.0
[servo]
kp = 10
[axes.y]
carried_mass_kg = 0.25
[axes.y.servo]
kp = 20
)";
  const StageParams y = parse_stage_params(text, "t.toml", Axis::kY);
  const StageParams x = parse_stage_params(text, "t.toml", Axis::kX);
  EXPECT_EQ(y.servo.kp, 20);
  EXPECT_EQ(x.servo.kp, 10);
  EXPECT_DOUBLE_EQ(y.drive.resistance_ohm, 5.0);
  EXPECT_DOUBLE_EQ(y.drive.carried_mass_kg, 0.25);
}

std::string error_of(const std::string& text) {
  try {
    parse_stage_params(text, "rig.toml", Axis::kZ);
  } catch (const RigFileError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RigFile, ErrorsNameFileLineColumnAndWhatWasExpected) {
  EXPECT_EQ(error_of("[motor]\nresistanse_ohm = 4\n").substr(0, 47),
            "rig.toml:2:1: unknown key 'resistanse_ohm' in [");
  EXPECT_NE(error_of("[motor]\nresistanse_ohm = 4\n").find("expected one of: resistance_ohm"),
            std::string::npos);
  EXPECT_EQ(error_of("[servo]\nkp = 1.5\n"), "rig.toml:2:6: [servo] kp: expected an integer");
  EXPECT_EQ(error_of("[motor]\ninductance_h = \"big\"\n"),
            "rig.toml:2:16: [motor] inductance_h: expected a number");
  EXPECT_EQ(error_of("[axes.z]\nvertical = 1\n"),
            "rig.toml:2:12: [axes.z] vertical: expected true or false");
  EXPECT_EQ(error_of("[motor\n").substr(0, 13), "rig.toml:1:7:");
  EXPECT_NE(error_of("[motor]\nresistance_ohm = -4\n").find("resistance_ohm must be"),
            std::string::npos);
  EXPECT_EQ(error_of("[dead_zone]\nupper_v = -0.2\n").substr(0, 19), "rig.toml: axis z: d");
  EXPECT_THROW(load_stage_params("/nonexistent/rig.toml", Axis::kX), RigFileError);
}

TEST(RigFile, OtherTablesBelongToOtherParts) {
  EXPECT_NO_THROW(parse_stage_params("[sensor]\nanything = 1\n", "r.toml", Axis::kX));
}

TEST(RigFile, AxisNames) {
  EXPECT_EQ(parse_axis("z"), Axis::kZ);
  EXPECT_EQ(parse_axis("X"), Axis::kX);
  EXPECT_THROW(parse_axis("w"), std::invalid_argument);
  EXPECT_EQ(axis_name(Axis::kY), 'y');
}

}  // namespace
}  // namespace ipamacs::model
