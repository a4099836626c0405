// Force-sensor calibration (docs/protocols.md#sensor-calibration): hand-computed fits on hand-made
// tables, clear errors on bad logs, and recovery of the simulated sensor's truth
// (docs/model.md#reference-values, the values of data/rig/reference.toml) from logs of the real
// control program on the simulated rig. Its building blocks have their own tests:
// polynomial_fit_test.cpp and calibration_segmentation_test.cpp.
#include "identification/sensor_calibration.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/sim/sim_rig.h"
#include "model/force_calibration.h"
#include "model/rig_file.h"

namespace ipamacs::identification {
namespace {

const std::string kSource = IPAMACS_SOURCE_DIR;
const std::string kData = kSource + "/data";

// ---- hand-made logs -------------------------------------------------------------------

const std::vector<std::string> kNames = {"time_s",     "camera",      "x_mm",
                                         "y_mm",       "z_mm",        "force_x_mn",
                                         "force_z_mn", "voltage_x_v", "voltage_z_v"};

// Rows every 0.1 s; a hold is 11 rows (1.0 s), a move one row in between.
class HandLog {
 public:
  explicit HandLog(std::string source) {
    t_.source = std::move(source);
    t_.names = kNames;
    t_.columns.resize(9);
  }
  // Holds at Z with the voltage u; Y goes linearly from y0 to y1 over the hold.
  HandLog& hold(double y0, double y1, double z, double u) {
    for (int k = 0; k <= 10; ++k) row(y0 + (y1 - y0) * k / 10.0, z, u);
    return *this;
  }
  HandLog& hold(double y, double z, double u) { return hold(y, y, z, u); }
  HandLog& move(double y, double z, double u) {
    row(y, z, u);
    return *this;
  }
  LogTable table() const { return t_; }
  LogTable& edit() { return t_; }

