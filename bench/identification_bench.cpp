// ARX fit time for 10⁶ samples with na = nb = 4 (issue target ≤ 0.2 s); sensor calibration
// time for the docs/protocols.md#calibration-runs logs (target ≤ 1 s).
// Run: build/release/bench/identification_bench
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "bench/verdict_reporter.h"
#include "identification/arx.h"
#include "identification/log_table.h"
#include "identification/sensor_calibration.h"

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
  // Timed: everything fit_arx does from the logged u, y — building the regressor rows,
  // the streaming QR, the rank-revealing solve and the standard errors. Not timed: copying
  // the 16 MB of samples into the argument vector (before, `fit_arx({e}, …)` copied them
  // twice per iteration, which on this VM's page faults cost ~80 ms and is not fitting).
  const std::vector<Experiment> data{e};
  for (auto _ : state) {
    const ArxModel m = fit_arx(data, {4, 4, 1});
    benchmark::DoNotOptimize(m.a[0]);
  }
  // time per iteration in ms, as a counter the verdict can read
  state.counters["ms_per_fit"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ArxFit1e6)->Unit(benchmark::kMillisecond);

// Force-sensor calibration (docs/protocols.md#sensor-calibration) from five weight logs and one
// spring log as long as the protocol's (docs/protocols.md#calibration-runs: 74 s and 114 s at 50
// Hz, 3 700 and 5 700 rows), timed from the files on: reading and parsing them, segmentation, both
// fits and the evaluation — what `ipamacs calibrate` does (issue target ≤ 1 s). The logs follow the
// reference sensor law with Gaussian noise of the simulated rig's logged 3.3 mV, so the
// bench needs no simulator; the cost depends on the rows, not on where they came from.
struct LogSegment {
  double duration_s, y0_mm, y1_mm, z0_mm, z1_mm;
};

std::string write_calibration_log(const std::string& path, const std::vector<LogSegment>& segs,
                                  double (*volts)(double y_mm, double z_mm, double mass_mg),
                                  double mass_mg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.0033);
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return "cannot write " + path;
  std::fputs(
      "# time_s\tcamera\tx_mm\ty_mm\tz_mm\tforce_x_mn\tforce_z_mn\tvoltage_x_v\t"
      "voltage_z_v\n",
      f);
  long row = 0;
  double t0 = 0;
  for (const LogSegment& s : segs) {
    for (; 0.02 * static_cast<double>(row) < t0 + s.duration_s - 1e-9; ++row) {
      const double t = 0.02 * static_cast<double>(row), u = (t - t0) / s.duration_s;
      const double y = s.y0_mm + (s.y1_mm - s.y0_mm) * u, z = s.z0_mm + (s.z1_mm - s.z0_mm) * u;
      const double v = volts(y, z, mass_mg) + noise(rng);
      std::fprintf(f, "%.6f\t0\t0.0000000\t%.7f\t%.7f\t0.000000\t%.6f\t0.0000000\t%.7f\n", t, y, z,
                   v / 0.2431, v);
    }
    t0 += s.duration_s;
  }
  std::fclose(f);
  return "";
}

void BM_SensorCalibration(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ipamacs_calibration_bench_" +
                                                    std::to_string(static_cast<long>(::getpid())));
  fs::create_directories(dir);
  const double arms[4] = {0, -2, -4, -6};
  std::vector<LogSegment> weight, spring;
  for (int i = 0; i < 4; ++i) {  // data/patterns/calibration_weight.txt
    const double y = arms[i];
    if (i > 0) weight.push_back({2, arms[i - 1], y, 0, 0});
    weight.push_back({2, y, y, 0, 1.2});
    weight.push_back({13, y, y, 1.2, 1.2});
    weight.push_back({2, y, y, 1.2, 0});
  }
  for (int i = 0; i < 4; ++i) {  // data/patterns/calibration_spring.txt
    const double y = arms[i];
    if (i > 0) spring.push_back({2, arms[i - 1], y, -0.4, -0.4});
    spring.push_back({2, y, y, i > 0 ? -0.4 : 0.0, -0.5});
    spring.push_back({5, y, y, -0.5, -0.5});
    for (double z : {-0.7, -0.9, -1.1}) {
      spring.push_back({1, y, y, z + 0.2, z});
      spring.push_back({5, y, y, z, z});
    }
    spring.push_back({2, y, y, -1.1, -0.4});
  }
  // The reference z channel (docs/model.md#reference-values): the weight hangs on the plate above Z
  // ≈ 0.8 mm; the probe is 0.5 mm below the tip.
  auto weight_volts = [](double y, double z, double mass_mg) {
    const double arm = 27.0 + y;
    return z > 0.8 ? (0.0052878 * arm + 0.10033) * mass_mg * 9.81e-3 : 0.0;
  };
  auto spring_volts = [](double y, double z, double) {
    const double arm = 27.0 + y;
    return (0.0013044 * arm * arm - 0.099907 * arm + 2.5497) * std::min(0.0, z + 0.5);
  };
  std::vector<std::pair<double, std::string>> weights;
  std::string error;
  for (double m : {43.0, 51.0, 66.0, 100.0, 168.0}) {
    const std::string path = (dir / ("w" + std::to_string(static_cast<int>(m)) + ".tsv")).string();
    error += write_calibration_log(path, weight, weight_volts, m, static_cast<std::uint64_t>(m));
    weights.push_back({m, path});
  }
  const std::string spring_path = (dir / "spring.tsv").string();
  error += write_calibration_log(spring_path, spring, spring_volts, 0, 1);
  if (!error.empty()) state.SkipWithError(error.c_str());
  double worst = 0;
  for (auto _ : state) {
    std::vector<WeightRun> runs;
    for (const auto& [m, path] : weights) runs.push_back({m, load_log_table(path)});
    const SensorCalibrationResult r =
        calibrate_sensor(runs, load_log_table(spring_path), SensorCalibrationOptions{});
    worst = r.max_relative_error();
    benchmark::DoNotOptimize(r.calibration.a2);
  }
  fs::remove_all(dir);
  if (worst > 0.05) state.SkipWithError("calibration of the synthetic logs is off by > 5 %");
  state.counters["ms_per_calibration"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SensorCalibration)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_ArxFit1e6", "ARX fit, 10^6 samples, na = nb = 4", 200.0, "ms_per_fit", true},
       {"BM_SensorCalibration", "sensor calibration, 5 weight logs + spring log", 1000.0,
        "ms_per_calibration", true}});
}
