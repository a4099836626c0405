// The tuner on the real control program and simulated rig: against a brute-force grid
// on a noise-free linear plant, against the published gains on its own objective, and
// the gains file it writes.
#include "tuning/tuner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "controller/gains_file.h"

namespace ipamacs::tuning {
namespace {

ForceStepProblem problem() {
  return make_force_step_problem(
      IPAMACS_SOURCE_DIR "/data/rig/wedge.toml",
      controller::load_calibration_file(IPAMACS_SOURCE_DIR "/data/calibration/reference.calib"));
}

// A plant with a known, linear behaviour: noise off, plane contact (a linear spring
// k_F in series with the rigid surface), no dead zone and no friction in the Z drive.
ForceStepProblem linear_problem() {
  ForceStepProblem p = problem();
  p.noise = false;
  p.environment = StepEnvironment::kPlane;
  model::DriveParams& d = p.rig.stages[2].drive;
  d.dead_zone = model::DeadZone{0.0, 0.0};
  d.friction.coulomb_nm = d.friction.static_nm = 0.0;
  d.lost_motion_mm = 0.0;
  p.step_s = 3.0;
  p.approach_s = 2.0;
  return p;
}

TEST(Tuner, MatchesABruteForceGridOnALinearPlant) {
  const ForceStepProblem p = linear_problem();
  TuneOptions o;
  o.seeds = 1;
  o.bounds.td_min = o.bounds.td_max = 0.0;  // a 2-D problem: G and Ti (Td fixed at 0)
  o.bounds.g_min = 0.05;
  o.bounds.g_max = 1.5;
  o.bounds.ti_min = 10;
  o.bounds.ti_max = 2000;
  // Brute force: 16 × 16 log-spaced points.
  double grid_best = 1e300;
  controller::ForcePidGains grid_gains;
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 16; ++j) {
      controller::ForcePidGains g;
      g.g = o.bounds.g_min * std::pow(o.bounds.g_max / o.bounds.g_min, i / 15.0);
      g.ti = o.bounds.ti_min * std::pow(o.bounds.ti_max / o.bounds.ti_min, j / 15.0);
      g.td = 0.0;
      const double c = evaluate_gains(p, g, o).cost;
      if (c < grid_best) {
        grid_best = c;
        grid_gains = g;
      }
    }
  }
  o.global_evaluations = 60;
  o.local_evaluations = 40;
  const TuneResult r = tune(p, o);
  std::printf(
      "grid optimum %.6g at G %.4g Ti %.4g; tuner %.6g at G %.4g Ti %.4g (%ld evaluations)\n",
      grid_best, grid_gains.g, grid_gains.ti, r.best.cost, r.best.gains.g, r.best.gains.ti,
      r.evaluations);
  EXPECT_LE(r.best.cost, 1.01 * grid_best);
  EXPECT_LE(r.evaluations, 100);
  EXPECT_EQ(r.best.gains.td, 0.0);
}

// Independent check of the reported metrics: recomputed here from the logged response.
double mse_by_hand(const ForceStepResponse& r, double reference) {
  double sum = 0;
  long n = 0;
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    if (r.t_s[k] < r.step_time_s) continue;
    sum += (r.force_mn[k] - reference) * (r.force_mn[k] - reference);
    ++n;
  }
  return sum / n;
}

TEST(Tuner, BeatsThePublishedGainsOnItsObjectiveWithTheSameSeeds) {
  ForceStepProblem p = problem();
  p.step_s = 4.0;
  TuneOptions o;
  o.seeds = 2;
  o.global_evaluations = 40;
  o.local_evaluations = 20;
  const TuneResult r = tune(p, o);
  std::puts(r.report().c_str());
  EXPECT_LT(r.best.cost, r.published.cost);
  EXPECT_EQ(r.best.unstable_runs, 0);
  // The costs are the seeds' mean MSE of the force the controller saw: recompute.
  for (const Evaluation* e : {&r.best, &r.published}) {
    double mean = 0;
    for (int seed = 1; seed <= o.seeds; ++seed) {
      mean += mse_by_hand(run_force_step(p, e->gains, seed), p.reference_mn) / o.seeds;
    }
    EXPECT_NEAR(e->cost, mean, 1e-12 * mean);
    EXPECT_NEAR(e->metrics.mse, mean, 1e-12 * mean);
  }
  // Common random numbers: the same gains and seeds give the same cost.
  EXPECT_EQ(evaluate_gains(p, r.best.gains, o).cost, r.best.cost);
}

