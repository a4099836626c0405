// `ipamacs tune --task slide` with robust variants (issue 18 target: 8 variants × 4 seeds
// ≤ 90 s on this 2-core machine): the slide task at 1 mN on the twin's wedge setup
// (data/rig/published.toml with data/calibration/published_needle.calib), 8 plant variants
// from data/variants/published_30pct.toml, 4 noise seeds, the worst variant's cost, the
// surface feedforward searched, the default budget (DIRECT-L 100 + BOBYQA 50), both cores.
// Also one evaluation (32 runs) and one run. The tuned gains' worst-variant 1 mN offset is
// printed as a counter (target ≤ 8 %).
// Then the wedge-grid targets (BM_TwinWedgeTargets): the gains tuned on all five forces
// (tune --task slide --forces 10,5,1,0.5,0.2 --seeds 2 --feedforward --two-dof --anti-windup
// --integral-band --braking-curve --command-latency L --across-periods --max-overshoot 20, L the
// twin's command latency), scored with the published gains over 10 seeds at 50 Hz and, unchanged,
// at 1 kHz, each target met or not, beside the fastest reach any controller that does not know
// where the surface is can have with ≤ 20 % overshoot (tuning/approach_bound.h). Run:
// build/release/bench/tune_task_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "bench/verdict_reporter.h"
#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "model/low_pass_filter.h"
#include "model/rig_file.h"
#include "model/rig_table.h"
#include "model/rig_toml.h"
#include "tuning/approach_bound.h"
#include "tuning/tuner.h"
#include "tuning/variants.h"

namespace {

using namespace ipamacs;

struct Setup {
  tuning::ForceStepProblem problem;
  tuning::TuneOptions options;
  toml::table table;
};

Setup make_setup() {
  Setup s;
  const std::string source = "published.toml (the wedge protocol)";
  s.table = model::resolve_rig_base(
      model::parse_rig_toml(
          model::protocol_overlay_text(IPAMACS_SOURCE_DIR "/data/rig/published.toml", "wedge",
                                       "wedge", model::kWedgeEnvironmentToml),
          source),
      source);
  s.problem.rig = model::rig_params_from_table(s.table, source);
  s.problem.calibration = controller::load_calibration_file(
      IPAMACS_SOURCE_DIR "/data/calibration/published_needle.calib");
  s.options.task.kind = tuning::TaskKind::kSlide;
  s.options.task.forces_mn = {1.0};
  s.options.task.max_overshoot_pct = 20;
  s.options.seeds = 4;
  s.options.variants = tuning::make_variants(
      s.table, source,
      tuning::load_variant_ranges(IPAMACS_SOURCE_DIR "/data/variants/published_30pct.toml"), 8, 1);
  s.options.robust = tuning::parse_robust("worst");
  s.options.feedforward = true;
  s.options.anti_windup = true;
  return s;
}

void BM_TuneSlideEightVariantsFourSeeds(benchmark::State& state) {
  const Setup s = make_setup();
  double wall = 0, worst_offset = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const tuning::TuneResult r = tuning::tune(s.problem, s.options);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // The tuned gains on every variant: the worst 1 mN offset.
    worst_offset = 0;
    for (const tuning::PlantVariant& v : s.options.variants) {
      for (int seed = 1; seed <= s.options.seeds; ++seed) {
        const tuning::TaskResult t =
            tuning::run_task(v.rig, s.problem.calibration, s.problem.control, s.options.task,
                             r.best.gains, static_cast<std::uint64_t>(seed));
        worst_offset = std::max(worst_offset, t.runs[0].offset_pct);
      }
    }
    benchmark::DoNotOptimize(r.best.cost);
  }
  state.counters["s_per_tune"] = wall / static_cast<double>(state.iterations());
  state.counters["worst_offset_pct"] = worst_offset;
}
BENCHMARK(BM_TuneSlideEightVariantsFourSeeds)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

void BM_OneEvaluationOf32Runs(benchmark::State& state) {
  const Setup s = make_setup();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        tuning::evaluate_gains(s.problem, controller::ForcePidGains{}, s.options).cost);
  }
}
BENCHMARK(BM_OneEvaluationOf32Runs)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// ---- The wedge-grid targets on the twin --------------------------------------------------
struct TargetRun {
  double rate_hz = 0;
  controller::ControlOptions control;  // what the rate ran with
  tuning::Evaluation tuned, published;
};
struct TwinTargets {
  bool done = false;
  tuning::ContactGeometry contact;
  tuning::TuneResult tune;
  std::vector<TargetRun> rates;
};
TwinTargets& twin_targets() {
  static TwinTargets t;
  return t;
}

