// experiment reproduce (docs/protocols.md#reproduce): the verdict rule and the ringing count on
// hand-made numbers, the published-file errors, and a small subset run on reference.toml
// against the protocols run directly.
#include "experiments/reproduce.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "experiments/tracking_study.h"

namespace ipamacs::experiments {
namespace {

const std::string kSource = IPAMACS_SOURCE_DIR;

TEST(Reproduce, VerdictRuleOnHandMadeNumbers) {
  using T = Tolerance;
  // R² [0.99, 0.995]: the unexplained variance band is [(1 − 0.995)/2, 2·(1 − 0.99)] =
  // [0.0025, 0.02] of 1 − R².
  const PublishedValue r2{0.99, 0.995};
  EXPECT_EQ(verdict(T::kUnexplainedVariance, r2, 0.992, 0.993), "within");
  EXPECT_EQ(verdict(T::kUnexplainedVariance, r2, 0.985, 0.991), "within");  // overlaps
  EXPECT_EQ(verdict(T::kUnexplainedVariance, r2, 0.9970, 0.9972), "within tolerance");
  EXPECT_EQ(verdict(T::kUnexplainedVariance, r2, 0.979, 0.981), "within tolerance");
  EXPECT_EQ(verdict(T::kUnexplainedVariance, r2, 0.999, 0.999), "not");  // 0.001 < 0.0025
  EXPECT_EQ(verdict(T::kUnexplainedVariance, r2, 0.97, 0.975), "not");   // 0.025 > 0.02
  // Relative ±25 % around a single number 1.0: [0.75, 1.25].
  const PublishedValue one{1.0, 1.0};
  EXPECT_EQ(verdict(T::kRelative, one, 0.9, 1.1), "within");
  EXPECT_EQ(verdict(T::kRelative, one, 1.2, 1.3), "within tolerance");
  EXPECT_EQ(verdict(T::kRelative, one, 0.7, 0.76), "within tolerance");
  EXPECT_EQ(verdict(T::kRelative, one, 1.26, 1.3), "not");
  EXPECT_EQ(verdict(T::kRelative, one, NAN, NAN), "not");  // never reached
  // Counts: no band; binary: equal or not.
  EXPECT_EQ(verdict(T::kExact, {2, 2}, 1, 1), "not");
  EXPECT_EQ(verdict(T::kExact, {2, 2}, 1, 3), "within");
  EXPECT_EQ(verdict(T::kBinary, {1, 1}, 1, 1), "equal");
  EXPECT_EQ(verdict(T::kBinary, {1, 1}, 0, 1), "not");
  EXPECT_EQ(verdict(T::kBinary, {0, 0}, 1, 1), "not");
}

std::vector<double> damped_step(double alpha, double omega) {
  // y(t) = 1 − 0.8·e^(−αt)·cos(ωt), 0.2 → 1, sampled at 1 ms to 20 s.
  std::vector<double> y;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k * 1e-3;
    y.push_back(1.0 - 0.8 * std::exp(-alpha * t) * std::cos(omega * t));
  }
  return y;
}

TEST(Reproduce, RingingExtremaOfDampedSteps) {
  // The extrema of e^(−αt)·cos(ωt) lie at t_k = (kπ − atan(α/ω))/ω, deviation
  // 0.8·e^(−α t_k)·cos(atan(α/ω)); the band is 5 % of the 0.8 step = 0.04.
  // α = 0.3, ω = 2: deviation > 0.04 while t_k < 9.947 s, i.e. k ≤ 6 (6π < 20.04 < 7π).
  EXPECT_EQ(ringing_extrema(damped_step(0.3, 2.0), 0.2, 1.0), 6);
  // α = ω = 2: the first extremum deviates 0.8·e^(−2.356)·0.707 = 0.054, the second 0.0023.
  EXPECT_EQ(ringing_extrema(damped_step(2.0, 2.0), 0.2, 1.0), 1);
  // Critically damped 1 − 0.8(1 + t)e^(−t) never reaches 1: no crossing, 0.
  std::vector<double> y;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k * 1e-3;
    y.push_back(1.0 - 0.8 * (1 + t) * std::exp(-t));
  }
  EXPECT_EQ(ringing_extrema(y, 0.2, 1.0), 0);
  // A plateau at an extremum counts once.
  EXPECT_EQ(ringing_extrema({0.2, 1.2, 1.2, 1.2, 0.8, 1.0, 1.0}, 0.2, 1.0), 2);
}

