// Motor fit wall time (issue target ≤ 10 s): four 10 s open-loop sine logs at 1 kHz
// (the data set of data/motor/generate.sh: 0.1, 1, 5, 20 Hz), five free parameters
// (viscous, Coulomb, U₊, U₋, backlash), from a start 50 % off; both cores.
// Also the cost of one model run of a 10 s log, which the fit repeats ~500 times.
// Run: build/release/bench/motor_fit_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>

#include "bench/verdict_reporter.h"
#include "identification/motor_fit.h"
#include "model/open_loop.h"
#include "model/rig_file.h"

namespace {

using namespace ipamacs;
using identification::SineLog;

model::StageParams truth() {
  return model::load_stage_params(IPAMACS_SOURCE_DIR "/data/motor/truth.toml", model::Axis::kX);
}

std::vector<SineLog> data_set(const model::StageParams& p) {
  const double sines[4][2] = {{0.1, 2.0}, {1.0, 6.0}, {5.0, 8.0}, {20.0, 12.0}};
  std::vector<SineLog> logs;
  for (int i = 0; i < 4; ++i) {
    model::OpenLoopOptions o;
    o.duration_s = 10.0;
    o.voltage_noise_v = 0.01;
    o.encoder_glitches = 3;
    o.seed = static_cast<std::uint64_t>(i) + 1;
    SineLog log;
    log.name = std::to_string(sines[i][0]) + " Hz";
    model::run_open_loop(
        p, [&](double t) { return sines[i][1] * std::sin(2 * M_PI * sines[i][0] * t); }, o,
        [&](const model::OpenLoopSample& s) {
          log.time_s.push_back(s.time_s);
          log.voltage_v.push_back(s.voltage_v);
          log.position_mm.push_back(s.position_mm);
        });
    logs.push_back(std::move(log));
  }
  return logs;
}

void BM_MotorFitFourLogs(benchmark::State& state) {
  const model::StageParams t = truth();
  const std::vector<SineLog> logs = data_set(t);
  model::StageParams start = t;
  start.drive.friction.viscous_nm_s_per_rad *= 1.5;
  start.drive.friction.coulomb_nm *= 0.5;
  start.drive.friction.static_nm *= 0.5;
  start.drive.dead_zone.upper_v *= 1.5;
  start.drive.dead_zone.lower_v *= 0.5;
  start.drive.velocity_backlash_rad_s *= 1.5;
  long runs = 0, iterations = 0;
  for (auto _ : state) {
    const identification::MotorFitResult r = identification::fit_motor(logs, start);
    runs += r.simulations;
    iterations += r.iterations;
    benchmark::DoNotOptimize(r.fitted.drive.friction.coulomb_nm);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["s_per_fit"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["model_runs"] = static_cast<double>(runs) / n;
  state.counters["iterations"] = static_cast<double>(iterations) / n;
}
BENCHMARK(BM_MotorFitFourLogs)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_ModelRunOfATenSecondLog(benchmark::State& state) {
  const model::StageParams t = truth();
  const std::vector<SineLog> logs = data_set(t);
  for (auto _ : state) {
    const std::vector<double> x = identification::simulate_log(t, logs[1]);
    benchmark::DoNotOptimize(x.back());
  }
  state.counters["ms_per_run"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ModelRunOfATenSecondLog)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_MotorFitFourLogs", "motor fit, four 10 s logs at 1 kHz, 5 parameters, 2 cores", 10.0,
        "s_per_fit", true},
       {"BM_ModelRunOfATenSecondLog", "one model run of a 10 s log (1 Hz)", 0.0, "ms_per_run"}});
}
