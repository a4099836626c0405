// The experiment as the tuner's objective (tuning/task.h), robust combination and plant
// variants (tuning/variants.h), against closed forms and hand-computed values.
#include "tuning/task.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "model/low_pass_filter.h"
#include "model/rig_file.h"
#include "model/rig_table.h"
#include "tuning/approach_bound.h"
#include "tuning/tuner.h"
#include "tuning/validation.h"
#include "tuning/variants.h"

namespace ipamacs::tuning {
namespace {

const std::string kSource = IPAMACS_SOURCE_DIR;

controller::CalibrationFile reference_calibration() {
  return controller::load_calibration_file(kSource + "/data/calibration/reference.calib");
}

// The wedge protocol's overlay of data/rig/RIG (its wedge setup, if any), noise off.
model::RigParams noise_free_wedge(const std::string& rig) {
  model::RigParams r =
      model::parse_rig_params(model::protocol_overlay_text(kSource + "/data/rig/" + rig, "wedge",
                                                           "wedge", model::kWedgeEnvironmentToml),
                              "overlay");
  r.sensor.noise_enabled = false;
  return r;
}

// The twin's wedge calibration, and the published gains with the braking curve at a 10 %
// margin (band 0.5), as the braking tests use them.
controller::CalibrationFile needle_calibration() {
  return controller::load_calibration_file(kSource + "/data/calibration/published_needle.calib");
}
controller::ForcePidGains braking_gains() {
  controller::ForcePidGains g;
  g.braking_curve = true;
  g.braking_margin = 0.1;
  g.braking_band = 0.5;
  return g;
}

// The sliding offset against its closed form. While the 5° wedge rises under the tip at
// r = v·tan α, the loop (rate-independent PID, gains referred to T₀ = 20 ms) needs a stage
// velocity r: quasi-statically G/(k·T₀)·(e + I/(Ti·T₀)) = r with dI/dt = e, so the error
// starts at e₀ = k·r·T₀/G and the integral pulls it in as e₀·exp(−t/τ), τ = Ti·T₀. The
// proportional loop itself settles with τ_P ≈ T₀/G plus the command's delay (a period and the
// mean-10's half-window, ~0.03 s), which scales the tail by τ/(τ − τ_P). The offset, the mean
// over [t₁, t₂] = [0.5, 2] s of the slide, is then
//   e₀·τ/(τ − τ_P)·τ·(exp(−t₁/τ) − exp(−t₂/τ))/(t₂ − t₁),
// 4.8 % of 1 mN on the reference rig (k = 3.30 mN/mm at the plate's 27 mm). What the closed
// form leaves out (the wedge's friction in the normal direction, µ·sin α ≈ 0.9 %, the beam's
// dynamics) is below 10 % of it. On a flat plane (no rise) the offset is the friction's
// only: below 0.5 %.
TEST(TuneTask, SlidingOffsetMatchesTheRampErrorOfThePidLoop) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  t.forces_mn = {1.0};
  t.velocities_mm_s = {5.0};
  controller::ControlOptions c;
  const controller::CalibrationFile cal = reference_calibration();
  const auto rig_of = [](const std::string& environment) {
    const std::string text = model::protocol_overlay_text(kSource + "/data/rig/reference.toml",
                                                          "wedge", "wedge", environment);
    model::RigParams r = model::parse_rig_params(text, "overlay");
    r.sensor.noise_enabled = false;
    return r;
  };
  const TaskResult wedge =
      run_task(rig_of(model::kWedgeEnvironmentToml), cal, c, t, controller::ForcePidGains{}, 1);
  ASSERT_EQ(wedge.runs.size(), 1u);
  const TaskRunMetrics& m = wedge.runs[0];
  EXPECT_FALSE(m.tripped);
  const double k = cal.z->stiffness_mn_per_mm(cal.z->lever_arm_mm(0.0));
  const double r = 5.0 * std::tan(5.0 * M_PI / 180.0), T0 = 0.02;
  const controller::ForcePidGains g;
  const double e0 = k * r * T0 / g.g, tau = g.ti * T0, tau_p = T0 / g.g + 0.03;
  const double expected =
      100.0 * e0 * tau / (tau - tau_p) * tau * (std::exp(-0.5 / tau) - std::exp(-2.0 / tau)) / 1.5;
  EXPECT_NEAR(m.offset_pct, expected, 0.1 * expected) << "closed form " << expected;
  EXPECT_GT(m.offset_up_pct, 0.0);    // sliding up the wedge presses harder
  EXPECT_LT(m.offset_down_pct, 0.0);  // and down, less
  EXPECT_NEAR(m.offset_up_pct, -m.offset_down_pct, 0.1 * expected);
  const TaskResult plane =
      run_task(rig_of("kind = \"plane\"\nsurface_z0_mm = -7.0\nwedge_angle_deg = 0.0\n"
                      "friction_coefficient = 0.1\n"),
               cal, c, t, controller::ForcePidGains{}, 1);
  EXPECT_LT(plane.runs[0].offset_pct, 0.5);
  // The reach: 7 mm at the force-feedback approach speed, as experiment wedge-grid measures it
  // (1.116 s on the logged force; the true force leads the mean-10 by its half-window).
  EXPECT_NEAR(m.reach_s, 1.1, 0.06);
  // The cost is the documented weighted sum.
  EXPECT_NEAR(m.cost, m.rms_pct + m.offset_pct + std::fabs(m.hold_error_pct) + 10 * m.reach_s,
              1e-9);
}

// The surface feedforward removes the ramp error: from noise-free readings the slope estimate
// is exact within two periods of sliding (controller/surface_feedforward.h), so the Z velocity
// the PID had to build an error e₀ for is commanded ahead; what is left is the first periods'
// error before the estimate and the beam's dynamics. On the reference rig at 1 mN and 5 mm/s:
// at least 5× smaller than the 4.8 % of the published law, with the published gains unchanged.
TEST(TuneTask, SurfaceFeedforwardRemovesTheRampError) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  t.forces_mn = {1.0};
  model::RigParams rig = noise_free_wedge("reference.toml");
  const controller::CalibrationFile cal = reference_calibration();
  controller::ForcePidGains g;
  const double without = run_task(rig, cal, {}, t, g, 1).runs[0].offset_pct;
  g.surface_feedforward = true;
  const TaskRunMetrics with = run_task(rig, cal, {}, t, g, 1).runs[0];
  EXPECT_GT(without, 4.0);
  EXPECT_LT(with.offset_pct, without / 5) << with.offset_pct << " vs " << without;
  EXPECT_FALSE(with.tripped);
}

