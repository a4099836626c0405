#pragma once
// Console reporter that prints Google Benchmark's table, then one line per issue
// target: the measured simulated-seconds-per-wall-second (counter sim_s_per_wall_s,
// the median when --benchmark_repetitions is given) against the target.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace ipamacs::bench {

struct Target {
  std::string benchmark;  ///< function name, e.g. "BM_ClosedLoopMoves"
  std::string label;
  double min_rate;  ///< simulated s per wall s
};

class VerdictReporter : public benchmark::ConsoleReporter {
 public:
  explicit VerdictReporter(std::vector<Target> targets) : targets_(std::move(targets)) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (!r.aggregate_name.empty() && r.aggregate_name != "median") continue;
      auto it = r.counters.find("sim_s_per_wall_s");
      if (it != r.counters.end()) rates_[r.run_name.function_name] = it->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nsimulated seconds per wall second (one core):\n");
    for (const Target& t : targets_) {
      auto it = rates_.find(t.benchmark);
      if (it == rates_.end()) continue;
      std::printf("  %-52s %9.0fx  target >= %.0fx: %s\n", t.label.c_str(), it->second, t.min_rate,
                  it->second >= t.min_rate ? "MET" : "MISSED");
    }
  }
  double rate(const std::string& benchmark) const {
    auto it = rates_.find(benchmark);
    return it == rates_.end() ? 0.0 : it->second;
  }

 private:
  std::vector<Target> targets_;
  std::map<std::string, double> rates_;
};

/// Runs the registered benchmarks with the verdict reporter.
inline int run_with_verdicts(int argc, char** argv, std::vector<Target> targets) {
  benchmark::Initialize(&argc, argv);
  VerdictReporter reporter(std::move(targets));
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

}  // namespace ipamacs::bench
