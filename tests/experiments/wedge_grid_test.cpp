// The wedge grid (docs/protocols.md#wedge) against what it must be: the committed one-run pattern,
// all 25 runs finite, metrics recomputed by hand from a written log, the sliding offset of the
// PI force loop in closed form, and clear errors for bad input.
#include "experiments/wedge_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/expression.h"
#include "controller/force_pid.h"
#include "controller/pattern_file.h"

namespace ipamacs::experiments {
namespace {

constexpr double kPi = 3.14159265358979323846;

WedgeGridOptions reference_options() {
  WedgeGridOptions o;
  o.rig_file = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/wedge.toml";
  o.calibration_file = std::string(IPAMACS_SOURCE_DIR) + "/data/calibration/reference.calib";
  return o;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

std::filesystem::path temp_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / ("ipamacs_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

TEST(WedgeGrid, OneMilliNewtonRunIsTheCommittedPattern) {
  // data/patterns/wedge_force_feedback.txt is the grid's 1 mN, 0.25 mm/s run: same entries,
  // durations, camera rates and modes, and the same expressions (compared by value).
  const WedgeGridOptions o = reference_options();
  const controller::PatternFile file = controller::load_pattern_file(
      std::string(IPAMACS_SOURCE_DIR) + "/data/patterns/wedge_force_feedback.txt");
  const controller::PatternFile made =
      controller::parse_pattern_file(wedge_pattern(o, 1.0, 0.25), "generated");
  ASSERT_EQ(made.patterns.size(), file.patterns.size());
  for (std::size_t k = 0; k < made.patterns.size(); ++k) {
    const controller::Pattern& a = made.patterns[k];
    const controller::Pattern& b = file.patterns[k];
    EXPECT_EQ(a.duration_ms, b.duration_ms) << k;
    EXPECT_EQ(a.video_rate_hz, b.video_rate_hz) << k;
    for (int axis = 0; axis < 3; ++axis) {
      ASSERT_EQ(a.axes[axis].kind, b.axes[axis].kind) << k << " axis " << axis;
      const controller::Expression ea(a.axes[axis].expression), eb(b.axes[axis].expression);
      for (double t : {0.0, 0.5, 1.3, 2.0}) EXPECT_EQ(ea(t), eb(t)) << k << " axis " << axis;
    }
  }
  EXPECT_EQ(wedge_run_name(1.0, 0.25), "wedge_1mN_0.25mm_s");
  EXPECT_EQ(wedge_run_name(10.0, 0.01), "wedge_10mN_0.01mm_s");
}

// The published grid: 25 runs, every number finite, nothing clipped or aborted.
class PublishedGrid : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    summary_ = new WedgeGridSummary(run_wedge_grid(reference_options()));
  }
  static void TearDownTestSuite() {
    delete summary_;
    summary_ = nullptr;
  }
  static WedgeGridSummary* summary_;
};
WedgeGridSummary* PublishedGrid::summary_ = nullptr;

TEST_F(PublishedGrid, AllTwentyFiveRowsAreFinite) {
  const WedgeGridSummary& s = *summary_;
  ASSERT_EQ(s.runs.size(), 25u);
  for (const WedgeRun& r : s.runs) {
    EXPECT_FALSE(r.summary.aborted) << r.name << ": " << r.summary.stop_reason;
    EXPECT_EQ(r.summary.patterns_run, 4) << r.name;
    EXPECT_EQ(r.summary.periods, 600) << r.name;  // 12 s at 50 Hz
    EXPECT_EQ(r.log.size(), 600u) << r.name;
    EXPECT_TRUE(r.metrics.finite()) << r.name;
    // 10 mm of X at 5 mm/s stays inside ±12.5 mm: no clip at a travel or velocity limit.
    EXPECT_EQ(r.summary.limit_events, 0) << r.name << ": " << r.summary.first_limit_what;
    EXPECT_GT(r.metrics.time_to_reach_s, 0.5) << r.name;  // 7 mm at ≤ 10 mm/s takes ≥ 0.7 s
    EXPECT_LT(r.metrics.time_to_reach_s, 7.0) << r.name;
  }
  // The hold is the same run for every velocity (same pattern up to 7 s, seed and rig).
  for (std::size_t f = 0; f < 5; ++f) {
    for (std::size_t v = 1; v < 5; ++v) {
      EXPECT_EQ(s.run(0, f, v).metrics.time_to_reach_s, s.run(0, f, 0).metrics.time_to_reach_s);
      EXPECT_EQ(s.run(0, f, v).metrics.overshoot_pct, s.run(0, f, 0).metrics.overshoot_pct);
    }
  }
  // Tables: a header, an alignment row and 25 rows; the CSV a header and 25 lines.
  std::istringstream md(s.table_markdown()), csv(s.table_csv());
  std::string line;
  int md_rows = 0, csv_rows = 0;
  while (std::getline(md, line)) md_rows += line.rfind("| ", 0) == 0 ? 1 : 0;
  while (std::getline(csv, line)) ++csv_rows;
  EXPECT_EQ(md_rows, 26);
  EXPECT_EQ(csv_rows, 26);
}

// Sliding up the 5° wedge at v raises the surface at v_z = v·tan 5°; the loop (Z velocity
// from the force PID, force rate k·v_z) is, continuous and linear, type 2:
//   e'' + a·e' + (a/Tᵢ)·e = k·v_z''… so for a ramp starting at 0 the error is
//   e(t) = k·v_z/(p₂ − p₁)·(e^(−p₁t) − e^(−p₂t)),   p₁,₂ roots of s² + a·s + a/Tᵢ,
// with a = G/T₀ (k cancels against the controller's 1/k) and Tᵢ = Ti·T₀ [s]. Its mean over
// [0.5 s, 2 s) is the grid's "offset up". The sampled loop lags this by about one period
// and the wedge's friction (µ = 0.1) tilts the measured normal force by ±µ·sin 5°·F, so the
// simulated offset may differ by up to 10 % from it (measured: 4.6 %).
double closed_form_offset_pct(double g, double ti, double force_mn, double v_mm_s) {
  // k_F at the lever arm of Y = 0 (27 mm) of the reference calibration, ≈ 3.30 mN/mm.
  const controller::ChannelCoefficients z =
      *controller::load_calibration_file(std::string(IPAMACS_SOURCE_DIR) +
                                         "/data/calibration/reference.calib")
           .z;
  const double T0 = 0.02, k = z.stiffness_mn_per_mm(z.lever_arm_mm(0.0));
  const double a = g / T0, b = a / (ti * T0);
  const double root = std::sqrt(a * a - 4.0 * b);
  const double p1 = 0.5 * (a - root), p2 = 0.5 * (a + root);
  const double rate = k * v_mm_s * std::tan(5.0 * kPi / 180.0);
  auto integral = [](double p, double t0, double t1) {
    return (std::exp(-p * t0) - std::exp(-p * t1)) / p;
  };
  const double mean = rate / (p2 - p1) * (integral(p1, 0.5, 2.0) - integral(p2, 0.5, 2.0)) / 1.5;
  return mean / force_mn * 100.0;
}

TEST_F(PublishedGrid, SlidingOffsetFollowsTheTypeTwoLoop) {
  const WedgeGridSummary& s = *summary_;
  for (std::size_t f = 1; f <= 3; ++f) {  // 5, 1, 0.5 mN at 5 mm/s (0.2 mN: noise 9 %)
    const WedgeRun& r = s.run(0, f, 4);
    const double want = closed_form_offset_pct(0.3555, 107, r.force_mn, 5.0);
    EXPECT_NEAR(r.metrics.offset_up_pct, want, 0.10 * want) << r.name;
    EXPECT_NEAR(-r.metrics.offset_down_pct, want, 0.10 * want) << r.name;
  }
  // Linear in v: 5 mm/s against 1 mm/s at 1 mN (the hold's noise mean, ±0.05 %, enters
  // both; 10 % of the ratio covers it).
  EXPECT_NEAR(s.run(0, 2, 4).metrics.offset_up_pct / s.run(0, 2, 3).metrics.offset_up_pct, 5.0,
              0.5);
}

// By hand from the written log: the metrics must come out of the 9-column file with a plain
// loop over its rows (the log rounds forces to 1e-6 mN: 2e-4 % of 0.5 mN).
TEST(WedgeGrid, MetricsRecomputedByHandFromTheLog) {
  const WedgeGridOptions o = reference_options();
  const WedgeRun r = run_wedge_case(o, 0, 0.5, 5.0);
  const std::filesystem::path dir = temp_dir("wedge_grid_hand");
  const std::string path = (dir / "run.tsv").string();
  r.write_log(path);

  std::ifstream in(path);
  std::string line;
  std::vector<double> t, f;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    double c[9];
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf %lf %lf %lf", &c[0], &c[1], &c[2],
                          &c[3], &c[4], &c[5], &c[6], &c[7], &c[8]),
              9);
    t.push_back(c[0]);
    f.push_back(-c[6]);  // normal force, pressing positive
  }
  ASSERT_EQ(t.size(), 600u);
  const double ref = 0.5;
  double reach = -1.0, peak = -1e9, up = 0.0, down = 0.0, hold = 0.0;
  int n_up = 0, n_down = 0, n_hold = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    // Rows are at k·20 ms; the phases by row index: hold 0…349, up 350…449, down 450…549.
    if (k < 350) {
      if (reach < 0.0 && f[k] >= 0.98 * ref) reach = t[k];
      peak = std::max(peak, f[k]);
      if (k >= 300) {
        hold += f[k];
        ++n_hold;
      }
    } else if (k >= 375 && k < 450) {  // after the 0.5 s transient
      up += f[k];
      ++n_up;
    } else if (k >= 475 && k < 550) {
      down += f[k];
      ++n_down;
    }
  }
  ASSERT_EQ(n_up, 75);
  ASSERT_EQ(n_down, 75);
  const double tol_pct = 2e-6 / ref * 100.0;
  EXPECT_DOUBLE_EQ(r.metrics.time_to_reach_s, reach);
  EXPECT_NEAR(r.metrics.overshoot_pct, (peak - ref) / ref * 100.0, tol_pct);
  EXPECT_NEAR(r.metrics.hold_offset_pct, (hold / n_hold - ref) / ref * 100.0, tol_pct);
  EXPECT_NEAR(r.metrics.offset_up_pct, (up / n_up - ref) / ref * 100.0, tol_pct);
  EXPECT_NEAR(r.metrics.offset_down_pct, (down / n_down - ref) / ref * 100.0, tol_pct);
  // Sliding up presses harder, down less (the surface rises, then falls away).
  EXPECT_GT(r.metrics.offset_up_pct, 1.0);
  EXPECT_LT(r.metrics.offset_down_pct, -1.0);
  // The noise-free force overshoots too: the overshoot is the loop's, not the noise's.
  EXPECT_GT(r.true_overshoot_pct, 0.5 * r.metrics.overshoot_pct);
  std::filesystem::remove_all(dir);
}

