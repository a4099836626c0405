// `ipamacs fit rig` wall time (issue 16 target: three 15 s logs, 3 free keys, ≤ 30 s on this
// 2-core machine): logs of a force step on the wedge (0.2 → 1 mN), slides at 5 mm/s under
// force feedback and a sine tracking run, made on a truth rig (log seeds 21…23), fitted from
// start values 2–3× off with the fit's own seeds (the start rig's + 1000; 4 model replicates),
// both cores. The keys are the (command latency, contact layer, Z amplifier low-pass);
// the errors of the fitted values are printed as counters. Also the cost of one evaluation
// (three model runs × 4 replicates in parallel), which the fit repeats ~100 times.
// Run: build/release/bench/rig_fit_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench/verdict_reporter.h"
#include "identification/rig_fit.h"

namespace {

using namespace ipamacs;
using identification::FittedRigKey;
using identification::RigFitOptions;
using identification::RigRun;
namespace fs = std::filesystem;

const char* kStep =
    "dt=3000: fx(t)=0, fy(t)=0, fz(t)=F(-0.2), videoRate=0;\n"
    "dt=12000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n";
const char* kSlide =
    "dt=3000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
    "dt=2000: fx(t)=5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
    "dt=2000: fx(t)=-5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
    "dt=2000: fx(t)=5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
    "dt=2000: fx(t)=-5*t, fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
    "dt=4000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n";
// Pressed 90 µm into the wedge, X ±0.3 mm at 1 Hz, Z ±50 µm at 8 Hz (tests/identification/
// rig_fit_test.cpp says why).
const char* kSine =
    "dt=500: fx(t)=0, fy(t)=0, fz(t)=-0.28*t, videoRate=0;\n"
    "dt=14500: fx(t)=0.3*sin(2*pi*1*t), fy(t)=0, fz(t)=-0.05*sin(2*pi*8*t), videoRate=0;\n";

struct Case {
  std::string free;        // --free
  std::string truth_toml;  // the truth's keys
  std::string start_toml;  // the start's
  std::vector<double> truth;
};

std::string write_rig(const std::string& name, const std::string& extra) {
  const fs::path dir = fs::temp_directory_path() / "ipamacs_rig_fit_bench";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream(path) << "[rig]\nbase = \"" IPAMACS_SOURCE_DIR "/data/rig/wedge.toml\"\n\n"
                      << "[environment]\nsurface_z0_mm = -0.05\n"
                      << extra;
  return path.string();
}

RigFitOptions options(const std::string& free) {
  RigFitOptions o;
  o.free = identification::parse_free_rig_keys(free);
  o.calibration =
      controller::load_calibration_file(IPAMACS_SOURCE_DIR "/data/calibration/reference.calib");
  o.threads = 2;
  return o;
}

// The hidden truth: a 3 ms latency, a 10 mN/mm contact layer, a 20 Hz Z amplifier (6×
// the force loop's crossover), from 1 ms, 20 mN/mm and 60 Hz.
Case the_case() {
  return {
      "command_path.latency_s=0:0.01,contact_layer.stiffness_mn_per_mm,"
      "sensor.z.amplifier_cutoff_hz=5:200",
      "\n[command_path]\nlatency_s = 3e-3\n\n[contact_layer]\nenabled = true\n"
      "stiffness_mn_per_mm = 10.0\n\n[sensor.z]\namplifier_cutoff_hz = 20.0\n",
      "\n[command_path]\nlatency_s = 1e-3\n\n[contact_layer]\nenabled = true\n"
      "stiffness_mn_per_mm = 20.0\n\n[sensor.z]\namplifier_cutoff_hz = 60.0\n",
      {3e-3, 10.0, 20.0}};
}

std::vector<RigRun> logs(const std::string& truth_rig, const RigFitOptions& o) {
  std::vector<RigRun> runs;
  const char* names[] = {"step", "slide", "sine"};
  const char* patterns[] = {kStep, kSlide, kSine};
  for (int i = 0; i < 3; ++i) {
    const RigRun pattern = identification::rig_run_from_rows(names[i], patterns[i], {});
    runs.push_back(identification::rig_run_from_rows(
        names[i], patterns[i],
        identification::simulate_rig_run(truth_rig, {}, pattern, o,
                                         21 + static_cast<unsigned>(i))));
  }
  return runs;
}

void BM_RigFitThreeLogs(benchmark::State& state) {
  const Case c = the_case();
  const std::string truth = write_rig("truth.toml", c.truth_toml);
  const std::string start = write_rig("start.toml", c.start_toml);
  const RigFitOptions o = options(c.free);
  const std::vector<RigRun> runs = logs(truth, o);
  long evaluations = 0;
  std::vector<double> error(3, 0.0);
  for (auto _ : state) {
    const identification::RigFitResult r = identification::fit_rig(start, runs, o);
    evaluations += r.evaluations;
    for (std::size_t i = 0; i < 3; ++i) {
      error[i] = 100.0 * std::fabs(r.keys[i].value - c.truth[i]) / c.truth[i];
    }
    std::fputs(r.report().c_str(), stdout);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["s_per_fit"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["evaluations"] = static_cast<double>(evaluations) / n;
  for (std::size_t i = 0; i < 3; ++i)
    state.counters["error_" + std::to_string(i + 1) + "_pct"] = error[i];
}
BENCHMARK(BM_RigFitThreeLogs)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_OneEvaluationOfThreeLogs(benchmark::State& state) {
  const Case c = the_case();
  const std::string truth = write_rig("truth.toml", c.truth_toml);
  const RigFitOptions o = options(c.free);
  const std::vector<RigRun> runs = logs(truth, o);
  RigFitOptions one = o;
  one.global_evaluations = 1;
  one.local_evaluations = 0;
  for (auto _ : state) {
    // start + 1 global + 2·3 Jacobian evaluations: per evaluation below.
    const identification::RigFitResult r = identification::fit_rig(truth, runs, one);
    benchmark::DoNotOptimize(r.cost);
    state.SetIterationTime(r.wall_s / static_cast<double>(r.evaluations));
  }
  state.counters["ms_per_evaluation"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_OneEvaluationOfThreeLogs)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseManualTime();

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_RigFitThreeLogs", "fit rig, three 15 s logs, 3 free keys, 2 cores", 30.0, "s_per_fit",
        true},
       {"BM_OneEvaluationOfThreeLogs", "one candidate: three 15 s model runs, 2 cores", 0.0,
        "ms_per_evaluation"}});
}
