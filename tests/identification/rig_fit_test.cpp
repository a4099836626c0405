// identification/rig_fit.h: hidden truth. Logs are made by the control program on a truth rig
// (the START rig with the truth values, sensor noise on, the log seed), the fit starts from
// other values with its own noise seed (≠ the log seed), and must find the truth again.
#include "identification/rig_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "core/number_format.h"
#include "model/rig_file.h"
#include "model/rig_table.h"

namespace ipamacs::identification {
namespace {

namespace fs = std::filesystem;

const std::string kSource = IPAMACS_SOURCE_DIR;
constexpr std::uint64_t kLogSeed = 11;  // the logs' noise; the fit's is the rig's seed + 1000

// The short runs of the issue: a force step on the wedge (0.2 → 1 mN), a slide at 5 mm/s
// under force feedback, a sine tracking run in position mode.
const char* kStep =
    "dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-0.2), videoRate=0;\n"
    "dt=1500: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n";
const char* kSlide =
    "dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
    "dt=1000: fx(t)=5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;\n";
// The sine run in position mode, pressed into the wedge: Z goes 0.14 mm down (90 µm into the
// surface), then X tracks 0.3 mm at 1 Hz (1.9 mm/s: a 3 ms latency lags it by 45 encoder
// counts) while Z tracks ±50 µm at 8 Hz, so the normal force follows a known Z motion
// (≈ ±0.12 mN through k_F, the layer and the surface in series) and an amplifier low-pass
// shows as its phase lag (√2·f/f_c ≈ 0.28 rad at 40 Hz: ≈ 0.035 mN, 3 σ of a row). X along
// the 5° wedge moves the surface by ±26 µm: the tip stays in contact throughout.
const char* kSine =
    "dt=500: fx(t)=0, fy(t)=0, fz(t)=-0.28*t, videoRate=0;\n"
    "dt=2000: fx(t)=0.3*sin(2*pi*1*t), fy(t)=0, fz(t)=-0.05*sin(2*pi*8*t), videoRate=0;\n";
// A sine run in free air: X ±1 mm at 1 Hz, Z rises 1 mm and returns (its drive's friction
// shows in position mode, without a load on the screw from the contact).
const char* kLift =
    "dt=2000: fx(t)=1*sin(2*pi*1*t), fy(t)=0, fz(t)=0.5*(1-cos(2*pi*1*t)), videoRate=0;\n";

// A rig file in a temporary directory: the wedge 50 µm below the tip, plus `extra`.
std::string write_rig(const std::string& name, const std::string& extra) {
  const fs::path dir = fs::temp_directory_path() / "ipamacs_rig_fit_test";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream f(path);
  f << "[rig]\nbase = \"" << kSource << "/data/rig/wedge.toml\"\n\n"
    << "[environment]\nsurface_z0_mm = -0.05\n"
    << extra;
  return path.string();
}

RigFitOptions options(const std::string& free) {
  RigFitOptions o;
  o.free = parse_free_rig_keys(free);
  o.calibration = controller::load_calibration_file(kSource + "/data/calibration/reference.calib");
  o.threads = 2;
  return o;
}

std::vector<RigRun> logs(const std::string& truth_rig, RigFitOptions o,
                         const std::vector<const char*>& patterns) {
  o.model_noise = true;  // the logs have the sensor's noise
  std::vector<RigRun> runs;
  for (std::size_t i = 0; i < patterns.size(); ++i) {
    const std::string name = "run" + std::to_string(i + 1);
    RigRun pattern = rig_run_from_rows(name, patterns[i], {});
    runs.push_back(rig_run_from_rows(name, patterns[i],
                                     simulate_rig_run(truth_rig, {}, pattern, o, kLogSeed + i)));
  }
  return runs;
}

TEST(RigFit, FreeKeysParse) {
  const std::vector<FreeRigKey> k = parse_free_rig_keys("a.b,c.d=0:0.01");
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[0].key, "a.b");
  EXPECT_FALSE(k[0].low);
  EXPECT_EQ(k[1].key, "c.d");
  EXPECT_EQ(*k[1].low, 0.0);
  EXPECT_EQ(*k[1].high, 0.01);
  EXPECT_THROW(parse_free_rig_keys("a.b=1:0"), std::invalid_argument);
  EXPECT_THROW(parse_free_rig_keys("a.b=x:1"), std::invalid_argument);
  EXPECT_THROW(parse_free_rig_keys("a.b,a.b"), std::invalid_argument);
  EXPECT_THROW(parse_free_rig_keys("a.b,"), std::invalid_argument);
}

TEST(RigFit, HeldKeysParse) {
  const std::vector<std::pair<std::string, double>> k =
      parse_set_rig_keys("sensor.z.amplifier_order=1,camera.motion_lag_s=2.5e-2");
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[0].first, "sensor.z.amplifier_order");
  EXPECT_EQ(k[0].second, 1.0);
  EXPECT_EQ(k[1].first, "camera.motion_lag_s");
  EXPECT_EQ(k[1].second, 0.025);
  EXPECT_THROW(parse_set_rig_keys("a.b"), std::invalid_argument);  // no value
  EXPECT_THROW(parse_set_rig_keys("=1"), std::invalid_argument);
  EXPECT_THROW(parse_set_rig_keys("a.b=x"), std::invalid_argument);
  EXPECT_THROW(parse_set_rig_keys("a.b=1,a.b=2"), std::invalid_argument);
  EXPECT_THROW(parse_set_rig_keys("a.b=1,"), std::invalid_argument);
}

