#include "model/rig_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "model/rig_table.h"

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
  EXPECT_EQ(error_of("[motor]\nresistance_ohm = -4\n"),
            "rig.toml:2:18: [motor] resistance_ohm = -4: expected a resistance > 0 Ω (the drive "
            "model divides by it)");
  EXPECT_EQ(error_of("[dead_zone]\nupper_v = -0.2\n"),
            "rig.toml:2:11: [dead_zone] upper_v = -0.2: expected a dead-zone edge >= 0 V (U- <= 0 "
            "<= U+)");
  EXPECT_THROW(load_stage_params("/nonexistent/rig.toml", Axis::kX), RigFileError);
}

TEST(RigFile, OtherTablesBelongToOtherParts) {
  EXPECT_NO_THROW(parse_stage_params("[sensor]\nanything = 1\n", "r.toml", Axis::kX));
  EXPECT_NO_THROW(parse_stage_params("[daq]\nanything = 1\n", "r.toml", Axis::kX));
  // ... but a table no part knows is an error for the stage reader too.
  EXPECT_EQ(
      error_of("[stagee]\ntravel_mm = 1\n").rfind("rig.toml:1:2: unknown table '[stagee]'", 0), 0u);
}

// ---- every kind of bad table and value, with its location ----------------------------------

struct BadRig {
  const char* name;
  const char* text;
  const char* where;     // the exact start of the message: "file:line:column: "
  const char* fragment;  // what was found and expected
};

std::string rig_error(const std::string& text) {
  try {
    parse_rig_params(text, "rig.toml");
  } catch (const RigFileError& e) {
    return e.what();
  }
  return "no error";
}

class RigFileRejects : public ::testing::TestWithParam<BadRig> {};

TEST_P(RigFileRejects, AtItsLocationWithWhatWasExpected) {
  const BadRig& c = GetParam();
  const std::string e = rig_error(c.text);
  EXPECT_EQ(e.substr(0, std::string(c.where).size()), c.where) << e;
  EXPECT_NE(e.find(c.fragment), std::string::npos) << e;
}

