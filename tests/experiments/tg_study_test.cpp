// The TG study against what the trajectory generator must do: the sampled integral at low
// frequency, the per-period distance of a velocity-contouring ramp
// (docs/control_laws.md#velocity-correction), and the least-squares bias that ramp puts into the
// integrator fit.
#include "experiments/tg_study.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "controller/pattern_file.h"

namespace ipamacs::experiments {
namespace {

constexpr double kPi = 3.14159265358979323846;

TgStudyOptions reference_options() {
  TgStudyOptions o;
  o.rig_file = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/reference.toml";
  o.calibration_file = std::string(IPAMACS_SOURCE_DIR) + "/data/calibration/reference.calib";
  return o;
}

// Reference rig (data/rig/reference.toml): 409.6 µs servo cycle, 8000 counts/mm, profile
// acceleration 200 mm/s²; commands at 50 Hz.
constexpr double kCycleS = 409.6e-6;
constexpr double kCountMm = 1.0 / 8000.0;
constexpr double kAccel = 200.0;
constexpr double kT = 0.02;

TEST(TgStudy, DataPatternFileIsTheDefaultStudy) {
  const TgStudyOptions o = reference_options();
  const controller::PatternFile file = controller::load_pattern_file(
      std::string(IPAMACS_SOURCE_DIR) + "/data/patterns/tg_velocity_sines.txt");
  ASSERT_EQ(file.patterns.size(), o.frequencies_hz.size());
  for (std::size_t k = 0; k < o.frequencies_hz.size(); ++k) {
    const controller::Pattern want =
        controller::parse_pattern_file(tg_sine_pattern(o, o.frequencies_hz[k]), "generated")
            .patterns.at(0);
    const controller::Pattern& got = file.patterns[k];
    EXPECT_EQ(got.duration_ms, want.duration_ms) << k;
    EXPECT_EQ(got.video_rate_hz, 0) << k;
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(got.axes[a].kind, controller::ModeKind::kFormula) << k;
      EXPECT_EQ(got.axes[a].expression, want.axes[a].expression) << k << " axis " << a;
    }
  }
}

TEST(TgStudy, LowFrequencyIsTheSampledIntegral) {
  // At 0.1 Hz the velocity changes by ≤ A·2πf·T = 0.0126 mm/s per period, which the TG
  // reaches within its first servo cycle (a·cycle = 0.082 mm/s): the commanded position is
  // the integral of a velocity held for one period, y(n) = y(n−1) + T·u(n−1), by hand
  // a1 = −1, b1 = T = 0.02 s. What departs from it — whole counts (0.125 µm) and periods
  // of 48 or 49 servo cycles (T/cycle = 48.83) — is small and averages out, so the fit must
  // land within 3 of its own standard errors (SE(b1) ≈ 5.6e-6 s: it would fail for a
  // spacing of 48 or 49 cycles, 1.7 % and 0.35 % off T).
  TgStudyOptions o = reference_options();
  const TgLog log = record_tg_sine(o, 0.1);
  ASSERT_EQ(log.time_s.size(), 1000u);  // 20 s at 50 Hz
  const TgFrequencyResult r = fit_tg_log(log, o, kAccel);
  EXPECT_NEAR(r.model.a[0], -1.0, 3 * r.model.a_se[0]);
  EXPECT_NEAR(r.model.b[0], kT, 3 * r.model.b_se[0]);
  EXPECT_LT(r.model.b_se[0], 1e-3 * kT);
  // The residual is ≤ 1 count per step against an amplitude of A/(2πf) = 1.59 mm.
  EXPECT_GT(r.r2_prediction, 0.99999);
  EXPECT_GT(r.r2_simulation, 0.99999);
  EXPECT_GT(r.r2_integrator, 0.99999);
  // The log is the card's frame, centred by the zero position −A/(2πf).
  EXPECT_NEAR(log.tg_position_mm.front(), -1.0 / (2 * kPi * 0.1), kCountMm);
  EXPECT_NEAR(r.position_amplitude_mm, 1.0 / (2 * kPi * 0.1), 2 * kCountMm);
}

TEST(TgStudy, LoggedIncrementsFollowTheVelocityContouringRamp) {
  // Each period the TG ramps from its profile velocity v to the new command u at a, one
  // step of a·cycle per servo cycle, then holds u. Over the N cycles between two command
  // instants that moves (docs/control_laws.md#velocity-correction, type II, plus the staircase's
  // half step per ramp cycle)
  //   Δy = N·cycle·u − D|D|/(2a) + D·cycle/2,   D = u − v,
  // to within one count of rounding of the logged position plus one velocity step's
  // distance a·cycle² (the last, partial ramp cycle).
  TgStudyOptions o = reference_options();
  const TgLog log = record_tg_sine(o, 5.0);
  const double tol = kCountMm + kAccel * kCycleS * kCycleS;
  double worst_ramp = 0.0, worst_plain = 0.0;
  long n48 = 0, n49 = 0;
  for (std::size_t n = 0; n + 1 < log.time_s.size(); ++n) {
    const double cycles = (log.time_s[n + 1] - log.time_s[n]) / kCycleS;
    const long N = std::lround(cycles);
    ASSERT_NEAR(cycles, N, 1e-6) << n;  // command instants fall on servo cycles
    n48 += N == 48;
    n49 += N == 49;
    const double u = log.velocity_mm_s[n];
    const double D = u - log.profile_velocity_mm_s[n];
    const double dy = log.tg_position_mm[n + 1] - log.tg_position_mm[n];
    const double ramp = N * kCycleS * u - D * std::fabs(D) / (2 * kAccel) + D * kCycleS / 2;
    worst_ramp = std::max(worst_ramp, std::fabs(dy - ramp));
    worst_plain = std::max(worst_plain, std::fabs(dy - N * kCycleS * u));
  }
  EXPECT_EQ(n48 + n49, 999);  // T = 48.828125 cycles: only 48 or 49
  // 0.828125 = 53/64 of the periods have 49 cycles (999 periods: 827 or 828).
  EXPECT_NEAR(static_cast<double>(n49) / 999.0, 53.0 / 64.0, 1.0 / 999.0);
  EXPECT_LT(worst_ramp, tol);
  // And the ramp matters here: without it the increments miss by several tolerances.
  EXPECT_GT(worst_plain, 3 * tol);
}

TEST(TgStudy, RampBiasesTheIntegratorFitUnstableAsFrequencyRises) {
  // The default study. For a velocity sine the ramp deficit D|D|/(2a) − D·cycle/2 with
  // D(n) = D̂·cos(ωt_n) is in phase with the centred position y = −(A/ω)·cos(ωt), so the
  // one-step regression reads it as y feeding back on itself: y(n+1) ≈ (1 + κ)·y(n) + T·u(n)
  // with (first harmonic of cos|cos| = 8/(3π)·cos)
  //   κ = (8/(3π))·D̂²/(2a)/(A/ω) − D̂·cycle/2/(A/ω),   D̂ = 2A·sin²(ωT/2)/(ωT/2)
  // (the step of the period means the control program commands). The first-harmonic
  // balance neglects the deficit's share on u (a T/2 phase shift) and the sampling at
  // 10 points per period at 5 Hz; it is good to 10 %.
  const TgStudyOptions o = reference_options();
  const TgStudySummary s = run_tg_study(o);
  ASSERT_EQ(s.results.size(), 6u);
  EXPECT_NEAR(s.acceleration_mm_s2, kAccel, 1e-12);
  EXPECT_NEAR(s.servo_cycle_s, kCycleS, 1e-15);
  const double A = o.amplitude_mm_s;
  for (std::size_t k : {4u, 5u}) {  // 2 Hz and 5 Hz
    const TgFrequencyResult& r = s.results[k];
    const double w = 2 * kPi * r.frequency_hz, h = w * kT / 2;
    const double d_hat = 2 * A * std::sin(h) * std::sin(h) / h;
    EXPECT_NEAR(r.max_velocity_step_mm_s, d_hat, 1e-3 * d_hat) << r.frequency_hz;
    const double kappa =
        (8 / (3 * kPi)) * d_hat * d_hat / (2 * kAccel) / (A / w) - d_hat * kCycleS / 2 / (A / w);
    EXPECT_NEAR(-r.model.a[0] - 1.0, kappa, 0.1 * kappa) << r.frequency_hz;
    EXPECT_GT(-r.model.a[0] - 1.0, 10 * r.model.a_se[0]) << r.frequency_hz;  // not noise
  }
  // At 5 Hz the pole is outside the unit circle: the free run grows as 1.02^999 and
  // explains nothing; the one-step prediction, 20 ms ahead of a measured position, still
  // looks excellent. Both R² are lower than at 0.1 Hz.
  const TgFrequencyResult& lo = s.results.front();
  const TgFrequencyResult& hi = s.results.back();
  EXPECT_GT(hi.largest_pole, 1.01);
  EXPECT_LT(hi.r2_simulation, 0.0);
  EXPECT_GT(hi.r2_prediction, 0.999);
  EXPECT_GT(lo.r2_prediction, hi.r2_prediction);
  EXPECT_GT(lo.r2_simulation, hi.r2_simulation);
  // The ideal integrator (nothing fitted) misses the rounding, the 48/49-cycle split and
  // the ramp deficit; each is constant or grows with f while the variance of y falls as
  // 1/f², so its unexplained share rises with every step up in frequency.
  for (std::size_t k = 1; k < s.results.size(); ++k) {
    EXPECT_GT(1.0 - s.results[k].r2_integrator, 1.0 - s.results[k - 1].r2_integrator) << k;
  }
  EXPECT_EQ(s.logs.size(), 6u);
  // The tables carry one row per frequency.
  const std::string md = s.table_markdown(), csv = s.table_csv();
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), 2 + 6);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6);
  EXPECT_NE(s.report().find("up to 2 Hz"), std::string::npos) << s.report();
}

TEST(TgStudy, OptionsAreCheckedBeforeAnythingRuns) {
  TgStudyOptions o = reference_options();
  o.frequencies_hz = {};
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.frequencies_hz = {0.0};
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.frequencies_hz = {25.0};  // Nyquist of 50 Hz commands
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.frequencies_hz = {0.1};
  o.duration_s = 5.0;  // half a period of 0.1 Hz
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.duration_s = 10.0;
  o.amplitude_mm_s = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.amplitude_mm_s = 1.0;
  o.orders.nb = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.orders.nb = 1;
  EXPECT_NO_THROW(o.validate());
  // ±A/(2πf) = ±15.9 mm does not fit the ±12.5 mm travel: the control program refuses.
  o.amplitude_mm_s = 10.0;
  EXPECT_THROW(record_tg_sine(o, 0.1), std::invalid_argument);
  o.amplitude_mm_s = 1.0;
  o.rig_file = "no/such/rig.toml";
  EXPECT_THROW(run_tg_study(o), std::runtime_error);
}

}  // namespace
}  // namespace ipamacs::experiments