// The optional extensions are searched too: a 5-dimensional search stays inside its
// bounds and is at least as good as the published gains on its seeds.
TEST(Tuner, SearchesTheGainScheduleWithAntiWindup) {
  ForceStepProblem p = problem();
  p.step_s = 3.0;
  p.reference_mn = 5.0;
  TuneOptions o;
  o.seeds = 1;
  o.schedule = true;
  o.anti_windup = true;
  o.global_evaluations = 40;
  o.local_evaluations = 20;
  const TuneResult r = tune(p, o);
  EXPECT_TRUE(r.best.gains.anti_windup);
  EXPECT_GE(r.best.gains.schedule_factor, o.bounds.factor_min);
  EXPECT_LE(r.best.gains.schedule_factor, o.bounds.factor_max * (1 + 1e-12));
  EXPECT_GE(r.best.gains.schedule_band_mn, o.bounds.band_min_mn * (1 - 1e-12));
  EXPECT_LE(r.best.gains.schedule_band_mn, o.bounds.band_max_mn * (1 + 1e-12));
  EXPECT_LT(r.best.cost, r.published.cost);
}

TEST(Tuner, UnstableGainsCostMoreThanAnyStableOnes) {
  ForceStepProblem p = problem();
  p.step_s = 3.0;
  TuneOptions o;
  o.seeds = 1;
  controller::ForcePidGains wild;
  wild.g = 3.0;
  wild.ti = 2.0;
  wild.td = 0.1;
  const Evaluation bad = evaluate_gains(p, wild, o);
  const Evaluation published = evaluate_gains(p, controller::ForcePidGains{}, o);
  EXPECT_GT(bad.cost, 5 * published.cost);
  EXPECT_TRUE(std::isfinite(bad.cost));
}

TEST(Tuner, GainsFileRoundTrips) {
  TuneResult r;
  r.best.gains.g = 0.4123456789;
  r.best.gains.ti = 212.5;
  r.best.gains.td = 0.0042;
  r.best.gains.anti_windup = true;
  r.best.gains.schedule_factor = 3.25;
  r.best.gains.schedule_band_mn = 0.75;
  ForceStepProblem p = problem();
  const controller::GainsFile g = controller::parse_gains_file(gains_file_text(r, p), "tuned.toml");
  EXPECT_EQ(g.form, controller::PidForm::kRateIndependent);
  EXPECT_DOUBLE_EQ(g.gains[2].g, 0.4123456789);
  EXPECT_DOUBLE_EQ(g.gains[2].ti, 212.5);
  EXPECT_DOUBLE_EQ(g.gains[2].td, 0.0042);
  EXPECT_TRUE(g.gains[2].anti_windup);
  EXPECT_DOUBLE_EQ(g.gains[2].schedule_factor, 3.25);
  EXPECT_DOUBLE_EQ(g.gains[2].schedule_band_mn, 0.75);
  EXPECT_DOUBLE_EQ(g.gains[0].g, controller::ForcePidGains{}.g);  // X keeps the published
  EXPECT_EQ(g.version, 1);  // nothing beyond the published law: a version-1 file
  // The integral separation is beyond it: version 2, its band kept to the digit.
  r.best.gains.integral_band = 0.6671234567;
  const controller::GainsFile v2 =
      controller::parse_gains_file(gains_file_text(r, p), "tuned.toml");
  EXPECT_EQ(v2.version, 2);
  EXPECT_DOUBLE_EQ(v2.gains[2].integral_band, 0.6671234567);
  EXPECT_DOUBLE_EQ(v2.gains[2].g, 0.4123456789);
}

TEST(Tuner, RejectsBadOptions) {
  const ForceStepProblem p = problem();
  TuneOptions o;
  o.seeds = 0;
  EXPECT_THROW(tune(p, o), std::invalid_argument);
  o = TuneOptions{};
  o.algorithm = "annealing";
  EXPECT_THROW(tune(p, o), std::invalid_argument);
  o = TuneOptions{};
  o.bounds.g_min = 2.0;
  o.bounds.g_max = 1.0;
  EXPECT_THROW(tune(p, o), std::invalid_argument);
  o = TuneOptions{};
  o.integral_band = true;
  o.bounds.integral_band_min = 0.0;
  EXPECT_THROW(tune(p, o), std::invalid_argument);
  EXPECT_THROW(parse_objective("ise"), std::invalid_argument);
  ForceStepProblem q = p;
  q.reference_mn = q.preload_mn;
  EXPECT_THROW(q.validate(), std::invalid_argument);
  q = p;
  q.calibration.z.reset();
  EXPECT_THROW(q.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::tuning
