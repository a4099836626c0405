#include "controller/run_monitor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/testing/scripted_rig.h"

namespace ipamacs::controller {
namespace {

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

struct Collect final : RunMonitor {
  std::vector<PeriodView> views;
  int ends = 0;
  void period(const PeriodView& v) noexcept override { views.push_back(v); }
  void ended(const RunSummary&) noexcept override { ++ends; }
};

struct Rows final : LogSink {
  std::vector<LogRow> rows;
  void write(const LogRow& r) noexcept override { rows.push_back(r); }
};

// The monitor sees every period once, with the row the log gets and what the log lacks: the
// ideal trajectory (x₀ + f(t) − f(0) on the ideal scripted rig), the force reference g(t),
// the pattern and the modes.
TEST(RunMonitor, SeesEveryPeriodWithItsIdealAndForceReference) {
  hw::testing::ScriptedRig rig;
  ControlOptions o;
  o.tare_s = 0.0;
  ControlProgram program(
      parse_pattern_file("dt=200: fx(t)=0.5*t, fy(t)=abs(0.01), fz(t)=F(-1-t), videoRate=0;\n"
                         "dt=100: fx(t)=0, fy(t)=0, fz(t)=0.2*t, videoRate=0;\n",
                         "monitor.txt"),
      load_calibration_file(kData + "/calibration/reference.calib"), o, rig.handles());
  Collect c;
  Rows log;
  const RunSummary s = program.run(log, {}, &c);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  EXPECT_EQ(c.ends, 1);
  ASSERT_EQ(static_cast<long>(c.views.size()), s.periods);
  ASSERT_EQ(c.views.size(), log.rows.size());
  const double T = 1.0 / o.frequency_hz;
  for (std::size_t n = 0; n < c.views.size(); ++n) {
    const PeriodView& v = c.views[n];
    EXPECT_NEAR(v.time_s, n * T, 1e-12);
    EXPECT_EQ(v.time_s, log.rows[n].time_s);
    EXPECT_EQ(v.position_mm, log.rows[n].position_mm);
    EXPECT_EQ(v.pattern_count, 2);
    const bool first = v.time_s < 0.2 - T / 2;
    EXPECT_EQ(v.pattern, first ? 0 : 1);
    EXPECT_NEAR(v.pattern_time_s, first ? v.time_s : v.time_s - 0.2, 1e-12);
    if (first) {
      EXPECT_EQ(v.modes[2], ModeKind::kForce);
      EXPECT_EQ(v.modes[1], ModeKind::kAbsolute);
      EXPECT_NEAR(v.ideal_mm[0], 0.5 * v.pattern_time_s, 1e-12);  // the scripted clock is exact
      EXPECT_NEAR(v.ideal_mm[1], 0.01 * v.pattern_time_s / 0.2, 1e-12);  // abs(): the ramp
      EXPECT_TRUE(std::isnan(v.ideal_mm[2]));
      EXPECT_NEAR(v.force_ref_mn[1], -1.0 - v.pattern_time_s, 1e-12);  // Z → normal channel
    } else {
      EXPECT_EQ(v.modes[2], ModeKind::kFormula);
      EXPECT_TRUE(std::isnan(v.force_ref_mn[1]));
      EXPECT_TRUE(std::isfinite(v.ideal_mm[2]));
    }
    EXPECT_TRUE(std::isnan(v.force_ref_mn[0]));  // X never in force mode
  }
}

}  // namespace
}  // namespace ipamacs::controller