 private:
  void row(double y, double z, double u) {
    const double v[9] = {0.1 * static_cast<double>(n_++), 0, 0, y, z, 0, 0, -u, u};
    for (int c = 0; c < 9; ++c) t_.columns[c].push_back(v[c]);
  }
  LogTable t_;
  int n_ = 0;
};

// U/F at (weight, y) of the hand example: 100 mg: 0.30 V/mN at y = 10, 0.26 at y = 8;
// 200 mg: 0.32 and 0.26. Unloaded readings drift 0.010 → 0.020 → 0.030 V, and each loaded
// hold lies midway in time between two unloaded ones, so its tare is 0.015 / 0.025 V.
LogTable hand_weight_log(double mass_mg, double uf_y10, double uf_y8) {
  const double f = mass_mg * 9.81e-3;
  HandLog log(std::to_string(static_cast<int>(mass_mg)) + "mg.tsv");
  log.hold(0, 0, 0.010)
      .move(0, 0.5, 0.1)
      .hold(0, 1, uf_y10 * f + 0.015)
      .move(0, 0.5, 0.1)
      .hold(0, -2, 0, 0.020)
      .move(-2, 0.5, 0.1)
      .hold(-2, 1, uf_y8 * f + 0.025)
      .move(-2, 0.5, 0.1)
      .hold(-2, 0, 0.030);
  return log.table();
}

// Voltage per deflection at Y = 0, −2, −4 (y = 10, 8, 6 with l_ofs = 10): step quotients
// (0.98, 1.02), (1.2, 1.2), (1.5, 1.7) over d = 0, −0.1, −0.3 mm, so k = 1.0, 1.2, 1.6 and
// the quadratic through them is k_U = 0.025·y² − 0.55·y + 4.0 (by hand: second difference
// 0.2 = 2·a₂·2², then k(10) − k(8) = 36·a₂ + 2·a₁ = −0.2).
LogTable hand_spring_log() {
  HandLog log("spring.tsv");
  const double q[3][2] = {{0.98, 1.02}, {1.2, 1.2}, {1.5, 1.7}};
  for (int i = 0; i < 3; ++i) {
    const double y = -2.0 * i;
    const double u0 = 0.05, u1 = u0 - 0.1 * q[i][0], u2 = u1 - 0.2 * q[i][1];
    if (i > 0) log.move(y + 1.0, -0.4, 0).move(y + 0.5, -0.4, 0).move(y, -0.45, 0);
    log.hold(y, -0.5, u0).move(y, -0.55, 0).hold(y, -0.6, u1).move(y, -0.7, 0).hold(y, -0.8, u2);
  }
  return log.table();
}

SensorCalibrationOptions hand_options() {
  SensorCalibrationOptions o;
  o.l_ofs_mm = 10.0;
  o.settle_s = o.tare_settle_s = o.deflection_settle_s = o.end_margin_s = 0.0;
  o.min_hold_s = 0.5;
  o.min_window_s = 0.5;
  return o;
}

std::vector<WeightRun> hand_weights() {
  return {{100.0, hand_weight_log(100, 0.30, 0.26)}, {200.0, hand_weight_log(200, 0.32, 0.26)}};
}

std::string error_of(const std::vector<WeightRun>& w, const LogTable& spring,
                     const SensorCalibrationOptions& o) {
  try {
    calibrate_sensor(w, spring, o);
  } catch (const LogError& e) {
    return e.what();
  }
  return "no error";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// ---- the hand-made example ------------------------------------------------------------

TEST(SensorCalibration, HandMadeTablesGiveTheHandComputedFits) {
  const SensorCalibrationResult r =
      calibrate_sensor(hand_weights(), hand_spring_log(), hand_options());
  // Part 1, points (10, .30), (8, .26), (10, .32), (8, .26): Sxy = 0.1, Sxx = 4 →
  // slope 0.025 V/(mN·mm), offset 0.285 − 9·0.025 = 0.06 V/mN; L_offset = −2.4 mm, so
  // U/F = 0 at Y = −12.4 mm.
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_NEAR(r.points[0].tare_volts, 0.015, 1e-12);  // midway between 0.010 and 0.020
  EXPECT_NEAR(r.points[1].tare_volts, 0.025, 1e-12);
  EXPECT_NEAR(r.calibration.slope_v_per_mn_mm, 0.025, 1e-12);
  EXPECT_NEAR(r.calibration.offset_v_per_mn, 0.06, 1e-12);
  EXPECT_NEAR(r.l_offset_mm, -2.4, 1e-10);
  EXPECT_NEAR(r.l_ofs_fit_mm, 12.4, 1e-10);
  EXPECT_DOUBLE_EQ(r.calibration.l_ofs_mm, 10.0);
  // Part 2: mean of the step quotients (docs/protocols.md#sensor-calibration), not the end-to-end
  // quotient (1.00667).
  ASSERT_EQ(r.spring.size(), 3u);
  EXPECT_NEAR(r.spring[0].k_v_per_mm, 1.0, 1e-12);
  EXPECT_NEAR(r.spring[1].k_v_per_mm, 1.2, 1e-12);
  EXPECT_NEAR(r.spring[2].k_v_per_mm, 1.6, 1e-12);
  EXPECT_NEAR(r.spring[0].step_v_per_mm[0], 0.98, 1e-12);
  EXPECT_NEAR(r.spring[2].lever_arm_mm, 6.0, 1e-12);
  EXPECT_NEAR(r.calibration.a2, 0.025, 1e-10);
  EXPECT_NEAR(r.calibration.a1, -0.55, 1e-9);
  EXPECT_NEAR(r.calibration.a0, 4.0, 1e-9);
  // Evaluation, 100 mg (F = 0.981 mN): at y = 10 it reads 0.981·0.30/0.31 = 0.949355, at
  // y = 8 exactly 0.981; mean −1.6129 % off, SD 0.031645/√2.
  ASSERT_EQ(r.evaluation.size(), 2u);
  const WeightEvaluation& e = r.evaluation[0];
  EXPECT_NEAR(e.force_true_mn, 0.981, 1e-12);
  EXPECT_NEAR(e.force_mn[0], 0.981 * 0.30 / 0.31, 1e-12);
  EXPECT_NEAR(e.force_mn[1], 0.981, 1e-12);
  EXPECT_NEAR(e.relative_error, (0.30 / 0.31 + 1.0) / 2.0 - 1.0, 1e-12);
  EXPECT_NEAR(e.sd_mn, 0.981 * (1.0 - 0.30 / 0.31) / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.evaluation[1].relative_error, (0.32 / 0.31 + 1.0) / 2.0 - 1.0, 1e-12);
  // Windows: 2 × (2 loaded + 3 unloaded) + 9 deflection holds.
  EXPECT_EQ(r.windows.size(), 19u);
  const std::string report = r.report();
  EXPECT_TRUE(contains(report, "U/F = 0.025·y + 0.06 V/mN")) << report;
  EXPECT_TRUE(contains(report, "k_U(y) = 0.025·y² − 0.55·y + 4 V/mm")) << report;
}

TEST(SensorCalibration, LOfsFromPartOneMovesTheOriginButKeepsTheSensorLaw) {
  SensorCalibrationOptions o = hand_options();
  o.l_ofs_mm.reset();  // docs/protocols.md#sensor-calibration: the support is where U/F = 0
  const SensorCalibrationResult r = calibrate_sensor(hand_weights(), hand_spring_log(), o);
  const SensorCalibrationResult g =
      calibrate_sensor(hand_weights(), hand_spring_log(), hand_options());
  EXPECT_TRUE(r.l_ofs_from_fit);
  EXPECT_NEAR(r.calibration.l_ofs_mm, 12.4, 1e-10);
  EXPECT_EQ(r.calibration.offset_v_per_mn, 0.0);
  EXPECT_NEAR(r.calibration.slope_v_per_mn_mm, 0.025, 1e-12);
  for (double y_stage : {-6.0, -3.0, 0.0, 4.0}) {
    const model::ChannelCalibration &a = r.calibration, &b = g.calibration;
    EXPECT_NEAR(a.volts_per_mn(a.lever_arm_mm(y_stage)), b.volts_per_mn(b.lever_arm_mm(y_stage)),
                1e-12);
    EXPECT_NEAR(a.volts_per_mm(a.lever_arm_mm(y_stage)), b.volts_per_mm(b.lever_arm_mm(y_stage)),
                1e-9);
  }
}

TEST(SensorCalibration, LateralChannelReadsTheXVoltage) {
  // The hand logs carry −U in the X voltage column: the X calibration is the mirror image.
  SensorCalibrationOptions o = hand_options();
  o.channel = ForceChannel::kX;
  std::vector<WeightRun> w = hand_weights();
  LogTable spring = hand_spring_log();
  for (WeightRun& run : w) std::swap(run.log.columns[7], run.log.columns[8]);
  std::swap(spring.columns[7], spring.columns[8]);
  const SensorCalibrationResult r = calibrate_sensor(w, spring, o);
  EXPECT_NEAR(r.calibration.slope_v_per_mn_mm, 0.025, 1e-12);
  EXPECT_NEAR(r.calibration.a2, 0.025, 1e-10);
  EXPECT_EQ(r.channel, ForceChannel::kX);
}

TEST(SensorCalibration, HeaderlessLogsAreReadByColumnNumber) {
  std::vector<WeightRun> w = hand_weights();
  LogTable spring = hand_spring_log();
  for (WeightRun& run : w) run.log.names.clear();
  spring.names.clear();
  const SensorCalibrationResult r = calibrate_sensor(w, spring, hand_options());
  EXPECT_NEAR(r.calibration.offset_v_per_mn, 0.06, 1e-12);
}

TEST(SensorCalibration, RingingAfterPickUpIsSkipped) {
  // Ringing (±0.05 V, decaying) over the first 0.4 s of each loaded hold: with no fixed
  // settle time the moving-SD detection alone must start the window after it.
  std::vector<WeightRun> w = hand_weights();
  SensorCalibrationOptions o = hand_options();
  o.min_window_s = 0.4;
  for (WeightRun& run : w) {
    std::vector<double>& u = run.log.columns[8];
    const std::vector<double>& z = run.log.columns[4];
    for (std::size_t k = 0; k + 4 < u.size(); ++k) {
      if (z[k] == 1 && (k == 0 || z[k - 1] != 1)) {
        for (int j = 0; j < 4; ++j) u[k + j] += 0.05 * (j % 2 ? -1 : 1) / (1 + j);
      }
    }
  }
  const SensorCalibrationResult r = calibrate_sensor(w, hand_spring_log(), o);
  // The first loaded hold (100 mg, Y = 0, t = 1.2 … 2.2 s) is averaged over 1.7 … 2.2 s:
  // the clean voltage 0.30·0.981 + 0.015, tared at the window's middle, 1.95 s, between
  // the unloaded readings 0.010 V (0.5 s) and 0.020 V (2.9 s).
  const PlateauWindow& first = r.windows[r.points[0].window];
  EXPECT_NEAR(first.ringing_until_s, 1.2 + kSettleBlockS, 1e-9);
  EXPECT_NEAR(first.start_s, 1.2 + kSettleBlockS, 1e-9);
  EXPECT_NEAR(first.volts, 0.30 * 0.981 + 0.015, 1e-12);
  EXPECT_NEAR(r.points[0].tare_volts, 0.010 + 0.010 * (1.95 - 0.5) / 2.4, 1e-12);
  EXPECT_EQ(first.rows, 6u);
}

// ---- bad logs -------------------------------------------------------------------------

TEST(SensorCalibration, BadLogsGiveClearErrors) {
  const SensorCalibrationOptions o = hand_options();
  {  // missing column
    std::vector<WeightRun> w = hand_weights();
    w[0].log.names[8] = "volts";
    EXPECT_TRUE(contains(error_of(w, hand_spring_log(), o), "100mg.tsv: no column 'voltage_z_v'"));
  }
  {  // NaN, in a table built in code (the file reader rejects it earlier: LogTable tests)
    std::vector<WeightRun> w = hand_weights();
    w[1].log.columns[4][3] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(error_of(w, hand_spring_log(), o),
              "200mg.tsv: data row 4: column 'z_mm' is not finite");
    EXPECT_THROW(parse_log_table("0 0 0 0 0 0 0 0 0\n0.1 0 0 0 nan 0 0 0 0\n", "x.tsv"), LogError);
  }
  {  // no holds: Z ramps all the time (as a pattern of abs() moves without hold entries does)
    HandLog ramp("ramp.tsv");
    for (int k = 0; k < 100; ++k) ramp.move(0, -0.01 * k, 0.02 * k);
    const std::string e = error_of(hand_weights(), ramp.table(), o);
    EXPECT_TRUE(contains(e, "ramp.tsv: no holds")) << e;
    EXPECT_TRUE(contains(e, "follow each one with a hold entry (fz(t)=0)")) << e;
    std::vector<WeightRun> w = {{43, ramp.table()}};
    EXPECT_TRUE(contains(error_of(w, hand_spring_log(), o), "ramp.tsv: no holds")) << e;
  }
  {  // all holds at one height: nothing was picked up
    HandLog flat("flat.tsv");
    flat.hold(0, 0, 0.01).move(0, 0.0005, 0).hold(0, 0.001, 0.01);
    EXPECT_TRUE(contains(error_of({{43, flat.table()}}, hand_spring_log(), o), "no pick-up"));
  }
  {  // the weight stayed on its rod: the loaded hold reads like the unloaded ones
    const std::string e = error_of({{100, hand_weight_log(100, 0.0, 0.0)}}, hand_spring_log(), o);
    EXPECT_TRUE(contains(e, "the weight was not picked up?")) << e;
  }
  {  // no unloaded hold long enough to tare against
    SensorCalibrationOptions short_tare = o;
    short_tare.tare_settle_s = 0.6;  // leaves 0.4 s of each 1 s unloaded hold, < 0.5 s
    const std::string e = error_of(hand_weights(), hand_spring_log(), short_tare);
    EXPECT_TRUE(contains(e, "100mg.tsv: no unloaded hold")) << e;
    EXPECT_TRUE(contains(e, "nothing to tare against")) << e;
  }
  {  // Y moving under the carried weight
    HandLog slide("slide.tsv");
    slide.hold(0, 0, 0.01).move(0, 0.5, 0).hold(0, -1, 1, 0.3).move(-1, 0.5, 0).hold(-1, 0, 0.01);
    const std::string e = error_of({{100, slide.table()}}, hand_spring_log(), o);
    EXPECT_TRUE(contains(e, "Y moves by 1.0000 mm while the weight is carried")) << e;
  }
  {  // the first hold of a spring series does not touch the probe
    HandLog air("air.tsv");
    for (double y : {0.0, -2.0, -4.0}) {
      air.move(y, -0.3, 0).hold(y, -0.4, 0.05).move(y, -0.45, 0).hold(y, -0.5, 0.05);
      air.move(y, -0.55, 0).hold(y, -0.6, -0.05).move(y, -0.7, 0).hold(y, -0.8, -0.25);
    }
    const std::string e = error_of(hand_weights(), air.table(), o);
    EXPECT_TRUE(contains(e, "is the first hold (d = 0) in contact with the probe?")) << e;
  }
  {  // too few lever arms for the order
    SensorCalibrationOptions cubic = o;
    cubic.order = 3;
    EXPECT_TRUE(contains(error_of(hand_weights(), hand_spring_log(), cubic),
                         "a polynomial of order 3 needs at least 4 distinct lever arms, found 3"));
  }
  {  // a hold too short to average after the settle time
    SensorCalibrationOptions slow = o;
    slow.settle_s = 0.8;
    const std::string e = error_of(hand_weights(), hand_spring_log(), slow);
    EXPECT_TRUE(contains(e, "less than 0.5 s left to average after settling")) << e;
  }
  SensorCalibrationOptions bad = o;
  bad.min_hold_s = 0;
  EXPECT_THROW(calibrate_sensor(hand_weights(), hand_spring_log(), bad), std::invalid_argument);
  EXPECT_THROW(calibrate_sensor({}, hand_spring_log(), o), std::invalid_argument);
}

// ---- the real control program on the simulated rig ------------------------------------

struct MemoryLog final : controller::LogSink {
  std::vector<controller::LogRow> rows;
  void write(const controller::LogRow& r) noexcept override { rows.push_back(r); }
};

// Runs a pattern file with the control program (50 Hz, published settings) on the
// simulated rig and returns its 9-column log as `ipamacs run --log-header` writes it.
LogTable run_on_sim(const std::string& pattern, const model::RigParams& rig,
                    const std::string& source) {
  hw::SimRig sim(rig);
  controller::ControlProgram program(
      controller::load_pattern_file(pattern),
      controller::load_calibration_file(kData + "/calibration/reference.calib"),
      controller::ControlOptions{}, sim.handles());
  MemoryLog log;
  const controller::RunSummary s = program.run(log);
  EXPECT_FALSE(s.aborted) << s.stop_reason;
  LogTable t;
  t.source = source;
  t.names = kNames;
  t.columns.resize(9);
  for (const controller::LogRow& r : log.rows) {
    const double v[9] = {r.time_s,         static_cast<double>(r.camera),
                         r.position_mm[0], r.position_mm[1],
                         r.position_mm[2], r.force_mn[0],
                         r.force_mn[1],    r.volts[0],
                         r.volts[1]};
    for (int c = 0; c < 9; ++c) t.columns[c].push_back(v[c]);
  }
  return t;
}

struct SimLogs {
  std::vector<WeightRun> weights;
  LogTable spring;
  double probe_stiffness_mn_per_mm = 0;
};

// docs/protocols.md#calibration-runs on the simulated reference rig:
// data/patterns/calibration_weight.txt with each weight (seed = mass in mg, so the runs' noise is
// independent), and the spring protocol with holds (data/patterns/calibration_spring.txt) on the
// probe.
SimLogs simulate_protocol(const std::vector<double>& masses_mg, bool noise) {
  SimLogs logs;
  for (double m : masses_mg) {
    model::RigParams p = model::load_rig_params(kData + "/rig/weight.toml");
    p.environment.weight_mass_mg = m;
    p.seed = static_cast<std::uint64_t>(m);
    if (!noise) {
      p.sensor.noise_enabled = false;
      p.sensor.adc.bits = 24;  // and no 0.3 mV quantisation, which no noise would dither
    }
    logs.weights.push_back(
        {m, run_on_sim(kData + "/patterns/calibration_weight.txt", p,
                       "weight " + std::to_string(static_cast<int>(m)) + " mg")});
  }
  model::RigParams p = model::load_rig_params(kData + "/rig/probe.toml");
  if (!noise) {
    p.sensor.noise_enabled = false;
    p.sensor.adc.bits = 24;
  }
  logs.probe_stiffness_mn_per_mm = p.environment.contact_stiffness_mn_per_mm;
  logs.spring = run_on_sim(kSource + "/data/patterns/calibration_spring.txt", p, "spring");
  return logs;
}

double rel(double value, double truth) { return std::fabs(value / truth - 1.0); }

TEST(SensorCalibrationOnSimRig, NoiseFreeRecoversEveryTrueCoefficient) {
  // Model fidelity: without noise (and with a 24-bit ADC) the simulated sensor follows
  // docs/model.md#force-sensor exactly, so the calibration returns docs/model.md#reference-values's
  // z channel. What remains is the encoder's 0.125 µm in the logged deflections (≤ 0.05 % on a 0.2
  // mm step), which the ill-conditioned polynomial (4 lever arms 21…27 mm, 24 mm from y = 0)
  // amplifies ~100× in a₂: the 2 % holds for a₂, a₁, a₀; 0.05 % for what is measured
  // directly.
  const SimLogs logs = simulate_protocol({43, 100, 168}, false);
  SensorCalibrationOptions o;  // l_ofs = 27 mm, the truth's (not identifiable: see header)
  o.probe_stiffness_mn_per_mm = logs.probe_stiffness_mn_per_mm;
  const SensorCalibrationResult r = calibrate_sensor(logs.weights, logs.spring, o);
  const model::ChannelCalibration truth = model::reference_calibration_z();
  const model::ChannelCalibration& c = r.calibration;
  EXPECT_LE(rel(c.slope_v_per_mn_mm, truth.slope_v_per_mn_mm), 1e-4);
  EXPECT_LE(rel(c.offset_v_per_mn, truth.offset_v_per_mn), 1e-4);
  EXPECT_LE(rel(c.a2, truth.a2), 0.02) << c.a2;
  EXPECT_LE(rel(c.a1, truth.a1), 0.02) << c.a1;
  EXPECT_LE(rel(c.a0, truth.a0), 0.02) << c.a0;
  EXPECT_LE(rel(r.l_ofs_fit_mm, 27.0 + truth.offset_v_per_mn / truth.slope_v_per_mn_mm), 1e-4);
  ASSERT_EQ(r.spring.size(), 4u);
  for (const SpringSeries& s : r.spring) {
    EXPECT_LE(rel(s.k_v_per_mm, truth.volts_per_mm(s.lever_arm_mm)), 5e-4) << s.y_stage_mm;
  }
  for (const WeightEvaluation& e : r.evaluation) EXPECT_LE(std::fabs(e.relative_error), 1e-4);
}

TEST(SensorCalibrationOnSimRig, UncorrectedProbeComplianceLowersKByTheSeriesSpringShare) {
  // With the probe taken as rigid, each step deflects the beam by K/(K + k_F) of the stage
  // step: k measured = k_U·K/(K + k_F), 0.66 % low at Y = 0, 0.96 % at Y = −6 (K = 500
  // mN/mm). Within the same 0.05 % as above.
  const SimLogs logs = simulate_protocol({43, 168}, false);
  const SensorCalibrationResult r = calibrate_sensor(logs.weights, logs.spring, {});
  const model::ChannelCalibration truth = model::reference_calibration_z();
  const double K = logs.probe_stiffness_mn_per_mm;
  for (const SpringSeries& s : r.spring) {
    const double k_f = truth.stiffness_mn_per_mm(s.lever_arm_mm);
    EXPECT_LE(rel(s.k_v_per_mm, truth.volts_per_mm(s.lever_arm_mm) * K / (K + k_f)), 5e-4);
  }
}

TEST(SensorCalibrationOnSimRig, ReferenceNoiseFiveWeights) {
  // docs/protocols.md#calibration-runs at reference noise (σ ≈ 0.025 mN raw on Z, coloured). What
  // the protocol determines to 2 % (the tolerance): slope and offset (their standard errors
  // here are ≈ 1.1 % and 1.4 %), k_U and k_F at each calibrated lever arm (≈ 0.2 %), and
  // docs/protocols.md#sensor-calibration's support offset. The polynomial's coefficients are not
  // determined that well by 4 lever arms over 6 mm: over 12 spring-log seeds a₂ scattered by ≈ 7 %
  // (1 SD), a₁ ≈ 4.5 %, a₀ ≈ 2 % while k_U at the lever arms stayed within 0.2 % — so they are
  // checked against the function they describe, not one by one. Evaluation: ≤ 5 %.
  const SimLogs logs = simulate_protocol({43, 51, 66, 100, 168}, true);
  SensorCalibrationOptions o;
  o.probe_stiffness_mn_per_mm = logs.probe_stiffness_mn_per_mm;
  const SensorCalibrationResult r = calibrate_sensor(logs.weights, logs.spring, o);
  const model::ChannelCalibration truth = model::reference_calibration_z();
  const model::ChannelCalibration& c = r.calibration;
  EXPECT_LE(rel(c.slope_v_per_mn_mm, truth.slope_v_per_mn_mm), 0.02) << c.slope_v_per_mn_mm;
  EXPECT_LE(rel(c.offset_v_per_mn, truth.offset_v_per_mn), 0.02) << c.offset_v_per_mn;
  EXPECT_LE(rel(r.l_ofs_fit_mm, 27.0 + truth.offset_v_per_mn / truth.slope_v_per_mn_mm), 0.02);
  ASSERT_EQ(r.spring.size(), 4u);
  for (const SpringSeries& s : r.spring) {
    const double y = s.lever_arm_mm;
    EXPECT_LE(rel(c.volts_per_mm(y), truth.volts_per_mm(y)), 0.02) << y;
    EXPECT_LE(rel(c.stiffness_mn_per_mm(y), truth.stiffness_mn_per_mm(y)), 0.02) << y;
  }
  ASSERT_EQ(r.evaluation.size(), 5u);
  for (const WeightEvaluation& e : r.evaluation) {
    EXPECT_LE(std::fabs(e.relative_error), 0.05) << e.mass_mg << " mg";
    EXPECT_EQ(e.force_mn.size(), 4u);
  }
  ASSERT_EQ(r.points.size(), 20u);
  RecordProperty("a2_error_percent", std::to_string(100 * (c.a2 / truth.a2 - 1)));
  RecordProperty("a1_error_percent", std::to_string(100 * (c.a1 / truth.a1 - 1)));
  RecordProperty("a0_error_percent", std::to_string(100 * (c.a0 / truth.a0 - 1)));
  RecordProperty("max_evaluation_error_percent", std::to_string(100 * r.max_relative_error()));
}

}  // namespace
}  // namespace ipamacs::identification