// Integral separation removes the approach's windup from the hold. With the integral always on,
// the approach (no contact: err = r until the reach t_r) stores Σ₀ ≈ r·t_r/T₀ [mN·reference
// periods]; once in contact the proportional loop holds e = −Σ/Ti quasi-statically, so Σ decays
// as exp(−t/τ), τ = Ti·T₀, and the hold (the mean over the last second before sliding, at
// t_h ≈ 6.5 s) presses harder by 100·(t_r/T₀)/Ti·exp(−(t_h − t_r)/τ) %: 5.6 % at Ti = 1000 (20 s)
// on the reference wedge at 1 mN (noise off; t_r = 1.44 s; measured 5.2 %). Integrating only within
// β = 0.5, the approach stores nothing, and the same gains hold within 0.3 %.
TEST(TuneTask, IntegralSeparationRemovesTheApproachWindupFromTheHold) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  t.forces_mn = {1.0};
  model::RigParams rig = noise_free_wedge("reference.toml");
  const controller::CalibrationFile cal = reference_calibration();
  controller::ForcePidGains g;
  g.ti = 1000;
  const TaskRunMetrics windup = run_task(rig, cal, {}, t, g, 1).runs[0];
  const double T0 = 0.02, tau = g.ti * T0, t_h = 6.5;
  const double expected =
      100.0 * (windup.reach_s / T0) / g.ti * std::exp(-(t_h - windup.reach_s) / tau);
  EXPECT_NEAR(windup.hold_error_pct, expected, 0.25 * expected) << "closed form " << expected;
  g.integral_band = 0.5;
  const TaskRunMetrics separated = run_task(rig, cal, {}, t, g, 1).runs[0];
  EXPECT_LT(std::fabs(separated.hold_error_pct), 0.3) << separated.hold_error_pct;
  EXPECT_FALSE(separated.tripped);
}

