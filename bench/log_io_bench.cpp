// Log I/O (issue 19): writing the 9-column log through controller::LogWriter as a simulated run
// does (64 rows per write(2)), a 4-column log through core::TextFile as `simulate open-loop`
// does, reading a 10⁶-row log (target ≥ 200 MB/s), and `fit arx` of that log end to end —
// read, then fit (target ≤ 300 ms).
// Run: build/release/bench/log_io_bench
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "bench/verdict_reporter.h"
#include "controller/log_writer.h"
#include "core/text_out.h"
#include "identification/arx.h"
#include "identification/log_table.h"

namespace {

namespace fs = std::filesystem;
using namespace ipamacs;

constexpr long kRows = 1000000;

std::string temp_path(const char* name) {
  return (fs::temp_directory_path() /
          (std::string("ipamacs_log_io_bench_") + std::to_string(::getpid()) + "_" + name))
      .string();
}

// A 10⁶-row open-loop-like log: a second-order ARX system driven by a random input, written
// as `simulate open-loop` writes (fixed decimals). Returns its size [bytes].
std::uintmax_t write_arx_log(const std::string& path) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> d(-1, 1);
  core::TextFile f(path);
  f.text("# time_s\tvoltage_v\tposition_mm\tomega_rad_s\n");
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
  for (long k = 0; k < kRows; ++k) {
    const double u = 6.0 * d(rng);
    const double y = 1.5 * y1 - 0.7 * y2 + 0.01 * u1 + 0.005 * u2;
    f.fixed(1e-3 * static_cast<double>(k), 6).tab().fixed(u, 6).tab().fixed(y, 7).tab();
    f.fixed(y - y1, 6).newline();
    y2 = y1, y1 = y, u2 = u1, u1 = u;
  }
  f.close();
  return fs::file_size(path);
}

void BM_LogWriterRows(benchmark::State& state) {
  const std::string path = temp_path("run.tsv");
  controller::LogRow row;
  for (auto _ : state) {
    controller::LogWriter w(path, true, 64);
    for (long k = 0; k < kRows; ++k) {
      row.time_s = 1e-3 * static_cast<double>(k);
      row.position_mm = {0.1 * std::sin(row.time_s), 0.0, -1.9 + 1e-4 * std::cos(row.time_s)};
      row.force_mn = {0.05, -1.0 + 0.01 * std::sin(3 * row.time_s)};
      row.volts = {0.003, -0.16};
      w.write(row);
    }
    w.flush();
    if (!w.ok()) state.SkipWithError("write failed");
  }
  state.counters["ns_per_row"] = benchmark::Counter(
      static_cast<double>(kRows) * 1e-9 * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  fs::remove(path);
}
BENCHMARK(BM_LogWriterRows)->Unit(benchmark::kMillisecond);

void BM_TextFileRows(benchmark::State& state) {
  const std::string path = temp_path("open_loop.tsv");
  for (auto _ : state) write_arx_log(path);
  state.counters["ns_per_row"] = benchmark::Counter(
      static_cast<double>(kRows) * 1e-9 * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  fs::remove(path);
}
BENCHMARK(BM_TextFileRows)->Unit(benchmark::kMillisecond);

void BM_LogRead(benchmark::State& state) {
  const std::string path = temp_path("read.tsv");
  const double bytes = static_cast<double>(write_arx_log(path));
  for (auto _ : state) {
    const identification::LogTable t = identification::load_log_table(path);
    if (t.rows() != static_cast<std::size_t>(kRows)) state.SkipWithError("rows lost");
    benchmark::DoNotOptimize(t.columns[2].back());
  }
  state.counters["MB_per_s"] = benchmark::Counter(
      bytes * 1e-6 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  fs::remove(path);
}
BENCHMARK(BM_LogRead)->Unit(benchmark::kMillisecond);

void BM_FitArxFromLog(benchmark::State& state) {
  const std::string path = temp_path("fit.tsv");
  write_arx_log(path);
  for (auto _ : state) {
    const identification::LogTable t = identification::load_log_table(path);
    identification::Experiment e;
    e.u = t.column(t.find("voltage_v"));
    e.y = t.column(t.find("position_mm"));
    const identification::ArxModel m = identification::fit_arx({e}, {2, 2, 1});
    benchmark::DoNotOptimize(m.a[0]);
  }
  state.counters["ms_end_to_end"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  fs::remove(path);
}
BENCHMARK(BM_FitArxFromLog)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_LogWriterRows", "9-column log rows through LogWriter (64 per write)", 0.0, "ns_per_row",
        true},
       {"BM_TextFileRows", "4-column log rows through core::TextFile", 0.0, "ns_per_row", true},
       {"BM_LogRead", "reading a 10^6-row log", 200.0, "MB_per_s", false},
       {"BM_FitArxFromLog", "fit arx of a 10^6-row log, read + fit", 300.0, "ms_end_to_end",
        true}});
}