TEST(Reproduce, RegistryIdsAreUniqueAndCoverThePublishedFile) {
  std::set<std::string> ids;
  for (const MetricDef& d : metric_registry()) {
    EXPECT_TRUE(ids.insert(d.id).second) << d.id;
    EXPECT_FALSE(d.definition.empty()) << d.id;
  }
  EXPECT_EQ(metric_registry().front().id, "tracking.sawtooth_abs.c.r2");
  for (const char* id : {"tracking.sawtooth_formula.nc.r2", "wedge.0.2mN.reach_s",
                         "wedge.1mN.v5.g0.5.offset_pct", "filter.lowpass10.oscillates",
                         "camera.lag_s", "noise.z.mean10.sigma_mn", "tg.0.1hz.r2_free_run"}) {
    EXPECT_EQ(ids.count(id), 1u) << id;
  }
  const auto p = load_published(kSource + "/data/published/thesis_2008.toml");
  EXPECT_EQ(p.size(), 21u);  // 8 tracking, 5 reach, 5 offsets, 2 filter, the camera lag
  EXPECT_DOUBLE_EQ(p.at("filter.lowpass10.oscillates").low, 1.0);
  EXPECT_DOUBLE_EQ(p.at("filter.mean10.oscillates").high, 0.0);
  EXPECT_DOUBLE_EQ(p.at("tracking.sine3.nc.r2").low, 0.1935);
  EXPECT_DOUBLE_EQ(p.at("tracking.sine3.nc.r2").high, 0.4780);
  EXPECT_DOUBLE_EQ(p.at("wedge.1mN.reach_s").low, 1.0);
  EXPECT_DOUBLE_EQ(p.at("wedge.1mN.reach_s").high, 1.0);
}

