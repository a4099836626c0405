// Segmentation of the calibration logs on hand-made tables: holds, the tare interpolated
// between the unloaded windows around a loaded one, and the step quotients of a spring series
// (every expected value computed by hand from the rows below).
#include "identification/calibration_segmentation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace ipamacs::identification {
namespace {

// A 9-column log (docs/file_formats.md#log names) with rows every 0.1 s; only time, Y, Z and the
// voltages are filled (voltage X = −U, voltage Z = U).
class RowLog {
 public:
  explicit RowLog(std::string source) {
    t_.source = std::move(source);
    t_.names = {"time_s",     "camera",     "x_mm",        "y_mm",       "z_mm",
                "force_x_mn", "force_z_mn", "voltage_x_v", "voltage_z_v"};
    t_.columns.resize(9);
  }
  // n rows at (y, z) reading u.
  RowLog& rows(int n, double y, double z, double u) {
    for (int k = 0; k < n; ++k) {
      const double v[9] = {0.1 * static_cast<double>(n_++), 0, 0, y, z, 0, 0, -u, u};
      for (int c = 0; c < 9; ++c) t_.columns[c].push_back(v[c]);
    }
    return *this;
  }
  const LogTable& table() const { return t_; }

 private:
  LogTable t_;
  int n_ = 0;
};

SensorCalibrationOptions still_options() {
  SensorCalibrationOptions o;
  o.settle_s = o.tare_settle_s = o.deflection_settle_s = o.end_margin_s = 0.0;
  o.min_hold_s = 0.5;
  o.min_window_s = 0.5;
  return o;
}

TEST(FindHolds, RunsOfStillRowsLongEnough) {
  // t every 0.1 s: still for 1.0 s, a 3-row move, still for 0.3 s (too short), still 0.6 s.
  std::vector<double> t, z;
  auto add = [&](double v, int n) {
    for (int k = 0; k < n; ++k) {
      t.push_back(0.1 * static_cast<double>(t.size()));
      z.push_back(v);
    }
  };
  add(0.0, 11);
  z.push_back(0.1), z.push_back(0.2), z.push_back(0.3);
  for (int k = 0; k < 3; ++k) t.push_back(0.1 * static_cast<double>(t.size()));
  add(0.4, 4);
  add(0.5, 7);
  const std::vector<Hold> h = find_holds(t, z, nullptr, 0.002, 0.5);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].begin, 0u);
  EXPECT_EQ(h[0].end, 11u);
  EXPECT_EQ(h[1].begin, 18u);
  EXPECT_EQ(h[1].end, 25u);
}

TEST(SegmentWeightLog, LoadedWindowIsTaredBetweenTheUnloadedOnes) {
  // Unloaded 0.010 V over t = 0 … 1.0 s, the weight carried (Z = 1) at 0.515 V over
  // 1.2 … 2.2 s, unloaded 0.020 V over 2.4 … 3.4 s. Window middles 0.5, 1.7, 2.9 s: the tare
  // at 1.7 s is 0.010 + (0.020 − 0.010)·(1.2/2.4) = 0.015 V.
  RowLog log("w.tsv");
  log.rows(11, 0, 0, 0.010).rows(1, 0, 0.5, 0.1).rows(11, 0, 1, 0.515).rows(1, 0, 0.5, 0.1);
  log.rows(11, 0, 0, 0.020);
  const WeightWindows w = segment_weight_log(log.table(), still_options());
  ASSERT_EQ(w.windows.size(), 3u);
  ASSERT_EQ(w.loaded.size(), 1u);
  EXPECT_EQ(w.loaded[0], 1u);
  ASSERT_EQ(w.tare.size(), 1u);
  EXPECT_NEAR(w.tare[0], 0.015, 1e-12);
  const PlateauWindow& loaded = w.windows[1];
  EXPECT_EQ(loaded.role, WindowRole::kLoaded);
  EXPECT_EQ(w.windows[0].role, WindowRole::kUnloaded);
  EXPECT_NEAR(loaded.volts, 0.515, 1e-12);
  EXPECT_EQ(loaded.rows, 11u);
  EXPECT_NEAR(loaded.start_s, 1.2, 1e-12);
  EXPECT_NEAR(loaded.end_s, 2.2, 1e-12);
  EXPECT_NEAR(loaded.z_mm, 1.0, 1e-12);
  EXPECT_EQ(loaded.log, "w.tsv");
}

TEST(SegmentWeightLog, AllHoldsAtOneHeightIsNoPickUp) {
  RowLog log("flat.tsv");
  log.rows(11, 0, 0, 0.010).rows(1, 1, 0, 0.1).rows(11, 2, 0, 0.010);
  try {
    segment_weight_log(log.table(), still_options());
    FAIL() << "no error";
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("flat.tsv: every hold is at Z = 0.0000 mm: no pick-up"),
              std::string::npos)
        << e.what();
  }
}

TEST(SegmentSpringLog, StepQuotientsOfASeriesAndASingleHoldSkipped) {
  // At Y = 0: d = 0, −0.1, −0.3 mm with U = 0.05, 0.05 − 0.1·0.98, that − 0.2·1.02 V, so the
  // step quotients are 0.98 and 1.02 V/mm, k = 1.0 V/mm, SE = SD/√2 = 0.02828/√2 = 0.02.
  // Then one hold at Y = −2 mm: no step, skipped with a note.
  const double u0 = 0.05, u1 = u0 - 0.1 * 0.98, u2 = u1 - 0.2 * 1.02;
  RowLog log("spring.tsv");
  log.rows(11, 0, -0.5, u0).rows(1, 0, -0.55, 0).rows(11, 0, -0.6, u1).rows(1, 0, -0.7, 0);
  log.rows(11, 0, -0.8, u2).rows(1, -1, -0.65, 0).rows(11, -2, -0.5, u0);
  std::vector<PlateauWindow> windows;
  std::vector<std::string> notes;
  const std::vector<SpringSeries> s =
      segment_spring_log(log.table(), still_options(), windows, notes);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(windows.size(), 3u);
  ASSERT_EQ(s[0].d_mm.size(), 3u);
  EXPECT_NEAR(s[0].d_mm[1], -0.1, 1e-12);
  EXPECT_NEAR(s[0].d_mm[2], -0.3, 1e-12);
  ASSERT_EQ(s[0].step_v_per_mm.size(), 2u);
  EXPECT_NEAR(s[0].step_v_per_mm[0], 0.98, 1e-12);
  EXPECT_NEAR(s[0].step_v_per_mm[1], 1.02, 1e-12);
  EXPECT_NEAR(s[0].k_measured_v_per_mm, 1.0, 1e-12);
  EXPECT_NEAR(s[0].k_se_v_per_mm, 0.02, 1e-12);
  EXPECT_EQ(s[0].lever_arm_mm, 0.0);  // applied later by calibrate_sensor
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("a single hold at Y = -2.0000 mm"), std::string::npos) << notes[0];
}

}  // namespace
}  // namespace ipamacs::identification