// Key errors come before any run: unknown (naming the table's keys), not numeric, a start of
// 0 without an interval, an interval outside the physical range.
TEST(RigFit, KeyErrorsNameTheKey) {
  const std::string rig = write_rig("errors.toml", "");
  const std::vector<RigRun> runs{rig_run_from_rows("r", kSine, std::vector<controller::LogRow>(6))};
  auto message = [&](const std::string& free) {
    try {
      fit_rig(rig, runs, options(free));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string unknown = message("environment.contact_stifness_mn_per_mm");
  EXPECT_NE(unknown.find("not a key"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("environment.contact_stiffness_mn_per_mm"), std::string::npos) << unknown;
  const std::string boolean = message("contact_layer.enabled");
  EXPECT_NE(boolean.find("true or false"), std::string::npos) << boolean;
  const std::string integer = message("servo.kp");
  EXPECT_NE(integer.find("an integer"), std::string::npos) << integer;
  const std::string zero = message("command_path.latency_s");
  EXPECT_NE(zero.find("LOW:HIGH"), std::string::npos) << zero;
  const std::string range = message("command_path.latency_s=2:3");
  EXPECT_NE(range.find("empty"), std::string::npos) << range;
  // A table the rig reader does not know: its message, without a location (the table is
  // not in the file), named by the key.
  const std::string table = message("axes.z.fricton.coulomb_nm");
  EXPECT_EQ(table.rfind("--free axes.z.fricton.coulomb_nm: unknown table '[axes.z.fricton]'", 0),
            0u)
      << table;
  EXPECT_NE(table.find("[axes.z.friction]"), std::string::npos) << table;
  // Rows 10 ms apart, while the runs are at the default 50 Hz: refused, naming --freq.
  std::vector<controller::LogRow> fast(6);
  for (std::size_t n = 0; n < fast.size(); ++n) fast[n].time_s = 0.01 * static_cast<double>(n);
  try {
    fit_rig(rig, {rig_run_from_rows("fast", kSine, fast)},
            options("environment.contact_stiffness_mn_per_mm"));
    ADD_FAILURE() << "a log at 100 Hz was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--freq"), std::string::npos) << e.what();
  }
}

// Keys that already matter in the model: a soft wedge's contact stiffness (in series with
// k_F ≈ 3.3 mN/mm it sets Z at a given force: z = F/k_F + F/k_c, 0.1 mm at 1 mN for
// k_c = 10 mN/mm) and the Z drive's Coulomb friction (the servo's following error while Z
// moves). Truth 10 mN/mm and 1.2 mN·m, start 6 mN/mm and 0.8 mN·m.
TEST(RigFit, RecoversContactStiffnessAndFriction) {
  const std::string truth =
      write_rig("truth_soft.toml",
                "contact_stiffness_mn_per_mm = 10.0\n\n[axes.z.friction]\ncoulomb_nm = 1.2e-3\n"
                "static_nm = 4e-3\n");
  const std::string start =
      write_rig("start_soft.toml",
                "contact_stiffness_mn_per_mm = 6.0\n\n[axes.z.friction]\ncoulomb_nm = 0.8e-3\n"
                "static_nm = 4e-3\n");
  RigFitOptions o = options("environment.contact_stiffness_mn_per_mm,axes.z.friction.coulomb_nm");
  // The model's runs with their own noise: under force control the sensor noise dithers Z,
  // which changes how its friction acts (a noise-free model sticks where the log slides).
  o.model_noise = true;
  const std::vector<RigRun> runs = logs(truth, o, {kStep, kSlide, kLift});
  const RigFitResult r = fit_rig(start, runs, o);
  std::fputs(r.report().c_str(), stdout);
  EXPECT_NE(r.seed, kLogSeed);
  ASSERT_EQ(r.keys.size(), 2u);
  // The stiffness sets Z at 1 mN by 0.1 mm against a Z noise of ~3 µm: found within 0.3 %
  // (2 % allowed). The friction only shows in µm of following error: the cost changes by
  // 0.5 % over ±25 % of it, so the log's noise realisation moves its minimum. Measured over
  // log seeds 11, 23, 37, 41 with the default 4 model replicates: 1.04, 1.04, 1.25, 1.09 mN·m
  // for 1.2 (one replicate: 1.13, 0.59, 1.13, 0.88; the standard errors, ~0.05, understate
  // that seed-to-seed scatter): 17 % allowed, the measured spread.
  EXPECT_NEAR(r.keys[0].value, 10.0, 0.2);
  EXPECT_NEAR(r.keys[1].value, 1.2e-3, 0.2e-3);
  for (const RigRunFit& f : r.runs) {
    EXPECT_GT(f.r2_position, 0.99) << f.name;
    if (!std::isnan(f.r2_force)) {
      EXPECT_GT(f.r2_force, 0.95) << f.name;
    }
  }
  EXPECT_FALSE(r.poor()) << r.report();
  // The overlay reads back as a rig with the fitted values.
  const fs::path out = fs::path(start).parent_path() / "fitted_soft.toml";
  std::ofstream(out) << r.rig_file("start_soft.toml", {"run1", "run2", "run3"});
  const model::RigParams fitted = model::load_rig_params(out.string());
  EXPECT_DOUBLE_EQ(fitted.environment.contact_stiffness_mn_per_mm,
                   std::stod(core::format("%.8g", r.keys[0].value)));
  EXPECT_DOUBLE_EQ(fitted.stages[2].drive.friction.coulomb_nm,
                   std::stod(core::format("%.8g", r.keys[1].value)));
  EXPECT_EQ(fitted.stages[0].drive.friction.coulomb_nm, 0.8e-3);  // X untouched
  // Its [fit] table is the fit's own uncertainty, as the report gives it.
  const auto u = model::rig_fit_uncertainty(model::load_rig_toml(out.string()), out.string());
  ASSERT_TRUE(u);
  ASSERT_EQ(u->keys.size(), 2u);
  EXPECT_EQ(u->keys[0], r.keys[0].key);
  EXPECT_NEAR(u->std_errors[1], r.keys[1].std_error, 1e-7 * r.keys[1].std_error);
  EXPECT_NEAR(u->correlation[1], r.correlation[1], 1e-7);
}

// A key the runs do not see (the Y drive's friction: Y never moves) makes the Jacobian
// singular, and the result poor.
TEST(RigFit, UnseenKeyIsPoor) {
  const std::string rig = write_rig("unseen.toml", "");
  RigFitOptions o = options("axes.y.friction.viscous_nm_s_per_rad");
  o.global_evaluations = 5;
  o.local_evaluations = 0;
  const std::vector<RigRun> runs = logs(rig, o, {kSine});
  const RigFitResult r = fit_rig(rig, runs, o);
  ASSERT_TRUE(r.poor());
  EXPECT_NE(r.report().find("singular"), std::string::npos) << r.report();
  EXPECT_TRUE(std::isnan(r.keys[0].std_error));
}

// Whether `key` = `value` changes what the model logs for `pattern` (the imperfections of
// issue 16 are being wired into the model: until then their keys are read but not used).
bool key_acts(const std::string& key, double value, const char* pattern) {
  const std::string rig = write_rig("probe.toml", "\n[contact_layer]\nenabled = true\n");
  const RigFitOptions o = options(key);
  const RigRun run = rig_run_from_rows("probe", pattern, {});
  FittedRigKey k;
  k.key = key;
  k.value = value;
  const auto a = simulate_rig_run(rig, {}, run, o, 1);
  const auto b = simulate_rig_run(rig, {k}, run, o, 1);
  for (std::size_t n = 0; n < std::min(a.size(), b.size()); ++n) {
    for (int c = 0; c < 2; ++c) {
      if (a[n].force_mn[c] != b[n].force_mn[c]) return true;
    }
    for (int c = 0; c < 3; ++c) {
      if (a[n].position_mm[c] != b[n].position_mm[c]) return true;
    }
  }
  return a.size() != b.size();
}

// The command path's latency alone (issue 16 part A): 3 ms from a start of 1 ms, on the sine
// tracking run (X lags by v·latency, up to 6 µm at 6.3 mm/s: ~50 encoder counts) and the force
// step. Commands act at the first servo cycle after arrival, so the cost is a staircase of
// 409.6 µs steps in the latency: within 1 ms (the target) is within 2.5 steps.
TEST(RigFit, RecoversLatency) {
  ASSERT_TRUE(key_acts("command_path.latency_s", 3e-3, kSine));
  const std::string truth = write_rig("truth_latency.toml", "\n[command_path]\nlatency_s = 3e-3\n");
  const std::string start = write_rig("start_latency.toml", "\n[command_path]\nlatency_s = 1e-3\n");
  RigFitOptions o = options("command_path.latency_s=0:0.01");
  const std::vector<RigRun> runs = logs(truth, o, {kStep, kSine});
  const RigFitResult r = fit_rig(start, runs, o);
  std::fputs(r.report().c_str(), stdout);
  ASSERT_EQ(r.keys.size(), 1u);
  EXPECT_NEAR(r.keys[0].value, 3e-3, 1e-3);
  EXPECT_FALSE(r.keys[0].at_bound);
}

// The hidden truth: a 3 ms command latency, a contact layer of 10 mN/mm in series
// with the sensor (k_F ≈ 3.3 mN/mm on Z) and a 20 Hz amplifier low-pass on Z (6× the force
// loop's 3.2 Hz crossover: its phase lag there is 13°, and 0.6 rad at the sine run's 8 Hz),
// from the three short logs (force step, slide at 5 mm/s, sine tracking), started 2 ms,
// 20 mN/mm and 60 Hz away. Targets of issue 16: latency within 1 ms, the layer stiffness and the
// cutoff within 10 %. Measured with the default 4 model replicates over log seeds 11, 23, 37,
// 41: latency 3.11–3.17 ms, layer 9.81–10.02 mN/mm, cutoff 18.5–20.9 Hz (standard errors
// 0.4–0.7 Hz; the scatter between log seeds is ~1.5 Hz, so the tolerances are the issue's,
// not a few standard errors).
TEST(RigFit, RecoversLatencyLayerAndAmplifier) {
  for (const auto& [key, value, pattern] :
       {std::tuple<const char*, double, const char*>{"command_path.latency_s", 3e-3, kSine},
        {"contact_layer.stiffness_mn_per_mm", 10.0, kStep},
        {"sensor.z.amplifier_cutoff_hz", 20.0, kStep}}) {
    ASSERT_TRUE(key_acts(key, value, pattern)) << key << " does not act in the model";
  }
  const std::string truth =
      write_rig("truth_issue.toml",
                "\n[command_path]\nlatency_s = 3e-3\n\n[contact_layer]\nenabled = true\n"
                "stiffness_mn_per_mm = 10.0\n\n[sensor.z]\namplifier_cutoff_hz = 20.0\n");
  const std::string start =
      write_rig("start_issue.toml",
                "\n[command_path]\nlatency_s = 1e-3\n\n[contact_layer]\nenabled = true\n"
                "stiffness_mn_per_mm = 20.0\n\n[sensor.z]\namplifier_cutoff_hz = 60.0\n");
  RigFitOptions o = options(
      "command_path.latency_s=0:0.01,contact_layer.stiffness_mn_per_mm,"
      "sensor.z.amplifier_cutoff_hz=5:200");
  const std::vector<RigRun> runs = logs(truth, o, {kStep, kSlide, kSine});
  const RigFitResult r = fit_rig(start, runs, o);
  std::fputs(r.report().c_str(), stdout);
  EXPECT_NE(r.seed, kLogSeed);
  ASSERT_EQ(r.keys.size(), 3u);
  EXPECT_NEAR(r.keys[0].value, 3e-3, 1e-3);  // the 1 ms
  EXPECT_NEAR(r.keys[1].value, 10.0, 1.0);   // 10 %
  EXPECT_NEAR(r.keys[2].value, 20.0, 2.0);   // 10 %
  for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(std::fabs(r.correlation[2 * 3 + j]), 0.5);
}

// One noisy model trace per candidate: the cutoff scatters more between log seeds (18.3–21.8 Hz
// over the four seeds above) and, on the force step alone, comes out low (15.1 Hz for 20 with
// seed 11, 16.2 with 4 replicates): two independent noise-driven parts of the closed loop's
// force differ by a variance the cutoff shapes. The replicates' mean is what the fit compares.
TEST(RigFit, ReplicatesAverageTheModelsNoise) {
  const std::string rig = write_rig("replicates.toml", "");
  RigFitOptions o = options("sensor.z.amplifier_cutoff_hz=10:200");
  const RigRun pattern = rig_run_from_rows("run", kSine, {});
  o.replicates = 1;
  std::vector<std::vector<controller::LogRow>> reps;
  for (int k = 0; k < 3; ++k) reps.push_back(simulate_rig_run(rig, {}, pattern, o, 5 + 1000 * k));
  o.replicates = 3;
  const std::vector<controller::LogRow> mean = simulate_rig_run(rig, {}, pattern, o, 5);
  ASSERT_EQ(mean.size(), reps[0].size());
  double spread = 0.0;
  for (std::size_t n = 0; n < mean.size(); ++n) {
    const double by_hand =
        (reps[0][n].force_mn[1] + reps[1][n].force_mn[1] + reps[2][n].force_mn[1]) / 3.0;
    ASSERT_NEAR(mean[n].force_mn[1], by_hand, 1e-12) << "row " << n;
    spread = std::max(spread, std::fabs(reps[0][n].force_mn[1] - reps[1][n].force_mn[1]));
  }
  EXPECT_GT(spread, 0.0);  // the replicates do differ (their noise)
  // Noise-free model: one realisation is all there is.
  o.model_noise = false;
  const auto quiet3 = simulate_rig_run(rig, {}, pattern, o, 5);
  o.replicates = 1;
  const auto quiet1 = simulate_rig_run(rig, {}, pattern, o, 5);
  ASSERT_EQ(quiet3.size(), quiet1.size());
  for (std::size_t n = 0; n < quiet1.size(); ++n)
    EXPECT_EQ(quiet3[n].force_mn[1], quiet1[n].force_mn[1]);
}

// The amplifier cutoff alone, from noise-free logs: the machinery finds it (19.9994 Hz for 20;
// the cost is exactly 0 at the truth, so what is left is the local search's resolution).
TEST(RigFit, AmplifierCutoffFromNoiseFreeLogs) {
  const char* layer = "\n[contact_layer]\nenabled = true\nstiffness_mn_per_mm = 10.0\n\n";
  const std::string truth =
      write_rig("truth_amp.toml", std::string(layer) + "[sensor.z]\namplifier_cutoff_hz = 20.0\n");
  const std::string start =
      write_rig("start_amp.toml", std::string(layer) + "[sensor.z]\namplifier_cutoff_hz = 80.0\n");
  RigFitOptions o = options("sensor.z.amplifier_cutoff_hz=10:200");
  ASSERT_TRUE(key_acts("sensor.z.amplifier_cutoff_hz", 20.0, kStep));
  o.model_noise = false;
  std::vector<RigRun> runs;
  for (const char* p : {kStep, kSine}) {
    const RigRun pattern = rig_run_from_rows("run", p, {});
    runs.push_back(rig_run_from_rows("run", p, simulate_rig_run(truth, {}, pattern, o, kLogSeed)));
  }
  const RigFitResult r = fit_rig(start, runs, o);
  std::fputs(r.report().c_str(), stdout);
  // A smooth key: the local stage is Ceres' (the cost is exactly 0 at the truth, so what is
  // left is the global stage's grid and the local tolerance).
  EXPECT_EQ(r.local_method.rfind("Ceres", 0), 0u) << r.local_method;
  EXPECT_NEAR(r.keys[0].value, 20.0, 0.4);
}

}  // namespace
}  // namespace ipamacs::identification