// Columns: a value's column is the one after "key = "; a table's is its name inside "[".
const BadRig kBadRigs[] = {
    // Tables no part of the rig knows (misspelt), at any depth.
    {"TopLevelTable", "[stagee]\ntravel_mm = 1\n",
     "rig.toml:1:2: ", "unknown table '[stagee]' (known: [rig], [stage], [motor]"},
    {"AxisForAxes", "[axis.x.stage]\ntravel_mm = 1\n",
     "rig.toml:1:2: ", "unknown table '[axis.x.stage]' (known: "},
    {"UnknownAxis", "[axes.w]\ncarried_mass_kg = 1\n",
     "rig.toml:1:7: ", "unknown table '[axes.w]' (expected one of: [axes.x], [axes.y], [axes.z])"},
    {"UnknownAxisSubTable", "[axes.x.stagee]\ntravel_mm = 1\n", "rig.toml:1:9: ",
     "unknown table '[axes.x.stagee]' (expected one of: [axes.x.gcs], [axes.x.analog], "
     "[axes.x.stage]"},
    {"TableInsideKeyTable", "[motor.extra]\na = 1\n", "rig.toml:1:8: ",
     "unknown table '[motor.extra]' ([motor] has no tables; its keys: resistance_ohm"},
    {"SensorChannel", "[sensor.y]\na2 = 1\n",
     "rig.toml:1:9: ", "unknown table '[sensor.y]' (expected one of: [sensor.x], [sensor.z])"},
    {"SensorNoise", "[sensor.x.nois]\nsigma_mn = 1\n", "rig.toml:1:11: ",
     "unknown table '[sensor.x.nois]' (expected one of: [sensor.x.noise], [sensor.x.drift])"},
    {"KeyOutsideTables", "travel_mm = 1\n",
     "rig.toml:1:1: ", "unknown key 'travel_mm' outside any table"},
    {"KeyInAxes", "[axes]\nspeed = 1\n", "rig.toml:2:1: ", "unknown key 'speed' in [axes]"},
    {"KeyInRig", "[rig]\nseeed = 1\n", "rig.toml:2:1: ", "unknown key 'seeed' in [rig]"},
    {"TableArray", "[[stage]]\ntravel_mm = 1\n", "rig.toml:1:1: ", "[stage] must be a table"},
    // Values outside their physical range (unit and reason in the message).
    {"NegativeMass", "[screw]\nmass_kg = -0.1\n",
     "rig.toml:2:11: ", "[screw] mass_kg = -0.1: expected a mass >= 0 kg"},
    {"NegativeCarriedMass", "[axes.y]\ncarried_mass_kg = -1\n",
     "rig.toml:2:19: ", "[axes.y] carried_mass_kg = -1: expected a mass >= 0 kg"},
    {"ZeroTravel", "[stage]\ntravel_mm = 0\n",
     "rig.toml:2:13: ", "[stage] travel_mm = 0: expected a travel > 0 mm"},
    {"NanTravel", "[stage]\ntravel_mm = nan\n",
     "rig.toml:2:13: ", "[stage] travel_mm = nan: expected a travel > 0 mm"},
    {"InfInductance", "[motor]\ninductance_h = inf\n",
     "rig.toml:2:16: ", "[motor] inductance_h = inf: expected an inductance > 0 H"},
    {"NegativeResistance", "[axes.z.motor]\nresistance_ohm = -4\n",
     "rig.toml:2:18: ", "[axes.z.motor] resistance_ohm = -4: expected a resistance > 0 Ω"},
    {"ZeroPitch", "[screw]\npitch_rev_per_mm = 0\n",
     "rig.toml:2:20: ", "[screw] pitch_rev_per_mm = 0: expected a pitch > 0 rev/mm"},
    {"NegativeFriction", "[friction]\ncoulomb_nm = -1e-3\n",
     "rig.toml:2:14: ", "[friction] coulomb_nm = -0.001: expected a friction torque >= 0 N·m"},
    {"StaticBelowCoulomb", "[friction]\nstatic_nm = 1e-4\n", "rig.toml:2:13: ",
     "[friction] static_nm = 0.0001: expected a static friction >= the Coulomb friction 0.0008 "
     "N·m of axis x"},
    {"DeadZoneLower", "[dead_zone]\nlower_v = 0.2\n",
     "rig.toml:2:11: ", "expected a dead-zone edge <= 0 V (U- <= 0 <= U+)"},
    {"NegativeLostMotion", "[backlash]\nlost_motion_mm = -0.001\n",
     "rig.toml:2:18: ", "expected a lost motion >= 0 mm (0: off)"},
    {"ServoCycleTooShort", "[stage]\nservo_cycle_s = 5e-5\n", "rig.toml:2:17: ",
     "[stage] servo_cycle_s = 5e-05: expected a servo cycle >= 0.0001024 s (the PMD processor "
     "needs 102.4 µs per enabled axis"},
    {"ServoCycleOneSecond", "[stage]\nservo_cycle_s = 1.0\n", "rig.toml:2:17: ",
     "[stage] servo_cycle_s = 1: expected a servo cycle <= 0.00101029 s on axis x (the sampled "
     "servo loop needs >= 10 cycles per mechanical time constant R·Jt/(Km·Ke + R·µ) = 0.0101029 s"},
    {"ServoCycleTenMs", "[stage]\nservo_cycle_s = 0.01\n", "rig.toml:2:17: ",
     "[stage] servo_cycle_s = 0.01: expected a servo cycle <= 0.00101029 s on axis x"},
    {"ServoCyclesDiffer", "[axes.y.stage]\nservo_cycle_s = 0.0005\n", "rig.toml:2:17: ",
     "[axes.y.stage] servo_cycle_s = 0.0005: expected the servo cycle of axis x, 0.0004096 s "
     "(all axes of one motion card share its servo cycle)"},
    {"VelocityAboveNoLoadSpeed", "[stage]\nmax_velocity_mm_s = 1e9\n", "rig.toml:2:21: ",
     "expected a velocity limit <= 46.5819 mm/s on axis x (the motor's no-load speed "
     "supply_v/Ke = 585.366 rad/s at 2 rev/mm)"},
    {"VelocityRegister", "[stage]\ncounts_per_rev = 4000000\n", "rig.toml:2:18: ",
     "[stage] counts_per_rev = 4000000: expected a velocity limit <= 10 mm/s on axis x (the PMD "
     "velocity register, 16.16 counts/cycle in 32 bits, holds no more at 8000000 counts/mm"},
    {"AccelerationAboveStall", "[stage]\nacceleration_mm_s2 = 1e5\n", "rig.toml:2:22: ",
     "expected an acceleration <= 4599.82 mm/s² on axis x (the motor's stall torque "
     "Km·supply_v/R = 0.246 N·m"},
    {"AccelerationRegister",
     "[stage]\ncounts_per_rev = 40000000\nmax_velocity_mm_s = 0.5\nacceleration_mm_s2 = 3000\n",
     "rig.toml:4:22: ",
     "[stage] acceleration_mm_s2 = 3000: expected an acceleration <= 2441.41 mm/s² on axis x (the "
     "PMD acceleration register, 16.16 counts/cycle² in 32 bits, holds no more at 80000000 "
     "counts/mm"},
    {"AccelerationRoundsToZero", "[stage]\nacceleration_mm_s2 = 1e-3\n", "rig.toml:2:22: ",
     "expected an acceleration >= 0.00568434 mm/s² on axis x (smaller rounds to 0"},
    {"TravelRegister", "[stage]\ntravel_mm = 2e6\n",
     "rig.toml:2:13: ", "expected a travel <= 536871 mm on axis x (the PMD position register"},
    {"FractionalCounts", "[stage]\ncounts_per_rev = 4000.5\n",
     "rig.toml:2:18: ", "expected a whole number of encoder counts in [1, 2147483647] counts/rev"},
    {"WeightTooHeavy", "[axes.z]\ncarried_mass_kg = 500\n", "rig.toml:2:19: ",
     "expected a carried mass <= 315.12 kg on vertical axis z (the motor's stall torque"},
    {"ServoGainNegative", "[servo]\nkp = -1\n",
     "rig.toml:2:6: ", "[servo] kp = -1: expected a gain in [0, 2147483647]"},
    {"ServoKout", "[servo]\nkout = 70000\n",
     "rig.toml:2:8: ", "expected an output scale in [0, 65536] (65536 = 1)"},
    {"ServoOutputLimit", "[servo]\noutput_limit = 40000\n",
     "rig.toml:2:16: ", "expected a motor-command limit in [0, 32767] (32767 = 100 % duty)"},
    {"Tolerance", "[integrator]\nrelative_tolerance = 0\n",
     "rig.toml:2:22: ", "expected a relative tolerance in (0, 1)"},
    {"NegativeSeed", "[rig]\nseed = -1\n", "rig.toml:2:8: ", "[rig] seed = -1: expected a seed"},
    {"SampleRate", "[sensor]\nsample_rate_hz = 1e6\n", "rig.toml:2:18: ",
     "expected a sample rate in (0, 200000] Hz (the PCI-6035E samples at most 200 kS/s)"},
    {"AdcBits", "[sensor]\nadc_bits = 40\n",
     "rig.toml:2:12: ", "expected a resolution in bits in [1, 32]"},
    {"Crosstalk", "[sensor.x]\ncrosstalk = 1.5\n",
     "rig.toml:2:13: ", "[sensor.x] crosstalk = 1.5: expected a crosstalk fraction in (-1, 1)"},
    {"Calibration", "[sensor.z]\nl_ofs_mm = -1\n",
     "rig.toml:1:1: ", "[sensor.z]: force calibration gives a non-positive lever arm"},
    {"NoiseReduction", "[sensor.z.noise]\nmean10_reduction = 5\n",
     "rig.toml:2:20: ", "expected a σ reduction in (1, 3.16228] (sqrt(10) is white noise)"},
    {"NegativeDriftTime", "[sensor.x.drift]\ntime_constant_s = -1\n",
     "rig.toml:2:19: ", "expected a time constant > 0 s"},
    {"BeamResonance", "[sensor.x]\nresonance_hz = 0\n",
     "rig.toml:2:16: ", "expected a resonance > 0 Hz"},
    {"CameraLag", "[camera]\nmotion_lag_s = -1\n",
     "rig.toml:2:16: ", "expected a lag in [0, 1] s (0: none)"},
    {"WedgeAngle", "[environment]\nkind = \"plane\"\nwedge_angle_deg = 60\n",
     "rig.toml:3:19: ", "expected a wedge angle in (-45, 45) deg"},
    // The contact layer and stick–slip keys (docs/model.md#contact-layer, #stick-slip).
    {"StaticBelowKinetic",
     "[environment]\nkind = \"wedge\"\nfriction_coefficient = 0.2\nstatic_friction_coefficient = "
     "0.15\n",
     "rig.toml:4:31: ",
     "[environment] static_friction_coefficient = 0.15: expected >= friction_coefficient 0.2 (a "
     "sticking tip holds at least the sliding friction; 0: equal to it)"},
    {"NegativeStaticFriction", "[environment]\nstatic_friction_coefficient = -0.1\n",
     "rig.toml:2:31: ", "expected a friction coefficient >= 0"},
    {"LayerStiffness", "[contact_layer]\nenabled = true\nstiffness_mn_per_mm = 0\n",
     "rig.toml:3:23: ", "[contact_layer] stiffness_mn_per_mm = 0: expected a stiffness > 0 mN/mm"},
    {"LayerDamping", "[contact_layer]\ndamping_mn_s_per_mm = -0.1\n", "rig.toml:2:23: ",
     "[contact_layer] damping_mn_s_per_mm = -0.1: expected a damping >= 0 mN·s/mm"},
    {"LayerEnabled", "[contact_layer]\nenabled = 1\n",
     "rig.toml:2:11: ", "[contact_layer] enabled: expected true or false"},
    {"LayerUnknownKey", "[contact_layer]\nstiffness = 3\n",
     "rig.toml:2:1: ", "unknown key 'stiffness' in [contact_layer]"},
    {"NegativeStiffness", "[environment]\ncontact_stiffness_mn_per_mm = -1\n",
     "rig.toml:2:31: ", "expected a stiffness > 0 mN/mm"},
};

