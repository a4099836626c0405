// The filter study's simulation against the step metrics recomputed from the traces it
// returns, and its filter names (the linearised loop: tests/tuning/loop_analysis_test.cpp).
#include "experiments/filter_study.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ipamacs::experiments {
namespace {

TEST(FilterStudy, SimulationMetricsComeFromItsTraces) {
  FilterStudyOptions o;
  o.rig_file = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/reference.toml";
  o.calibration_file = std::string(IPAMACS_SOURCE_DIR) + "/data/calibration/reference.calib";
  o.step_s = 4.0;
  o.seeds = 1;
  const FilterStudySummary s = run_filter_study(o);
  ASSERT_EQ(s.results.size(), 2u);  // mean 10 and lowpass 10 Hz, published gains
  for (const FilterCaseResult& r : s.results) {
    ASSERT_EQ(r.t_s.size(), 350u) << r.smoothing.text();  // 3 s + 4 s at 50 Hz
    EXPECT_EQ(r.aborted_runs, 0);
    // Overshoot by hand from the noise-free trace: max over t ≥ 3 s of (y − 1)/0.8.
    double peak = -1e9;
    for (std::size_t k = 0; k < r.t_s.size(); ++k) {
      if (r.t_s[k] >= 3.0 - 1e-9) peak = std::max(peak, r.clean_mn[k] - 1.0);
    }
    EXPECT_NEAR(r.clean.overshoot_pct, std::max(0.0, peak) / 0.8 * 100.0, 1e-9);
    // The linear model follows the simulation once the step's first periods are past (they
    // differ there: the 200 mm/s² profile ramp cannot deliver the derivative kick's velocity
    // within one period). Measured: ≤ 0.012 mN after 0.3 s; 0.02 mN is 2.5 % of the step.
    for (std::size_t k = 0; k < r.t_s.size(); ++k) {
      if (r.t_s[k] >= 3.3) {
        EXPECT_NEAR(r.linear_mn[k], r.clean_mn[k], 0.02) << r.smoothing.text() << " t " << r.t_s[k];
      }
    }
  }
  EXPECT_NE(s.table_markdown().find("lowpass 10 Hz"), std::string::npos);
}

// A short study (no noisy seeds, 1 s after the step): its plant and the linear figures.
FilterStudySummary short_study(const std::string& rig, FilterStudyOptions o = {}) {
  o.rig_file = rig;
  o.calibration_file = std::string(IPAMACS_SOURCE_DIR) + "/data/calibration/reference.calib";
  o.step_s = 1.0;
  o.seeds = 0;
  return run_filter_study(o);
}

TEST(FilterStudy, CommandDelayAndAmplifierComeFromTheRigOrTheOverrides) {
  const std::string reference = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/reference.toml";
  // The reference rig: no latency, no amplifier, no host latency: today's loop, and the grid's
  // first column is the case's own analysis.
  const FilterStudySummary a = short_study(reference);
  EXPECT_EQ(a.plant.command_delay_s, 0.0);
  EXPECT_EQ(a.plant.amplifier_cutoff_hz, 0.0);
  EXPECT_EQ(a.plant.sample_age_s, 0.0);
  EXPECT_EQ(a.grid_amplifier.amplifier_cutoff_hz, 5.0);  // the grid's default
  for (const FilterCaseResult& r : a.results) {
    ASSERT_EQ(r.margin_grid.size(), 8u);
    EXPECT_EQ(r.margin_grid[0].phase_margin_deg, r.linear.phase_margin_deg);
  }
  // A rig with latency 30 ms + jitter 4 ms, an amplifier (8 Hz, order 3) and a host latency
  // of 2.5 ms: D = 30 + 4/2 ms, the amplifier as given, the sample age 3 ms (the DAQ's 1 ms
  // grid at or above 2.5 ms).
  const std::string overlay = ::testing::TempDir() + "filter_study_rig.toml";
  {
    std::ofstream f(overlay);
    f << "[rig]\nbase = \"" << reference << "\"\n[command_path]\nlatency_s = 0.03\n"
      << "jitter_s = 0.004\n[sensor]\nhost_latency_s = 0.0025\n[sensor.z]\n"
      << "amplifier_cutoff_hz = 8.0\namplifier_order = 3\n";
  }
  const FilterStudySummary b = short_study(overlay);
  EXPECT_NEAR(b.plant.command_delay_s, 0.032, 1e-15);
  EXPECT_EQ(b.plant.amplifier_cutoff_hz, 8.0);
  EXPECT_EQ(b.plant.amplifier_order, 3);
  EXPECT_NEAR(b.plant.sample_age_s, 0.003, 1e-15);
  EXPECT_EQ(b.grid_amplifier.amplifier_cutoff_hz, 8.0);  // the study's own
  const controller::ForcePidGains published = published_gains_set().gains.gains[2];
  for (const FilterCaseResult& r : b.results) {
    const LinearLoop want =
        tuning::analyse_linear_loop(published, r.smoothing, 0.02, 0.02, 0.001, b.plant);
    EXPECT_EQ(r.linear.phase_margin_deg, want.phase_margin_deg) << r.smoothing.text();
    // Grid: amplifier off at 1.5 periods, no jitter term, the sample age kept.
    const LinearLoop off15 = tuning::analyse_linear_loop(published, r.smoothing, 0.02, 0.02, 0.001,
                                                         {0.03, 0.0, 3, 0.003});
    EXPECT_EQ(r.margin_grid[2].phase_margin_deg, off15.phase_margin_deg);
  }
  // The overrides replace the rig's latency (in periods, fractions allowed; jitter stays) and
  // amplifier.
  FilterStudyOptions o;
  o.command_delay_periods = 1.5;
  o.amplifier_cutoff_hz = 0.0;
  const FilterStudySummary c = short_study(overlay, o);
  EXPECT_NEAR(c.plant.command_delay_s, 0.03 + 0.002, 1e-15);
  EXPECT_EQ(c.plant.amplifier_cutoff_hz, 0.0);
  EXPECT_EQ(c.grid_amplifier.amplifier_cutoff_hz, 5.0);
  EXPECT_NE(c.report().find("--command-delay"), std::string::npos);
  o.command_delay_periods = 9.0;
  EXPECT_THROW(short_study(reference, o), std::invalid_argument);
}

TEST(FilterStudy, BadFilterNamesGetClearErrors) {
  auto error_of = [](const std::string& text) {
    try {
      parse_smoothing_case(text, 10, 10.0);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("butterworth").find("filter 'butterworth': expected mean, median, lowpass"),
            std::string::npos);
  EXPECT_NE(error_of("mean:5").find("only lowpass takes a cut-off"), std::string::npos);
  EXPECT_NE(error_of("lowpass:-3").find("lowpass:<Hz>"), std::string::npos);
  EXPECT_EQ(parse_smoothing_case("lowpass:2.5", 10, 10.0).cutoff_hz, 2.5);
  EXPECT_EQ(parse_smoothing_case("lowpass", 10, 7.0).cutoff_hz, 7.0);
}

}  // namespace
}  // namespace ipamacs::experiments