std::string error_of(const std::string& text) {
  try {
    parse_published(text, "bad.toml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Reproduce, PublishedFileErrorsSayWhere) {
  const std::string unknown =
      error_of("\"camera.lag_s\" = 0.032\n\n\"tracking.sine9.c.r2\" = 0.5\n");
  EXPECT_NE(unknown.find("bad.toml:3:"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("unknown metric id 'tracking.sine9.c.r2'"), std::string::npos);
  EXPECT_NE(unknown.find("known ids: tracking.sawtooth_abs.c.r2,"), std::string::npos);
  EXPECT_NE(unknown.find("camera.lag_s"), std::string::npos);
  const std::string reversed = error_of("\"camera.lag_s\" = [0.04, 0.03]\n");
  EXPECT_NE(reversed.find("bad.toml:1:"), std::string::npos) << reversed;
  EXPECT_NE(reversed.find("low > high"), std::string::npos) << reversed;
  EXPECT_NE(error_of("\"camera.lag_s\" = \"fast\"\n").find("expected a finite number"),
            std::string::npos);
  EXPECT_NE(error_of("\"camera.lag_s\" = [1, 2, 3]\n").find("expected a number or [low, high]"),
            std::string::npos);
  EXPECT_NE(
      error_of("camera.lag_s = 0.032\n").find("unknown metric id 'camera'; quote a dotted id"),
      std::string::npos);
  EXPECT_EQ(error_of("\"camera.lag_s\" = [0.03, 0.04]\n"), "");
}

TEST(Reproduce, SubsetOnReferenceRig) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ipamacs_reproduce_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  ReproduceOptions o;
  o.rig_file = kSource + "/data/rig/reference.toml";
  o.calibration_file = kSource + "/data/calibration/reference.calib";
  o.published_file = kSource + "/data/published/thesis_2008.toml";
  o.out_dir = dir.string();
  o.seeds = 2;
  o.only = {"tracking.sine1", "camera"};
  const ReproduceReport r = run_reproduce(o);
  ASSERT_EQ(r.results.size(), 3u);
  EXPECT_EQ(r.results[0].def.id, "tracking.sine1.c.r2");
  EXPECT_EQ(r.results[1].def.id, "tracking.sine1.nc.r2");
  EXPECT_EQ(r.results[2].def.id, "camera.lag_s");
  for (const MetricResult& m : r.results) {
    ASSERT_EQ(m.values.size(), 2u) << m.def.id;
    ASSERT_TRUE(m.published) << m.def.id;
    EXPECT_LE(m.min, m.mean);
    EXPECT_LE(m.mean, m.max);
    EXPECT_EQ(m.verdict, verdict(m.def.tolerance, *m.published, m.min, m.max));
  }
  // reference.toml's environment is free and its seed 1: the seed-1 overlay is the same rig,
  // so the R² is the tracking study's on reference.toml, bit for bit.
  const TrackingCase direct =
      run_tracking_case(o.rig_file, o.calibration_file, 0, "sine1", 50, true, true);
  EXPECT_EQ(r.results[0].values[0], direct.r2);
  // The camera lag: the command waits for [camera] motion_lag_s = 0.032 s and acts at the next
  // servo cycle (≤ 409.6 µs later); the cruise fit's intercept carries the encoder's count
  // quantisation (a count over 0.1 mm/s, averaged over 60 rows): ±1 ms.
  EXPECT_NEAR(r.results[2].mean, 0.032 + 0.0002, 0.001);
  r.write_files(o.out_dir, "# ipamacs: test\n# command: ipamacs experiment reproduce --seeds 1\n");
  std::ifstream csv(dir / "report.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "# ipamacs: test");  // the metadata header first, as in every result
  std::getline(csv, header);
  std::getline(csv, header);
  EXPECT_EQ(header, "metric,published_low,published_high,simulated,verdict,mean,min,max,seeds");
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 8) << line;
  }
  EXPECT_EQ(rows, 3);
  std::ifstream rig(dir / "rigs" / "free_seed2.toml");
  std::stringstream text;
  text << rig.rdbuf();
  EXPECT_NE(text.str().find("base = \"" + o.rig_file + "\""), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("seed = 2"), std::string::npos);
  std::ifstream md(dir / "report.md");
  std::string md_first, md_second, md_third;
  std::getline(md, md_first);
  std::getline(md, md_second);
  std::getline(md, md_third);
  EXPECT_EQ(md_first, "<!--");  // in Markdown the header is a comment: the table renders as before
  EXPECT_EQ(md_second, "ipamacs: test");
  EXPECT_EQ(md_third, "command: ipamacs experiment reproduce - -seeds 1");
  std::filesystem::remove_all(dir);
}

TEST(Reproduce, CalibrationReadsTheWeightsBack) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("ipamacs_reproduce_cal_" + std::to_string(::getpid()));
  ReproduceOptions o;
  o.rig_file = kSource + "/data/rig/reference.toml";
  o.calibration_file = kSource + "/data/calibration/reference.calib";
  o.data_dir = kSource + "/data";
  o.out_dir = dir.string();
  o.seeds = 1;
  o.only = {"calibration"};
  const ReproduceReport r = run_reproduce(o);
  ASSERT_EQ(r.results.size(), 5u);  // 43, 51, 66, 100, 168 mg
  EXPECT_EQ(r.results[0].def.id, "calibration.43mg.error_pct");
  for (const MetricResult& m : r.results) {
    // The simulated sensor is the calibrated model itself, so a weight reads back to m·g up
    // to the noise of its 10 s windows: the raw normal-force noise (≈ 0.025 mN) over ~500
    // samples, ≈ 0.001 mN, 0.25 % of the lightest weight's 0.42 mN; 1 % is four of those.
    EXPECT_LT(std::fabs(m.mean), 1.0) << m.def.id;
    EXPECT_FALSE(m.published);
  }
  std::filesystem::remove_all(dir);
}

TEST(Reproduce, OptionsAreChecked) {
  ReproduceOptions o;
  o.only = {"trackin"};
  EXPECT_NO_THROW(o.validate());  // a prefix
  o.only = {"wedge.3mN"};
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.only = {};
  o.seeds = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::experiments
