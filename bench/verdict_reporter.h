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
  double limit;  ///< target value of the counter; <= 0: no target (a baseline)
  std::string counter = "sim_s_per_wall_s";
  bool at_most = false;  ///< the counter must stay at or below the limit (a cost)
};

class VerdictReporter : public benchmark::ConsoleReporter {
 public:
  explicit VerdictReporter(std::vector<Target> targets) : targets_(std::move(targets)) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (!r.aggregate_name.empty() && r.aggregate_name != "median") continue;
      for (const auto& [name, counter] : r.counters) {
        rates_[r.run_name.function_name + "/" + name] = counter.value;
      }
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nagainst the issue targets (one core unless the label says otherwise):\n");
    for (const Target& t : targets_) {
      auto it = rates_.find(t.benchmark + "/" + t.counter);
      if (it == rates_.end()) continue;
      const bool met = t.at_most ? it->second <= t.limit : it->second >= t.limit;
      if (t.limit <= 0.0 && t.counter == "sim_s_per_wall_s") {  // a baseline
        std::printf("  %-52s %9.0fx  (no target; for comparison)\n", t.label.c_str(), it->second);
      } else if (t.limit <= 0.0) {  // a figure without a target
        std::printf("  %-52s %9.3f %s  (no target; for comparison)\n", t.label.c_str(), it->second,
                    t.counter.c_str());
      } else if (t.counter == "sim_s_per_wall_s") {
        std::printf("  %-52s %9.0fx  target >= %.0fx: %s\n", t.label.c_str(), it->second, t.limit,
                    met ? "MET" : "MISSED");
      } else {
        std::printf("  %-52s %9.3f %s  target %s %.3g: %s\n", t.label.c_str(), it->second,
                    t.counter.c_str(), t.at_most ? "<=" : ">=", t.limit, met ? "MET" : "MISSED");
      }
    }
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