// Velocity correction under a command latency (controller/control_program.h). On the twin a
// command acts L = 16 ms after it is issued; at 1 kHz sixteen commands are in flight. The
// type-II correction makes up the ramp deficit between the stage's velocity and the new one;
// taken from the velocity *now*, every one of the sixteen makes up the same deficit again, and
// the force loop (published gains, 1 mN) overshoots by hundreds of per cent. Taken from the
// velocity the stage will have when the command acts (ControlOptions::command_latency_s = L),
// the deficit is counted once, and since the loop's velocity changes by far less than a·T per
// period, the corrected loop is then the uncorrected one to within a few per cent of overshoot.
TEST(TuneTask, VelocityCorrectionStartsFromTheVelocityWhenTheCommandActs) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  t.forces_mn = {1.0};
  const std::string overlay = model::protocol_overlay_text(
      kSource + "/data/rig/published.toml", "wedge", "wedge", model::kWedgeEnvironmentToml);
  model::RigParams rig = model::parse_rig_params(overlay, "overlay");
  rig.sensor.noise_enabled = false;
  ASSERT_GT(rig.command_path.latency_s, 0.01);
  const controller::CalibrationFile cal =
      controller::load_calibration_file(kSource + "/data/calibration/published_needle.calib");
  const auto overshoot = [&](double host_latency, bool correction) {
    controller::ControlOptions c;
    c.frequency_hz = 1000;
    c.command_latency_s = host_latency;
    c.velocity_correction = correction;
    return run_task(rig, cal, c, t, controller::ForcePidGains{}, 1).runs[0].overshoot_pct;
  };
  const double uncorrected = overshoot(0.0, false);
  const double stale = overshoot(0.0, true);
  const double acting = overshoot(rig.command_path.latency_s, true);
  EXPECT_GT(stale, 200.0) << stale;
  EXPECT_NEAR(acting, uncorrected, 5.0) << acting << " vs uncorrected " << uncorrected;
  EXPECT_LT(uncorrected, 100.0);
}

// The braking curve (controller/force_pid.h) on the twin, noise-free, published gains: the stage
// approaches at the fastest speed that can still stop by (1 + m)·F_ref and brakes in time, so
// the overshoot stays within the margin m = 10 % (+1 point for what the curve does not model:
// the beam's lag, the contact's compliance; measured 7.8–9.0 %) at 10 and 5 mN, at 50 Hz and
// at 1 kHz (the host told the command latency and any amplifier, here none) — where the
// commands in flight are replayed (controller/in_flight_commands.h) and, where the correction
// has no root, the curve's own velocity is sent (the reachable extreme braked at 90 % of a).
// The reach is then within 20 % of the bound of tuning/approach_bound.h with the loop's delay.
TEST(TuneTask, BrakingCurveStopsWithinItsMarginAtEveryRate) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  t.forces_mn = {10.0, 5.0};
  model::RigParams rig = noise_free_wedge("published.toml");
  const controller::CalibrationFile cal = needle_calibration();
  const controller::ForcePidGains g = braking_gains();
  ContactGeometry contact;
  contact.acceleration_mm_s2 = rig.stages[2].force_acceleration();
  contact.velocity_limit_mm_s = 10.0;
  contact = measure_contact(rig, contact);
  for (double rate : {50.0, 1000.0}) {
    controller::ControlOptions c;
    c.frequency_hz = rate;
    c.command_latency_s = rig.command_path.latency_s;
    c.sensor_lag_s =
        model::group_delay_s(rig.sensor.z.amplifier_cutoff_hz, rig.sensor.z.amplifier_order);
    const TaskResult r = run_task(rig, cal, c, t, g, 1);
    ContactGeometry loop = contact;
    loop.latency_s = rig.command_path.latency_s;
    loop.sensing_delay_s = 1 / rate + controller::reading_lag_s(c, 1000.0);  // 5.5 ms, 1 ms
    for (const TaskRunMetrics& m : r.runs) {
      EXPECT_FALSE(m.tripped);
      EXPECT_LE(m.overshoot_pct, 11.0) << m.label << " at " << rate << " Hz";
      const double bound = fastest_reach_s(loop, m.reference_mn, 0.1);
      EXPECT_GE(m.reach_s, 0.95 * bound) << m.label << " at " << rate << " Hz";
      EXPECT_LE(m.reach_s, 1.2 * bound) << m.label << " at " << rate << " Hz, bound " << bound;
    }
  }
}