TEST(WedgeGrid, ParallelRunsEqualSerialRuns) {
  WedgeGridOptions o = reference_options();
  o.forces_mn = {5, 0.5};
  o.velocities_mm_s = {0.05, 1};
  o.threads = 1;
  const WedgeGridSummary serial = run_wedge_grid(o);
  o.threads = 2;
  const WedgeGridSummary parallel = run_wedge_grid(o);
  ASSERT_EQ(serial.runs.size(), 4u);
  ASSERT_EQ(parallel.runs.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(serial.runs[k].name, parallel.runs[k].name);
    EXPECT_EQ(serial.runs[k].metrics.offset_up_pct, parallel.runs[k].metrics.offset_up_pct);
    EXPECT_EQ(serial.runs[k].metrics.overshoot_pct, parallel.runs[k].metrics.overshoot_pct);
    ASSERT_EQ(serial.runs[k].log.size(), parallel.runs[k].log.size());
    EXPECT_EQ(serial.runs[k].log.back().force_mn[1], parallel.runs[k].log.back().force_mn[1]);
  }
}

TEST(WedgeGrid, GainsSetsAreColumnsAndHigherGainLowersTheOffset) {
  // G = 0.5 instead of 0.3555: the offset shrinks as the closed form says (about 1/G).
  const std::filesystem::path dir = temp_dir("wedge_grid_gains");
  const std::string file = (dir / "g05.toml").string();
  std::ofstream(file) << "[z]\ng = 0.5\nti = 107\ntd = 0.01983\n";
  WedgeGridOptions o = reference_options();
  o.gains_sets.push_back(load_gains_set("high=" + file));
  o.forces_mn = {1};
  o.velocities_mm_s = {5};
  const WedgeGridSummary s = run_wedge_grid(o);
  ASSERT_EQ(s.runs.size(), 2u);
  EXPECT_EQ(s.options.gains_sets[1].label, "high");
  EXPECT_NE(s.table_markdown().find("reach [s] (high)"), std::string::npos);
  const double published = s.run(0, 0, 0).metrics.offset_up_pct;
  const double high = s.run(1, 0, 0).metrics.offset_up_pct;
  EXPECT_NEAR(high, closed_form_offset_pct(0.5, 107, 1.0, 5.0),
              0.10 * closed_form_offset_pct(0.5, 107, 1.0, 5.0));
  EXPECT_LT(high, 0.8 * published);
  // The files a user re-runs: the pattern once, a log per gains set, traces, tables.
  s.write_files((dir / "out").string());
  for (const char* f :
       {"wedge_1mN_5mm_s.txt", "published/wedge_1mN_5mm_s.tsv", "high/wedge_1mN_5mm_s.tsv",
        "high/trace_1mN.tsv", "wedge_grid.md", "wedge_grid.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  }
  std::filesystem::remove_all(dir);
}

TEST(WedgeGrid, BadInputsGetClearErrors) {
  const std::filesystem::path dir = temp_dir("wedge_grid_bad");
  const std::string bad = (dir / "bad.toml").string();
  std::ofstream(bad) << "[z]\ng = -1\n";
  EXPECT_NE(error_of([&] { load_gains_set(bad); }).find("bad.toml:2:"), std::string::npos)
      << error_of([&] { load_gains_set(bad); });
  EXPECT_NE(error_of([&] { load_gains_set((dir / "missing.toml").string()); }).find("missing.toml"),
            std::string::npos);

  WedgeGridOptions o = reference_options();
  o.gains_sets.push_back(published_gains_set());
  EXPECT_NE(error_of([&] { o.validate(); }).find("two gains sets are labelled 'published'"),
            std::string::npos);
  o = reference_options();
  o.forces_mn = {1, -0.5};
  EXPECT_NE(error_of([&] { o.validate(); }).find("reference force -0.5 mN"), std::string::npos);
  o = reference_options();
  o.transient_s = 2.0;
  EXPECT_NE(error_of([&] { o.validate(); }).find("transient"), std::string::npos);
  o = reference_options();
  o.hold_s = 7.01;  // not whole periods of 20 ms
  EXPECT_NE(error_of([&] { o.validate(); }).find("hold time 7.01 s"), std::string::npos);
  // 10 mm/s for 2 s is 20 mm of X: outside the ±12.5 mm travel, refused before any run.
  o = reference_options();
  o.forces_mn = {1};
  o.velocities_mm_s = {10};
  const std::string travel = error_of([&] { run_wedge_grid(o); });
  EXPECT_NE(travel.find("wedge_1mN_10mm_s.txt:"), std::string::npos) << travel;
  EXPECT_NE(travel.find("outside the travel"), std::string::npos) << travel;
  // An unknown smoothing name is the controller's parse error.
  EXPECT_NE(error_of([] { controller::parse_smoothing_kind("butterworth"); }).find("butterworth"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ipamacs::experiments
