// Tuning wall time for the default problem (issue target ≤ 20 s on this 2-core
// machine): 3 gains, a 10 s simulated step (after a 3 s approach) on the wedge at
// 50 Hz, 4 noise seeds, DIRECT-L (100 evaluations) + BOBYQA (50); and the cost of one
// evaluation (4 closed-loop runs of 13 s simulated, on both cores).
// Run: build/release/bench/tuning_bench
#include <benchmark/benchmark.h>

#include "bench/verdict_reporter.h"
#include "tuning/tuner.h"

namespace {

using namespace ipamacs;

tuning::ForceStepProblem problem() {
  return tuning::make_force_step_problem(
      IPAMACS_SOURCE_DIR "/data/rig/wedge.toml",
      controller::load_calibration_file(IPAMACS_SOURCE_DIR "/data/calibration/reference.calib"));
}

void BM_TuneDefaultProblem(benchmark::State& state) {
  const tuning::ForceStepProblem p = problem();
  tuning::TuneOptions o;  // defaults: mse, 4 seeds, direct-l 100 + bobyqa 50
  long evaluations = 0;
  for (auto _ : state) {
    const tuning::TuneResult r = tuning::tune(p, o);
    evaluations += r.evaluations;
    benchmark::DoNotOptimize(r.best.cost);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["s_per_tune"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["evaluations"] = static_cast<double>(evaluations) / n;
}
BENCHMARK(BM_TuneDefaultProblem)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_OneEvaluation(benchmark::State& state) {
  const tuning::ForceStepProblem p = problem();
  const tuning::TuneOptions o;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tuning::evaluate_gains(p, controller::ForcePidGains{}, o).cost);
  }
  state.counters["ms_per_evaluation"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_OneEvaluation)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_TuneDefaultProblem", "tune: 3 gains, 10 s step, 4 seeds, 2 cores", 20.0, "s_per_tune",
        true},
       {"BM_OneEvaluation", "one evaluation (4 runs of 13 s, 2 cores)", 0.0, "ms_per_evaluation"}});
}