// A bridge amplifier in the force path (a 5.73 Hz pole on Z, 27.8 ms of delay at low
// frequencies) hides the contact from the braking curve for that long: with the host not told,
// the stage comes in as if the force were 28 ms younger and overshoots its 10 % margin by far
// (measured 29 and 32 % at 10 and 5 mN, 50 Hz); told its group delay
// (ControlOptions::sensor_lag_s, run --sensor-lag), the lead makes it up and the overshoot is
// back near the margin (measured 11.7 and 10.3 %; +2.5 points: the pole is a pure delay only
// once the force's rise has lasted longer than 1/ω_c).
TEST(TuneTask, BrakingCurveMakesUpTheSensorLagItIsTold) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  t.forces_mn = {10.0, 5.0};
  model::RigParams rig = noise_free_wedge("published.toml");
  rig.sensor.z.amplifier_cutoff_hz = 5.7344;
  rig.sensor.z.amplifier_order = 1;
  const controller::CalibrationFile cal = needle_calibration();
  const controller::ForcePidGains g = braking_gains();
  controller::ControlOptions c;
  c.command_latency_s = rig.command_path.latency_s;
  const double lag = model::group_delay_s(rig.sensor.z.amplifier_cutoff_hz, 1);
  EXPECT_NEAR(lag, 0.02775, 1e-5);
  const TaskResult untold = run_task(rig, cal, c, t, g, 1);
  c.sensor_lag_s = lag;
  EXPECT_NEAR(controller::reading_lag_s(c, 1000.0), 0.0055 + lag, 1e-12);
  const TaskResult told = run_task(rig, cal, c, t, g, 1);
  for (std::size_t i = 0; i < t.forces_mn.size(); ++i) {
    EXPECT_GT(untold.runs[i].overshoot_pct, 25.0) << untold.runs[i].label;
    EXPECT_LE(told.runs[i].overshoot_pct, 12.5) << told.runs[i].label;
    EXPECT_FALSE(told.runs[i].tripped);
  }
  c.sensor_lag_s = -0.001;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(TuneTask, CostPenaltiesAndErrors) {
  TuneTask t;
  t.kind = TaskKind::kSlide;
  TaskRunMetrics m;
  m.rms_pct = 2, m.offset_pct = 3, m.hold_error_pct = -1, m.reach_s = 0.5, m.overshoot_pct = 30;
  EXPECT_DOUBLE_EQ(task_run_cost(m, t, 7.0), 2 + 3 + 1 + 5);
  t.max_overshoot_pct = 20;  // 10 % excess: × 2
  EXPECT_DOUBLE_EQ(task_run_cost(m, t, 7.0), 11.0 * 2.0);
  t.max_overshoot_pct = 0, t.max_reach_s = 0.4;  // 25 % beyond: × 3.5
  EXPECT_DOUBLE_EQ(task_run_cost(m, t, 7.0), 11.0 * 3.5);
  m.reach_s = NAN;  // never reached: the pattern's duration
  t.max_reach_s = 0;
  EXPECT_DOUBLE_EQ(task_run_cost(m, t, 7.0), 2 + 3 + 1 + 70);
  m.tripped = true;
  EXPECT_DOUBLE_EQ(task_run_cost(m, t, 7.0), 1000.0);
  t.forces_mn = {};
  EXPECT_THROW(t.validate(), std::invalid_argument);
  t.forces_mn = {1}, t.transient_s = 2.0;
  EXPECT_THROW(t.validate(), std::invalid_argument);
  EXPECT_EQ(parse_task_kind("wedge-grid"), TaskKind::kWedgeGrid);
  EXPECT_EQ(parse_task_kind("my_pattern.txt"), TaskKind::kPattern);
  // A pattern without a force on Z has nothing to score.
  TuneTask p;
  p.kind = TaskKind::kPattern;
  p.pattern_name = "p.txt";
  p.pattern_text = "dt=1000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n";
  const model::RigParams rig = model::load_rig_params(kSource + "/data/rig/wedge.toml");
  EXPECT_THROW(run_task(rig, reference_calibration(), {}, p, {}, 1), std::invalid_argument);
}

