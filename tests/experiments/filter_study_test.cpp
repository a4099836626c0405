// The filter study's simulation against the step metrics recomputed from the traces it
// returns, and its filter names (the linearised loop: tests/tuning/loop_analysis_test.cpp).
#include "experiments/filter_study.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