INSTANTIATE_TEST_SUITE_P(Kinds, RigFileRejects, ::testing::ValuesIn(kBadRigs),
                         [](const auto& info) { return std::string(info.param.name); });

// The issue-16 contact keys reach the model: [contact_layer] and µ_s, and what reference.toml
// leaves them at (off; µ_s = µ, so the friction is the plain regularised Coulomb law).
TEST(RigFile, ContactLayerAndStaticFrictionReachTheEnvironment) {
  const RigParams r = parse_rig_params(R"(
[environment]
kind = "wedge"
friction_coefficient = 0.1
static_friction_coefficient = 0.15
[contact_layer]
enabled = true
stiffness_mn_per_mm = 3.3
damping_mn_s_per_mm = 0.05
)",
                                       "rig.toml");
  EXPECT_EQ(r.environment.kind, EnvironmentKind::kPlane);
  EXPECT_EQ(r.environment.static_friction_coefficient, 0.15);
  EXPECT_EQ(r.environment.friction_coefficient, 0.1);
  EXPECT_TRUE(r.environment.layer.enabled);
  EXPECT_EQ(r.environment.layer.stiffness_mn_per_mm, 3.3);
  EXPECT_EQ(r.environment.layer.damping_mn_s_per_mm, 0.05);
  // µ_s = µ is allowed (no stiction), and so is raising µ alone (µ_s 0: equal to µ).
  EXPECT_NO_THROW(parse_rig_params(
      "[environment]\nfriction_coefficient = 0.3\nstatic_friction_coefficient = 0.3\n", "r.toml"));
  const RigParams raised =
      parse_rig_params("[environment]\nfriction_coefficient = 0.3\n", "r.toml");
  EXPECT_EQ(raised.environment.static_friction(), 0.3);

  const RigParams ref = load_rig_params(kReference);
  EXPECT_FALSE(ref.environment.layer.enabled);
  EXPECT_EQ(ref.environment.static_friction(), ref.environment.friction_coefficient);
  const RigParams wedge = load_rig_params(std::string(IPAMACS_SOURCE_DIR) + "/data/rig/wedge.toml");
  EXPECT_FALSE(wedge.environment.layer.enabled);
  EXPECT_EQ(wedge.environment.static_friction(), wedge.environment.friction_coefficient);
}