TEST(Robust, CombinesTheVariantsCosts) {
  const std::vector<double> c{1, 5, 2, 8};
  EXPECT_DOUBLE_EQ(combine_costs(c, parse_robust("mean")), 4.0);
  EXPECT_DOUBLE_EQ(combine_costs(c, parse_robust("worst")), 8.0);
  EXPECT_DOUBLE_EQ(combine_costs(c, parse_robust("cvar:0.5")), 6.5);  // the worst 2
  EXPECT_DOUBLE_EQ(combine_costs(c, parse_robust("cvar:0.3")), 6.5);  // ⌈1.2⌉ = 2
  EXPECT_DOUBLE_EQ(combine_costs(c, parse_robust("cvar:0.25")), 8.0);
  EXPECT_DOUBLE_EQ(combine_costs(c, parse_robust("cvar:1")), 4.0);
  EXPECT_EQ(parse_robust("cvar:0.25").text(), "cvar:0.25");
  for (const char* bad : {"cvar:0", "cvar:1.5", "cvar:", "cvar:x", "median"}) {
    EXPECT_THROW(parse_robust(bad), std::invalid_argument) << bad;
  }
}

TEST(Variants, LatinHypercubeUsesEveryStratumOnce) {
  const std::vector<VariantRange> ranges = parse_variant_ranges(
      "command_path.latency_s = [0.010, 0.020]\n[environment]\n"
      "contact_stiffness_mn_per_mm = [100, 10000]\n",
      "ranges.toml");
  ASSERT_EQ(ranges.size(), 2u);
  EXPECT_EQ(ranges[0].key, "command_path.latency_s");
  EXPECT_EQ(ranges[1].key, "environment.contact_stiffness_mn_per_mm");
  const toml::table table = model::load_rig_toml(kSource + "/data/rig/wedge.toml");
  const int n = 8;
  const std::vector<PlantVariant> v = make_variants(table, "wedge.toml", ranges, n, 7);
  ASSERT_EQ(v.size(), 8u);
  std::set<int> lat, stiff;
  for (const PlantVariant& x : v) {
    const double l = x.rig.command_path.latency_s;
    const double k = x.rig.environment.contact_stiffness_mn_per_mm;
    ASSERT_GE(l, 0.010);
    ASSERT_LE(l, 0.020);
    lat.insert(static_cast<int>((l - 0.010) / 0.010 * n));            // linear strata
    stiff.insert(static_cast<int>(std::log10(k / 100.0) / 2.0 * n));  // a span of 2 decades: log
    EXPECT_NE(x.about.find("command_path.latency_s = "), std::string::npos);
  }
  EXPECT_EQ(lat.size(), 8u);
  EXPECT_EQ(stiff.size(), 8u);
  // Same seed, same variants; another seed, others.
  EXPECT_EQ(make_variants(table, "w", ranges, n, 7)[3].about, v[3].about);
  EXPECT_NE(make_variants(table, "w", ranges, n, 8)[3].about, v[3].about);
}

