// Simulated seconds per wall second for one stage (issue targets in brackets):
//   (a) open loop on a 1 Hz sine                 [>= 5000x real time]
//   (b) closed loop at the 409.6 µs servo cycle  [>= 1000x real time]
// at the default integration tolerances that tests/model/leadscrew_drive_test.cpp
// certifies. Run: build/release/bench/stage_bench (prints a verdict per target at the end).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "bench/verdict_reporter.h"
#include "model/open_loop.h"
#include "model/stage.h"

namespace {

using namespace ipamacs::model;

void report(benchmark::State& state, double simulated_s_per_iteration) {
  const double total = simulated_s_per_iteration * static_cast<double>(state.iterations());
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(total, benchmark::Counter::kIsRate);
}

void open_loop_sine(benchmark::State& state, VoltageInput input) {
  const StageParams params = default_stage_params(/*vertical=*/false);
  OpenLoopOptions options;
  options.duration_s = 5.0;
  options.sample_rate_hz = 1000.0;
  options.input = input;
  auto voltage = [](double t) { return 6.0 * std::sin(2.0 * M_PI * t); };
  double sink_sum = 0.0;
  for (auto _ : state) {
    const OpenLoopSummary s = run_open_loop(
        params, voltage, options, [&](const OpenLoopSample& x) { sink_sum += x.position_mm; });
    benchmark::DoNotOptimize(s.final_position_mm);
  }
  benchmark::DoNotOptimize(sink_sum);
  report(state, options.duration_s);
}

void BM_OpenLoopSine1Hz_Continuous(benchmark::State& state) {
  open_loop_sine(state, VoltageInput::kContinuous);
}
void BM_OpenLoopSine1Hz_ServoRegister(benchmark::State& state) {
  open_loop_sine(state, VoltageInput::kServoRegister);
}

// Back-and-forth 1 mm moves at 5 mm/s with short dwells: the command changes
// every servo cycle while moving, the worst case for the integrator.
void closed_loop_moves(benchmark::State& state, bool exact_segments) {
  StageParams params = default_stage_params(/*vertical=*/false);
  params.integrator.exact_linear_segments = exact_segments;
  const double duration_s = 4.0;
  for (auto _ : state) {
    Stage stage(params);
    double target = 1.0;
    while (stage.time_s() < duration_s) {
      stage.move_to(target, 5.0, 200.0, 200.0);
      const double t_end = stage.time_s() + 0.5;
      while (stage.time_s() < t_end) stage.step();
      target = -target;
    }
    benchmark::DoNotOptimize(stage.actual_position_mm());
  }
  report(state, duration_s);
}

void BM_ClosedLoopMoves(benchmark::State& state) { closed_loop_moves(state, true); }
// Baseline in the same run: every servo cycle integrated by CVODE (restart per cycle).
void BM_ClosedLoopMoves_CvodeOnly(benchmark::State& state) { closed_loop_moves(state, false); }

// Holding position (servo on, at rest): the common state between patterns.
void BM_ClosedLoopHold(benchmark::State& state) {
  const StageParams params = default_stage_params(/*vertical=*/true);
  const double duration_s = 4.0;
  for (auto _ : state) {
    Stage stage(params);
    stage.run_until(duration_s);
    benchmark::DoNotOptimize(stage.actual_position_mm());
  }
  report(state, duration_s);
}

BENCHMARK(BM_OpenLoopSine1Hz_Continuous)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenLoopSine1Hz_ServoRegister)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopMoves)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopMoves_CvodeOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopHold)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_OpenLoopSine1Hz_ServoRegister", "(a) open loop, 1 Hz sine, register per cycle", 5000},
       {"BM_OpenLoopSine1Hz_Continuous", "(a') open loop, 1 Hz sine, smooth analogue input", 0},
       {"BM_ClosedLoopMoves", "(b) closed loop, 409.6 us cycle, moving", 1000},
       {"BM_ClosedLoopHold", "(b') closed loop, 409.6 us cycle, holding", 1000},
       {"BM_ClosedLoopMoves_CvodeOnly", "baseline: (b) with CVODE for every cycle", 0}});
}