TEST(RigFile, ReferenceRigFilesAllLoad) {
  for (const char* name : {"reference", "wedge", "weight", "probe", "pad", "loopback", "daq_double",
                           "gcs_emulator", "published_hardware"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(
        load_rig_params(std::string(IPAMACS_SOURCE_DIR) + "/data/rig/" + name + ".toml"));
  }
}

// A directory of rig files for one test: write(name, text) → its path.
struct RigDir {
  std::string dir;
  explicit RigDir(const std::string& name) : dir(::testing::TempDir() + name) {
    std::filesystem::create_directories(dir);
  }
  std::string operator()(const std::string& name, const std::string& text) const {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  }
};

// The RigFileError message of loading `path` ("no error" if it loads).
std::string load_error(const std::string& path) {
  try {
    load_rig_params(path);
  } catch (const RigFileError& e) {
    return e.what();
  }
  return "no error";
}

// A bad table or value in a [rig] base file is reported in the base file, at its line.
TEST(RigFile, ErrorsInABaseFileNameTheBaseFile) {
  const RigDir write("rig_file_test_base");
  const std::string& dir = write.dir;
  const std::string top =
      write("top.toml", "[rig]\nbase = \"base.toml\"\n[motor]\nresistance_ohm = 5\n");
  write("base.toml", "# base\n[stagee]\ntravel_mm = 1\n");
  const auto error = load_error;
  EXPECT_EQ(error(top).rfind(dir + "/base.toml:2:2: unknown table '[stagee]' (known", 0), 0u)
      << error(top);
  write("base.toml", "[stage]\ntravel_mm = -3\n");
  EXPECT_EQ(error(top), dir + "/base.toml:2:13: [stage] travel_mm = -3: expected a travel > 0 mm");
  write("base.toml", "[motor]\nresistanse_ohm = 3\n");
  EXPECT_EQ(error(top).rfind(dir + "/base.toml:2:1: unknown key 'resistanse_ohm' in [motor]", 0),
            0u)
      << error(top);
  // The top file's value overrides the base's and is located in the top file.
  write("base.toml", "[motor]\nresistance_ohm = 3\n");
  EXPECT_DOUBLE_EQ(load_rig_params(top).stages[0].drive.resistance_ohm, 5.0);
}

// A setup's tables replace the rig's where an overlay selects it, over the whole chain, and
// are invisible otherwise; a bad value inside a setup is reported in the file that holds it.
TEST(RigFile, SetupsOverrideTheRigWhereSelected) {
  const RigDir write("rig_file_test_setups");
  const std::string& dir = write.dir;
  const std::string twin =
      write("twin.toml", "[rig]\nbase = \"" + kReference +
                             "\"\n[motor]\nresistance_ohm = 5\n"
                             "[setups.wedge.sensor.z]\nl_ofs_mm = 10.0\n"
                             "[setups.wedge.environment]\nsurface_z0_mm = -2.0\n"
                             "[setups.probe.motor]\nresistance_ohm = 7\n");
  const RigParams plain = load_rig_params(twin);
  EXPECT_DOUBLE_EQ(plain.sensor.z.calibration.l_ofs_mm, 27.0);
  EXPECT_DOUBLE_EQ(plain.stages[0].drive.resistance_ohm, 5.0);
  // The overlay's own environment says 7 mm; the setup, merged last, says 2 mm.
  const std::string wedge = write("wedge.toml",
                                  "[rig]\nbase = \"twin.toml\"\nsetup = \"wedge\"\n"
                                  "[environment]\nkind = \"wedge\"\nsurface_z0_mm = -7.0\n");
  const RigParams w = load_rig_params(wedge);
  EXPECT_DOUBLE_EQ(w.sensor.z.calibration.l_ofs_mm, 10.0);
  EXPECT_DOUBLE_EQ(w.environment.surface_z0_mm, -2.0);
  EXPECT_DOUBLE_EQ(w.stages[0].drive.resistance_ohm, 5.0);  // the probe setup is not selected
  EXPECT_EQ(rig_setup_names(wedge), (std::vector<std::string>{"probe", "wedge"}));
  EXPECT_TRUE(rig_setup_names(kReference).empty());

  const auto error = load_error;
  const std::string bad = write("bad.toml", "[rig]\nbase = \"twin.toml\"\nsetup = \"needle\"\n");
  EXPECT_EQ(error(bad), dir +
                            "/bad.toml:3:9: [rig] setup = \"needle\": no [setups.needle] in "
                            "the rig file (its setups: probe, wedge)");
  write("twin.toml", "[setups.wedge.sensor.z]\nl_ofs_mm = -1\n[setups.probe]\nx = 1\n");
  const std::string probe = write("probe.toml", "[rig]\nbase = \"twin.toml\"\nsetup = \"probe\"\n");
  EXPECT_EQ(error(probe).rfind(dir + "/twin.toml:4:1: unknown key 'x' outside any table", 0), 0u)
      << error(probe);
  write("twin.toml", "[setups]\nwedge = 3\n");
  EXPECT_EQ(error(wedge), dir +
                              "/twin.toml:2:9: setups.wedge: expected a table of rig tables, "
                              "[setups.wedge.<table>]");
}

// The [fit] table: a fit's uncertainty in the fitted rig file, checked where it stands and
// ignored by the model.
TEST(RigFile, FitTableIsCheckedAndIgnoredByTheModel) {
  const RigDir write("rig_file_test_fit");
  const std::string head = "[rig]\nbase = \"" + kReference + "\"\n[fit]\n";
  const std::string good =
      write("good.toml", head +
                             "keys = [\"command_path.latency_s\", \"motor.resistance_ohm\"]\n"
                             "values = [0.003, 4.1]\nstd_errors = [1e-4, 0.2]\n"
                             "correlation = [[1, -0.3], [-0.3, 1]]\n");
  EXPECT_NO_THROW(load_rig_params(good));
  const auto u = rig_fit_uncertainty(load_rig_toml(good), good);
  ASSERT_TRUE(u);
  EXPECT_EQ(u->keys, (std::vector<std::string>{"command_path.latency_s", "motor.resistance_ohm"}));
  EXPECT_EQ(u->values, (std::vector<double>{0.003, 4.1}));
  EXPECT_EQ(u->std_errors, (std::vector<double>{1e-4, 0.2}));
  EXPECT_EQ(u->correlation, (std::vector<double>{1, -0.3, -0.3, 1}));
  EXPECT_FALSE(rig_fit_uncertainty(load_rig_toml(kReference), kReference));
  const std::string two = "keys = [\"a.b\", \"c.d\"]\nvalues = [1, 2]\n";
  EXPECT_NE(load_error(write("n.toml", head + two + "std_errors = [1]\ncorrelation = []\n"))
                .find("n.toml:6:14: [fit] std_errors: expected 2 numbers, one per key"),
            std::string::npos)
      << load_error(write.dir + "/n.toml");
  EXPECT_NE(load_error(write("s.toml",
                             head + two + "std_errors = [1, -1]\ncorrelation = [[1, 0], [0, 1]]\n"))
                .find("[fit] std_errors: expected a finite number ≥ 0"),
            std::string::npos);
  EXPECT_NE(
      load_error(
          write("c.toml", head + two + "std_errors = [1, 1]\ncorrelation = [[1, 0.5], [0.4, 1]]\n"))
          .find("expected a symmetric matrix with 1 on the diagonal"),
      std::string::npos);
}

TEST(RigFile, AxisNames) {
  EXPECT_EQ(parse_axis("z"), Axis::kZ);
  EXPECT_EQ(parse_axis("X"), Axis::kX);
  EXPECT_THROW(parse_axis("w"), std::invalid_argument);
  EXPECT_EQ(axis_name(Axis::kY), 'y');
}

}  // namespace
}  // namespace ipamacs::model