void BM_TwinWedgeTargets(benchmark::State& state) {
  TwinTargets& out = twin_targets();
  for (auto _ : state) {
    Setup s = make_setup();
    s.problem.control.command_latency_s = s.problem.rig.command_path.latency_s;
    // The host knows its bridge amplifier's filter (tune --sensor-lag).
    s.problem.control.sensor_lag_s = model::group_delay_s(
        s.problem.rig.sensor.z.amplifier_cutoff_hz, s.problem.rig.sensor.z.amplifier_order);
    s.problem.control.smoothing_across_periods = true;  // the same 10 ms window at 1 kHz
    s.options.task.forces_mn = {10, 5, 1, 0.5, 0.2};
    s.options.seeds = 2;
    s.options.variants.clear();
    s.options.robust = tuning::parse_robust("mean");
    s.options.two_dof = true;
    s.options.integral_band = true;
    s.options.braking_curve = true;
    out.tune = tuning::tune(s.problem, s.options);
    tuning::TuneOptions score = s.options;
    score.seeds = 10;
    out.rates.clear();
    for (double rate : {50.0, 1000.0}) {
      tuning::ForceStepProblem p = s.problem;
      p.control.frequency_hz = rate;
      out.rates.push_back({rate, p.control, tuning::evaluate_gains(p, out.tune.best.gains, score),
                           tuning::evaluate_gains(p, controller::ForcePidGains{}, score)});
    }
    tuning::ContactGeometry c;
    c.acceleration_mm_s2 = s.problem.rig.stages[2].force_acceleration();
    c.latency_s = s.problem.rig.command_path.latency_s;
    c.velocity_limit_mm_s = s.problem.control.force_velocity_limit_mm_s;
    out.contact = tuning::measure_contact(s.problem.rig, c);
    out.done = true;
  }
}
BENCHMARK(BM_TwinWedgeTargets)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void print_twin_targets() {
  const TwinTargets& t = twin_targets();
  if (!t.done) return;
  const tuning::ContactGeometry& c = t.contact;
  const controller::ForcePidGains& g = t.tune.best.gains;
  std::printf(
      "\nissue 18 wedge-grid targets on published.toml (5 mm/s, true force, mean of 10 seeds)\n"
      "  tuned: G %.4g, Ti %.4g, Td %.4g, b %.3g, feedforward x%.3g, integral within %.3g x "
      "|F_ref|, braking curve to %.3g x |F_ref| beyond %.3g x |F_ref| (tune --task slide "
      "--forces 10,5,1,0.5,0.2, 2 seeds, 50 Hz)\n"
      "  contact: k %.2f mN/mm, gap %.3f mm; a %.1f mm/s^2, L %.1f ms, v_max %.0f mm/s; the "
      "host told L and the amplifier's %.1f ms\n",
      g.g, g.ti, g.td, g.setpoint_weight, g.feedforward_gain, g.integral_band, 1 + g.braking_margin,
      g.braking_band, c.stiffness_mn_per_mm, c.gap_mm, c.acceleration_mm_s2, 1e3 * c.latency_s,
      c.velocity_limit_mm_s, 1e3 * t.rates.front().control.sensor_lag_s);
  const auto verdict = [](bool met) { return met ? "met    " : "NOT met"; };
  for (const TargetRun& r : t.rates) {
    std::printf("  at %.0f Hz%s:\n", r.rate_hz, r.rate_hz == 50 ? "" : " (the same gains)");
    // The loop's own delay beside the command path's: a contact just after a reading is seen
    // a period later, through the smoothed force's age (the newest 10 of the 1 kHz samples
    // across periods, at both rates).
    tuning::ContactGeometry loop = c;
    loop.sensing_delay_s = 1.0 / r.rate_hz + controller::reading_lag_s(r.control, 1000.0);
    std::printf("    %-6s %-21s %-25s %-26s %-20s %s\n", "F_ref", "offset (<=5, 0.2: 15)",
                "reach (<= published)", "bound: instant / loop", "overshoot (<= 20)",
                "hold (<=2, 0.2: 5)");
    for (std::size_t i = 0; i < r.tuned.task_runs.size() && i < r.published.task_runs.size(); ++i) {
      const tuning::TaskRunMetrics& m = r.tuned.task_runs[i];
      const tuning::TaskRunMetrics& p = r.published.task_runs[i];
      const bool small = m.reference_mn < 0.5;
      const double strict = tuning::fastest_reach_s(c, m.reference_mn, 0.2);
      const double at_rate = tuning::fastest_reach_s(loop, m.reference_mn, 0.2);
      std::printf(
          "    %-6.3g %s %5.2f %%       %s %.3f / %.3f s   %.3f / %.3f s %-10s %s %5.1f %%     "
          "%s %+.2f %%\n",
          m.reference_mn, verdict(std::fabs(m.offset_pct) <= (small ? 15 : 5)), m.offset_pct,
          verdict(m.reach_s <= p.reach_s), m.reach_s, p.reach_s, strict, at_rate,
          strict > p.reach_s    ? "(never)"
          : at_rate > p.reach_s ? "(not here)"
                                : "",
          verdict(m.overshoot_pct <= 20), m.overshoot_pct,
          verdict(std::fabs(m.hold_error_pct) <= (small ? 5 : 2)), m.hold_error_pct);
    }
  }
  std::printf(
      "  bound: the fastest reach of any controller that does not know where the surface is and\n"
      "  keeps the overshoot <= 20 %% (tuning/approach_bound.h), sensing the contact at once\n"
      "  (instant) or, at worst, a period and the mean's lag late (loop); later than the "
      "published\n"
      "  gains' reach: no controller meets both the reach and the overshoot target (never), or\n"
      "  none at this rate (not here).\n");
}

}  // namespace

int main(int argc, char** argv) {
  const int status = ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_TuneSlideEightVariantsFourSeeds",
        "tune --task slide, 8 variants x 4 seeds, default budget, 2 cores", 90.0, "s_per_tune",
        true},
       {"BM_TuneSlideEightVariantsFourSeeds", "its tuned gains: worst-variant 1 mN offset [%]", 8.0,
        "worst_offset_pct", true}});
  print_twin_targets();
  return status;
}
