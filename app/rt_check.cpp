// ipamacs rt-check: the control loop's wake-up latency on this machine.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.h"
#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/loopback_rig.h"
#include "hw/realtime_setup.h"

namespace ipamacs::app {
namespace {

struct RtCheckOptions {
  double freq_hz = 1000.0;
  double duration_s = 10.0;
  int priority = 80;
  std::string calib = default_calibration_file();
};

class NullLog final : public controller::LogSink {
 public:
  void write(const controller::LogRow&) noexcept override {}
};

void run_rt_check(const RtCheckOptions& o) {
  const long ms = std::lround(o.duration_s * 1e3);
  const controller::PatternFile patterns = controller::parse_pattern_file(
      "dt=" + std::to_string(ms) + ": fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n", "rt-check");
  controller::ControlOptions options;
  options.frequency_hz = o.freq_hz;
  options.tare_s = 0.0;
  options.max_missed_deadlines = 0;  // it measures missed deadlines: none may end the check
  options.validate();
  hw::LoopbackRig rig;
  // The loop converts the (constant) force readings like a real run: it needs the
  // calibration of both channels.
  controller::ControlProgram program(patterns, controller::load_calibration_file(o.calib), options,
                                     rig.handles());
  const hw::RealtimeSetup rt(o.priority);
  for (const std::string& w : rt.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("rt-check: the control loop at %g Hz for %g s on the %s, %s\n", o.freq_hz,
              o.duration_s, rig.name(), rt.text().c_str());
  std::fflush(stdout);
  NullLog log;
  const controller::RunSummary s = program.run(log);
  const hw::LatencyStats& l = s.latency;
  std::printf("  periods:   %ld of %.3f ms\n", s.periods, 1e3 / o.freq_hz);
  std::printf(
      "  wake-up:   median %.1f µs, p99 %.1f µs, p99.9 %.1f µs, max %.1f µs (mean %.1f µs)\n",
      1e6 * l.median_s, 1e6 * l.p99_s, 1e6 * l.p999_s, 1e6 * l.max_s, 1e6 * l.mean_s);
  std::printf(
      "  deadlines: %ld missed (the loop was already late when it asked to sleep), "
      "longest run %ld\n",
      l.missed, l.longest_streak);
  const double period = 1.0 / o.freq_hz;
  std::printf("  verdict:   %s\n",
              l.missed == 0 && l.p999_s < 0.5 * period
                  ? "this machine sustains the frequency (p99.9 below half a period, none missed)"
                  : "marginal: missed deadlines or p99.9 above half a period; use a lower --freq "
                    "or real-time scheduling");
}

}  // namespace

void add_rt_check(CLI::App& app) {
  auto o = std::make_shared<RtCheckOptions>();
  auto* cmd = app.add_subcommand(
      "rt-check",
      "Measure the control loop's wake-up latency on this machine: the control program's\n"
      "own loop (absolute deadlines on CLOCK_MONOTONIC, SCHED_FIFO and locked memory when\n"
      "permitted) on a rig with no devices, reporting median, p99, p99.9 and maximum\n"
      "lateness and missed deadlines, so you can choose the operation frequency.\n"
      "Example: ipamacs rt-check --freq 1000 --duration 30");
  cmd->add_option("--freq", o->freq_hz, "Operation frequency [Hz]")
      ->check(in_range(1.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "Duration [s]")
      ->check(in_range(0.01, 86400.0))
      ->capture_default_str();
  cmd->add_option("--priority", o->priority, "SCHED_FIFO priority to ask for (0: normal)")
      ->check(in_range(0, 99))
      ->capture_default_str();
  cmd->add_option("--calib", o->calib, "Calibration file the loop's force conversion uses")
      ->capture_default_str();
  cmd->callback([o]() { run_rt_check(*o); });
}

}  // namespace ipamacs::app
