// Whole simulated rig: three stages closed loop at the 409.6 µs servo cycle, the
// force sensor sampled at 1 kHz, wedge contact. Target >= 300x real time on one core
// (a 30-minute protocol in <= 6 s). Run: build/release/bench/rig_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "bench/verdict_reporter.h"
#include "model/rig.h"

namespace {

using namespace ipamacs::model;

RigParams wedge_rig() {
  RigParams p = default_rig_params();
  p.environment.kind = EnvironmentKind::kPlane;
  p.environment.wedge_angle_deg = 5.0;
  p.environment.surface_z0_mm = -0.1;
  return p;
}

// Z presses 0.5 mm into the wedge, then X slides ±1 mm/s every 2 s while Y holds;
// the DAQ buffer is read every 20 ms as a 50 Hz control program would.
void run_wedge(benchmark::State& state, const RigParams& params) {
  const double duration_s = 10.0;
  std::vector<ForceSample> buf(4096);
  double sum = 0.0;
  for (auto _ : state) {
    Rig rig(params);
    rig.move_to(Axis::kZ, -0.6, 0.5, 100.0, 100.0);
    double v = 1.0;
    for (double t = 0.02; t <= duration_s; t += 0.02) {
      if (t >= 2.0 && std::lround(t * 50.0) % 100 == 0) {
        rig.set_velocity(Axis::kX, v, 100.0, 100.0);
        v = -v;
      }
      rig.advance_to(t);
      const std::size_t n = rig.read_samples(buf.data(), buf.size());
      for (std::size_t k = 0; k < n; ++k) sum += buf[k].volts_z;
    }
  }
  benchmark::DoNotOptimize(sum);
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_WholeRigWedge(benchmark::State& state) { run_wedge(state, wedge_rig()); }
BENCHMARK(BM_WholeRigWedge)->Unit(benchmark::kMillisecond);

// The same with the sensor channel's imperfections on (docs/model.md#amplifier,
// docs/model.md#host-latency): a 2nd-order 20 Hz amplifier on both channels, 5 ms latency.
void BM_WholeRigWedgeAmplifier(benchmark::State& state) {
  RigParams p = wedge_rig();
  p.sensor.x.amplifier_cutoff_hz = p.sensor.z.amplifier_cutoff_hz = 20.0;
  p.sensor.host_latency_s = 0.005;
  run_wedge(state, p);
}
BENCHMARK(BM_WholeRigWedgeAmplifier)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  std::printf("(a 30-minute protocol at 300x real time takes 6 s)\n");
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_WholeRigWedge", "whole rig: 3 stages + sensor at 1 kHz + wedge", 300},
       {"BM_WholeRigWedgeAmplifier", "the same, amplifier low-pass + host latency on", 300}});
}
