// `ipamacs tune --task slide` with robust variants (issue 18 target: 8 variants × 4 seeds
// ≤ 90 s on this 2-core machine): the slide task at 1 mN on the twin's wedge setup
// (data/rig/published.toml with data/calibration/published_needle.calib), 8 plant variants
// from data/variants/published_30pct.toml, 4 noise seeds, the worst variant's cost, the
// surface feedforward searched, the default budget (DIRECT-L 100 + BOBYQA 50), both cores.
// Also one evaluation (32 runs) and one run. The tuned gains' worst-variant 1 mN offset is
// printed as a counter (target ≤ 8 %).
// Run: build/release/bench/tune_task_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "bench/verdict_reporter.h"
#include "controller/calibration_file.h"
#include "model/rig_file.h"
#include "model/rig_table.h"
#include "model/rig_toml.h"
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

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_TuneSlideEightVariantsFourSeeds",
        "tune --task slide, 8 variants x 4 seeds, default budget, 2 cores", 90.0, "s_per_tune",
        true},
       {"BM_TuneSlideEightVariantsFourSeeds", "its tuned gains: worst-variant 1 mN offset [%]", 8.0,
        "worst_offset_pct", true}});
}
