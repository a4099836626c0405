#include "model/open_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ipamacs::model {
namespace {

TEST(OpenLoop, RegisterInputIsQuantisedAndHeldPerServoCycle) {
  StageParams p = default_stage_params(false);
  OpenLoopOptions o;
  o.duration_s = 0.01;
  o.sample_rate_hz = 10000;
  std::vector<OpenLoopSample> rows;
  run_open_loop(
      p, [](double t) { return 1000.0 * t; }, o,  // ramp 0 → 10 V
      [&](const OpenLoopSample& s) { rows.push_back(s); });
  ASSERT_EQ(rows.size(), 101u);
  for (const OpenLoopSample& s : rows) {
    const double t_k = std::floor(s.time_s / p.units.cycle_s + 1e-9) * p.units.cycle_s;
    const double expected = std::lround(1000.0 * t_k / 24.0 * 32767.0) / 32767.0 * 24.0;
    EXPECT_NEAR(s.voltage_v, expected, 1e-12) << s.time_s;
  }
}

TEST(OpenLoop, ContinuousAndRegisterInputsAgreeOnASlowSine) {
  StageParams p = default_stage_params(true);
  OpenLoopOptions o;
  o.duration_s = 2.0;
  o.sample_rate_hz = 100;
  std::vector<double> a, b;
  auto u = [](double t) { return 5.0 * std::sin(2 * M_PI * t); };
  run_open_loop(p, u, o, [&](const OpenLoopSample& s) { a.push_back(s.position_mm); });
  o.input = VoltageInput::kContinuous;
  run_open_loop(p, u, o, [&](const OpenLoopSample& s) { b.push_back(s.position_mm); });
  ASSERT_EQ(a.size(), b.size());
  double peak = 0;
  for (double x : a) peak = std::max(peak, std::fabs(x));
  EXPECT_GT(peak, 1.0);  // it really moved (≈ 2.7 mm)
  // The 409.6 µs hold delays the drive by half a cycle: ≈ 0.2 ms × ≤ 10 mm/s ≈ 2 µm.
  for (size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 0.003) << k;
}

TEST(OpenLoop, RejectsBadOptions) {
  OpenLoopOptions o;
  o.duration_s = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.duration_s = 1;
  o.sample_rate_hz = -5;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
