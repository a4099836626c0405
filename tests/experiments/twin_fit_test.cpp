// The fit to published results (experiments/twin_fit.h): its distance on hand-computed
// numbers, the calibration of a setup's sensor, and a setup key recovered from targets that a
// known rig produced.
#include "experiments/twin_fit.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/text_file.h"
#include "model/rig_file.h"

namespace ipamacs::experiments {
namespace {

const std::string kSource = IPAMACS_SOURCE_DIR;

TEST(TwinFit, DistanceIsInUnitsOfTheTolerance) {
  const PublishedValue r2{0.99, 0.995};  // unexplained variance [0.005, 0.01]
  EXPECT_DOUBLE_EQ(target_distance(Tolerance::kUnexplainedVariance, r2, 0.992), 0.0);
  EXPECT_NEAR(target_distance(Tolerance::kUnexplainedVariance, r2, 0.98), 1.0, 1e-12);    // 2×
  EXPECT_NEAR(target_distance(Tolerance::kUnexplainedVariance, r2, 0.96), 2.0, 1e-12);    // 4×
  EXPECT_NEAR(target_distance(Tolerance::kUnexplainedVariance, r2, 0.9975), 1.0, 1e-12);  // ½
  const PublishedValue t{2.0, 2.0};
  EXPECT_DOUBLE_EQ(target_distance(Tolerance::kRelative, t, 2.0), 0.0);
  EXPECT_NEAR(target_distance(Tolerance::kRelative, t, 2.5), 1.0, 1e-12);  // +25 %
  EXPECT_NEAR(target_distance(Tolerance::kRelative, t, 1.0), 2.0, 1e-12);  // −50 %
  EXPECT_DOUBLE_EQ(target_distance(Tolerance::kBinary, {1, 1}, 0), 1.0);
  EXPECT_DOUBLE_EQ(target_distance(Tolerance::kBinary, {0, 0}, 0), 0.0);
  EXPECT_DOUBLE_EQ(target_distance(Tolerance::kExact, {3, 3}, 1), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(target_distance(Tolerance::kRelative, t, NAN), 10.0);
}

struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& name)
      : path(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

// The calibration of a setup is its sensor's: k_F at every lever arm as the rig's.
TEST(TwinFit, SetupCalibrationDescribesTheSetupsSensor) {
  const TempDir dir("ipamacs_twin_calib");
  const std::string rig = dir.file("twin.toml");
  core::write_text_file(rig, "[rig]\nbase = \"" + kSource +
                                 "/data/rig/reference.toml\"\n[setups.wedge.sensor.z]\n"
                                 "l_ofs_mm = 10.0\na0 = 2.6\n");
  const auto base =
      controller::load_calibration_file(kSource + "/data/calibration/reference.calib");
  const controller::CalibrationFile c = setup_calibration(base, rig, "wedge");
  ASSERT_TRUE(c.z && c.x);
  EXPECT_DOUBLE_EQ(c.z->l_ofs_mm, 10.0);
  EXPECT_DOUBLE_EQ(c.z->a0, 2.6);
  EXPECT_DOUBLE_EQ(c.z->a2, base.z->a2);  // not in the setup: the plain rig's (= reference)
  EXPECT_DOUBLE_EQ(c.x->l_ofs_mm, base.x->l_ofs_mm);
  EXPECT_DOUBLE_EQ(c.z->v_max, base.z->v_max);  // the file's reserved terms stay
  // Without the setup selected the plain rig's sensor is the calibration's.
  const controller::CalibrationFile plain = setup_calibration(base, rig, "probe");
  EXPECT_DOUBLE_EQ(plain.z->l_ofs_mm, 27.0);
}

// Targets made by a known rig (the wedge setup's needle at a 12 mm lever arm, so its sliding
// offset and its reach time change with k_F) are reproduced by the fit, which recovers the
// lever arm. One seed: the fit's candidates use the seeds the targets were made with, so at
// the truth the cost is 0 exactly; k_F(l) is monotonic over [6, 24] mm, so the minimum is
// unique. The offset changes by ~7 % per mm there, the reach time by ~4 %: a lever arm 0.25 mm
// off moves the offset ~2 %, d ≈ 0.07, which DIRECT-L + BOBYQA resolve easily in 40 steps.
TEST(TwinFit, RecoversASetupKeyFromTargetsAKnownRigMade) {
  const TempDir dir("ipamacs_twin_fit");
  const std::string truth = dir.file("truth.toml");
  core::write_text_file(truth, "[rig]\nbase = \"" + kSource +
                                   "/data/rig/reference.toml\"\n[setups.wedge.sensor.z]\n"
                                   "l_ofs_mm = 12.0\n");
  const std::string calib_ref = kSource + "/data/calibration/reference.calib";
  const std::string truth_calib = dir.file("truth.calib");
  core::write_text_file(truth_calib,
                        controller::format_calibration_file(setup_calibration(
                            controller::load_calibration_file(calib_ref), truth, "wedge")));
  ReproduceOptions r;
  r.rig_file = truth;
  r.calibration_file = calib_ref;
  r.wedge_calibration = truth_calib;
  r.out_dir = dir.file("truth_report");
  r.seeds = 1;
  r.only = {"wedge.1mN"};
  const ReproduceReport made = run_reproduce(r);
  const MetricResult* offset = made.find("wedge.1mN.v5.offset_pct");
  const MetricResult* reach = made.find("wedge.1mN.reach_s");
  ASSERT_TRUE(offset && reach);
  const std::string targets = dir.file("targets.toml");
  core::write_text_file(targets, "\"wedge.1mN.v5.offset_pct\" = " + std::to_string(offset->mean) +
                                     "\n\"wedge.1mN.reach_s\" = " + std::to_string(reach->mean) +
                                     "\n");

  TwinFitOptions o;
  o.base_rig = kSource + "/data/rig/reference.toml";
  o.targets_file = targets;
  o.free = identification::parse_free_rig_keys("setups.wedge.sensor.z.l_ofs_mm=6:24");
  o.calibration_file = calib_ref;
  o.seeds = 1;
  o.global_evaluations = 20;
  o.local_evaluations = 20;
  o.work_dir = dir.file("work");
  const TwinFitResult fit = fit_twin(o);
  ASSERT_EQ(fit.keys.size(), 1u);
  EXPECT_NEAR(fit.keys[0].value, 12.0, 0.25);
  EXPECT_DOUBLE_EQ(fit.keys[0].start, 27.0);
  EXPECT_LT(fit.cost, 0.01);
  EXPECT_GT(fit.start_cost, 1.0);  // the plate's 27 mm: offset ~3× too small
  ASSERT_TRUE(fit.wedge_calibration);
  EXPECT_NEAR(fit.wedge_calibration->z->l_ofs_mm, fit.keys[0].value, 1e-6);
  // The fitted file inherits the base and holds the key in its setup's table.
  const std::string text = fit.rig_file("reference.toml", "ipamacs fit rig --targets t");
  EXPECT_NE(text.find("[setups.wedge.sensor.z]"), std::string::npos) << text;
  EXPECT_NE(text.find("# Written by: ipamacs fit rig --targets t"), std::string::npos) << text;
  EXPECT_NE(text.find("wedge.1mN.v5.offset_pct: "), std::string::npos) << text;
}

// The committed twin (data/rig/published.toml, written by the command in its header) against
// the published values on a small subset: its wedge setup's needle and gap reproduce the
// 1 mN reach time and sliding offset, and its command path the camera lag; with the
// plate's calibration instead of the needle's, reproduce warns.
TEST(TwinFit, PublishedTwinReproducesASubset) {
  const TempDir dir("ipamacs_twin_subset");
  ReproduceOptions o;
  o.rig_file = kSource + "/data/rig/published.toml";
  o.calibration_file = kSource + "/data/calibration/reference.calib";
  o.wedge_calibration = kSource + "/data/calibration/published_needle.calib";
  o.published_file = kSource + "/data/published/thesis_2008.toml";
  o.out_dir = dir.file("report");
  o.seeds = 2;
  o.only = {"wedge.1mN", "camera"};
  const ReproduceReport r = run_reproduce(o);
  EXPECT_TRUE(r.warnings.empty());
  for (const char* id : {"wedge.1mN.reach_s", "wedge.1mN.v5.offset_pct", "camera.lag_s"}) {
    const MetricResult* m = r.find(id);
    ASSERT_TRUE(m) << id;
    EXPECT_TRUE(m->verdict == "within" || m->verdict == "within tolerance")
        << id << ": " << m->mean << " " << m->verdict;
  }
  o.wedge_calibration.clear();
  o.only = {"wedge.1mN.reach_s"};
  o.seeds = 1;
  const ReproduceReport plate = run_reproduce(o);
  ASSERT_EQ(plate.warnings.size(), 1u);
  EXPECT_NE(plate.warnings[0].find("--wedge-calib"), std::string::npos) << plate.warnings[0];
}

// The published finding of SPEC §6.3 (the 10 Hz low-pass made the force loop ring, the
// 10-sample mean did not) on the two committed twins: the twin with the one-pole bridge
// amplifier (data/rig/published_amplifier.toml, its header's command) reproduces it, the twin
// without one (published.toml) does not — the amplifier is the mechanism, not the rest of
// the fit, which the two share to within a few per cent. The filter study's step is noise-free,
// so one seed says it.
TEST(TwinFit, OnlyTheAmplifierTwinRingsWithTheLowPassAndNeitherWithTheMean) {
  const TempDir dir("ipamacs_twin_filter");
  for (const auto& [name, lowpass_rings] : {std::pair{std::string("published_amplifier"), true},
                                            std::pair{std::string("published"), false}}) {
    ReproduceOptions o;
    o.rig_file = kSource + "/data/rig/" + name + ".toml";
    o.calibration_file = kSource + "/data/calibration/reference.calib";
    o.wedge_calibration = kSource + "/data/calibration/" + name + "_needle.calib";
    o.published_file = kSource + "/data/published/thesis_2008.toml";
    o.out_dir = dir.file(name);
    o.seeds = 1;
    o.only = {"filter"};
    const ReproduceReport r = run_reproduce(o);
    EXPECT_TRUE(r.warnings.empty()) << name;
    const MetricResult* mean = r.find("filter.mean10.oscillates");
    const MetricResult* lowpass = r.find("filter.lowpass10.oscillates");
    ASSERT_TRUE(mean && lowpass) << name;
    EXPECT_EQ(mean->mean, 0.0) << name;
    EXPECT_EQ(lowpass->mean, lowpass_rings ? 1.0 : 0.0) << name;
    EXPECT_EQ(lowpass->verdict, lowpass_rings ? "equal" : "not") << name;
  }
}

// A held key (fit rig --set) is in the start and in every candidate, and in the fitted file:
// held at camera.motion_lag_s = 50 ms, the camera lag the start reports is 50 ms, not the
// reference's 32 (the metric is the trigger-to-motion lag itself, docs/protocols.md#reproduce).
// A held value the rig refuses is refused before any search, naming --set.
TEST(TwinFit, HeldKeysAreInEveryCandidateAndInTheFittedFile) {
  const TempDir dir("ipamacs_twin_held");
  const std::string targets = dir.file("targets.toml");
  core::write_text_file(targets, "\"camera.lag_s\" = 0.05\n");
  TwinFitOptions o;
  o.base_rig = kSource + "/data/rig/reference.toml";
  o.targets_file = targets;
  o.free = identification::parse_free_rig_keys("command_path.latency_s=0:0.01");
  o.fixed = identification::parse_set_rig_keys("camera.motion_lag_s=0.05");
  o.calibration_file = kSource + "/data/calibration/reference.calib";
  o.seeds = 1;
  o.global_evaluations = 1;
  o.local_evaluations = 0;
  o.work_dir = dir.file("work");
  const TwinFitResult fit = fit_twin(o);
  const MetricResult* start = fit.start_report.find("camera.lag_s");
  ASSERT_TRUE(start);
  EXPECT_NEAR(start->mean, 0.05, 0.5e-3) << "the start has the held value";
  const MetricResult* fitted = fit.report.find("camera.lag_s");
  ASSERT_TRUE(fitted);
  EXPECT_NEAR(fitted->mean, 0.05, 0.5e-3);
  const std::string text = fit.rig_file("reference.toml", "ipamacs fit rig --targets t");
  EXPECT_NE(text.find("[camera]\nmotion_lag_s = 0.05"), std::string::npos) << text;
  EXPECT_NE(text.find("camera.motion_lag_s = 0.05   (held: --set)"), std::string::npos) << text;
  EXPECT_NE(fit.report_text().find("held (--set)"), std::string::npos);

  o.fixed = identification::parse_set_rig_keys("sensor.z.amplifier_order=1.5");
  try {
    static_cast<void>(fit_twin(o));
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--set"), std::string::npos) << m;
    EXPECT_NE(m.find("amplifier_order"), std::string::npos) << m;
  }
  o.fixed = identification::parse_set_rig_keys("command_path.latency_s=0.01");
  EXPECT_THROW(o.validate(), std::invalid_argument);  // held and free
}

TEST(TwinFit, OptionsAreChecked) {
  TwinFitOptions o;
  o.targets_file = "t.toml";
  EXPECT_THROW(o.validate(), std::invalid_argument);  // no free key
  o.free = identification::parse_free_rig_keys("command_path.latency_s=0:0.01");
  EXPECT_NO_THROW(o.validate());
  o.global_evaluations = 0, o.local_evaluations = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.global_evaluations = 1, o.seeds = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  // A setup key that is not a rig key names itself and the known keys of its table.
  o.seeds = 1;
  o.base_rig = kSource + "/data/rig/reference.toml";
  try {
    identification::resolve_free_rig_keys(
        o.base_rig, identification::parse_free_rig_keys("setups.wedge.sensor.z.l_of=5:20"));
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--free setups.wedge.sensor.z.l_of: not a key"), std::string::npos) << m;
    EXPECT_NE(m.find("sensor.z.l_ofs_mm"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace ipamacs::experiments
