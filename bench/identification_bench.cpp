// ARX fit time for 10⁶ samples with na = nb = 4 (issue target ≤ 0.2 s).
// Run: build/release/bench/identification_bench
#include <benchmark/benchmark.h>

#include <cstdio>
#include <random>

#include "bench/verdict_reporter.h"
#include "identification/arx.h"

namespace {

using namespace ipamacs::identification;

void BM_ArxFit1e6(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> d(-1, 1);
  Experiment e;
  const std::size_t n = 1000000;
  e.u.resize(n);
  e.y.assign(n, 0.0);
  for (std::size_t t = 0; t < n; ++t) e.u[t] = d(rng);
  for (std::size_t t = 2; t < n; ++t) {
    e.y[t] = 1.5 * e.y[t - 1] - 0.7 * e.y[t - 2] + e.u[t - 1] + 0.5 * e.u[t - 2] + 0.01 * d(rng);
  }
  for (auto _ : state) {
    const ArxModel m = fit_arx({e}, {4, 4, 1});
    benchmark::DoNotOptimize(m.a[0]);
  }
  // time per iteration in ms, as a counter the verdict can read
  state.counters["ms_per_fit"] = benchmark::Counter(
      1e-3 * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ArxFit1e6)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv, {{"BM_ArxFit1e6", "ARX fit, 10^6 samples, na = nb = 4", 200.0, "ms_per_fit", true}});
}