// Drawn from a fit's uncertainty: 400 draws of two keys with σ = (1 ms, 50 mN/mm) and
// correlation 0.8 have a sample mean within 4σ/√400 of the fitted values and a sample
// correlation within 4·(1 − ρ²)/√400 = 0.072 of 0.8.
TEST(Variants, DrawnFromAFitsCovariance) {
  model::RigFitUncertainty u;
  u.keys = {"command_path.latency_s", "environment.contact_stiffness_mn_per_mm"};
  u.values = {0.010, 500};
  u.std_errors = {0.001, 50};
  u.correlation = {1, 0.8, 0.8, 1};
  const toml::table table = model::load_rig_toml(kSource + "/data/rig/wedge.toml");
  const int n = 400;
  const std::vector<PlantVariant> v = sample_fit_variants(table, "wedge.toml", u, n, 3);
  ASSERT_EQ(v.size(), 400u);
  double m0 = 0, m1 = 0;
  for (const PlantVariant& x : v) {
    m0 += x.rig.command_path.latency_s / n;
    m1 += x.rig.environment.contact_stiffness_mn_per_mm / n;
  }
  EXPECT_NEAR(m0, 0.010, 4 * 0.001 / 20);
  EXPECT_NEAR(m1, 500, 4 * 50.0 / 20);
  double s00 = 0, s11 = 0, s01 = 0;
  for (const PlantVariant& x : v) {
    const double a = x.rig.command_path.latency_s - m0;
    const double b = x.rig.environment.contact_stiffness_mn_per_mm - m1;
    s00 += a * a, s11 += b * b, s01 += a * b;
  }
  EXPECT_NEAR(s01 / std::sqrt(s00 * s11), 0.8, 4 * (1 - 0.64) / 20);
  // A draw outside a physical range (a negative latency) is drawn again.
  u.values[0] = 0.0005;
  for (const PlantVariant& x : sample_fit_variants(table, "wedge.toml", u, 50, 4)) {
    EXPECT_GE(x.rig.command_path.latency_s, 0.0);
  }
}

TEST(Variants, ErrorsSayWhere) {
  const auto error = [](const std::string& text) {
    try {
      const auto r = parse_variant_ranges(text, "r.toml");
      const toml::table t = model::load_rig_toml(kSource + "/data/rig/wedge.toml");
      make_variants(t, "wedge.toml", r, 2, 1);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("a.b = 3\n").rfind("r.toml:1:7: a.b: expected a range", 0), 0u)
      << error("a.b = 3\n");
  EXPECT_NE(error("x = [2, 1]\n").find("expected finite low ≤ high"), std::string::npos);
  EXPECT_NE(error("motor.resistanse_ohm = [1, 2]\n").find("unknown key 'resistanse_ohm'"),
            std::string::npos)
      << error("motor.resistanse_ohm = [1, 2]\n");
  EXPECT_NE(error("").find("no ranges"), std::string::npos);
}

// The verdict by hand: the twin's reach over its runs spans [1.0, 1.2] s; its nominal seeds
// 1.0, 1.05, 1.1, 1.15, 1.2 have s = 0.0791, so one more run of that plant lies within
// t_{0.995,4}·s·√(1 + 1/5) = 4.604·0.0791·1.0954 = 0.399 of them (99 %), + T = 0.419: 1.55 is
// within 1.2 + 0.419, 1.70 is not. An offset no twin run reached and the measurement did not
// either is consistent; one only the measurement reached is not.
TEST(Validation, VerdictByHand) {
  std::vector<TaskRunMetrics> p(5);
  for (int i = 0; i < 5; ++i) p[i].reach_s = 1.0 + 0.05 * i, p[i].offset_pct = NAN;
  const std::vector<TaskRunMetrics> nominal = p;
  TaskRunMetrics m;
  m.reach_s = 1.55, m.offset_pct = NAN;
  std::vector<ValidationRow> r = validation_rows(p, nominal, m, 0.02);
  ASSERT_EQ(r[0].metric, "reach_s");
  const double s = std::sqrt(0.025 / 4);
  EXPECT_NEAR(r[0].widening, 4.604 * s * std::sqrt(1.2) + 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(r[0].predicted_min, 1.0);
  EXPECT_DOUBLE_EQ(r[0].predicted_max, 1.2);
  EXPECT_NEAR(r[0].predicted_mean, 1.1, 1e-12);
  EXPECT_TRUE(r[0].consistent);
  EXPECT_TRUE(r[3].consistent);  // offset: neither side has one
  m.reach_s = 1.70, m.offset_pct = 3.0;
  r = validation_rows(p, nominal, m, 0.02);
  EXPECT_FALSE(r[0].consistent);
  EXPECT_FALSE(r[3].consistent);
  EXPECT_NE(validation_table(r).find("| reach_s | 1.1 [1, 1.2] | 0.419 | 1.7 | inconsistent |"),
            std::string::npos)
      << validation_table(r);
}

}  // namespace
}  // namespace ipamacs::tuning
