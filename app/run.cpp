// ipamacs run PATTERNS / ipamacs check PATTERNS: the control program on the rig the
// rig file describes (default: the simulated reference rig). The session around it (order of
// checks, signals, referencing, log writer, real-time setup, summary) is the library
// session/run_session.h; this file maps the command line onto it and its outcome onto the
// exit status.
#include <signal.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/exit_status.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "controller/smoothing.h"
#include "hw/rig/rig_factory.h"
#include "session/run_report.h"
#include "session/run_session.h"

namespace ipamacs::app {
namespace {

// The command line's view of session::RunOptions. Every control default is
// controller::ControlOptions' (bound directly, or, for the options the command line spells
// differently, initialised from it): one set of defaults.
struct RunOptions {
  session::RunOptions session;
  std::string filter = controller::smoothing_kind_name(controller::ControlOptions{}.smoothing);
  bool no_correction = !controller::ControlOptions{}.velocity_correction;
  std::int64_t seed = -1;
  std::string plot;
  std::vector<double> zero;
  RunOptions() {
    session.rig_file = IPAMACS_DEFAULT_RIG;
    session.calibration_file = IPAMACS_DEFAULT_CALIB;
  }
  // The command line's spellings, into the session's options.
  session::RunOptions resolved() const {
    session::RunOptions r = session;
    r.control.smoothing = controller::parse_smoothing_kind(filter);
    r.control.velocity_correction = !no_correction;
    if (!zero.empty()) r.control.zero_mm = std::array<double, 3>{zero[0], zero[1], zero[2]};
    if (!plot.empty()) r.extra_outputs.push_back({"--plot", "plot", plot});
    r.message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    return r;
  }
  session::BackendFactory backend() const {
    const std::string rig = session.rig_file;
    const std::optional<std::uint64_t> s =
        seed >= 0 ? std::optional<std::uint64_t>(seed) : std::nullopt;
    return [rig, s]() { return hw::make_rig_backend(rig, s); };
  }
};

// The options of both `run` and `check`: check validates exactly what run would (the same
// control options, gains, calibration and rig).
void add_shared(CLI::App& cmd, RunOptions& cli) {
  session::RunOptions& o = cli.session;
  controller::ControlOptions& c = o.control;
  cmd.add_option("PATTERNS", o.patterns_file,
                 "Movement-pattern file (docs/file_formats.md#patterns)")
      ->required();
  cmd.add_option("--rig", o.rig_file,
                 "Rig description file: which rig ([rig] backend) and its model")
      ->capture_default_str();
  cmd.add_option("--calib", o.calibration_file,
                 "Calibration-coefficient file (docs/file_formats.md#calibration), 'none' for none")
      ->capture_default_str();
  cmd.add_option("--freq", c.frequency_hz, "Operation frequency [Hz] (published program: 50)")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  cmd.add_option("--zero", cli.zero,
                 "Zero position X,Y,Z [mm from the middle of travel]: the axes move there "
                 "first; abs() targets and logged positions are relative to it")
      ->delimiter(',')
      ->expected(3);
  cmd.add_option("--gains", o.gains_file, "Force-controller gains file (TOML; default: published)");
  cmd.add_option("--filter", cli.filter, "Force smoothing per period: mean, median or lowpass")
      ->check(CLI::IsMember({"mean", "median", "lowpass"}))
      ->capture_default_str();
  cmd.add_option("--samples", c.samples, "Use the last N samples of each period (0: all)")
      ->capture_default_str();
  cmd.add_option("--cutoff", c.cutoff_hz, "Low-pass cut-off [Hz]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag(
      "--no-velocity-correction", cli.no_correction,
      "Send the intended velocities uncorrected (docs/control_laws.md#velocity-correction)");
  cmd.add_option("--force-limit", c.force_limit_mn,
                 "|F| above this stops all axes [mN]; force references must stay inside it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--trigger-with-motion", c.trigger_with_motion,
               "Start the camera trigger after the first motion command of each pattern, "
               "so the published ~32 ms trigger-to-motion lag disappears");
  cmd.add_option("--following-error-limit", c.following_error_limit_mm,
                 "Stop all axes when an axis' following error (profile - actual) exceeds "
                 "this [mm] (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--max-missed-deadlines", c.max_missed_deadlines,
                 "Stop all axes after this many control periods missed in a row "
                 "(real-time rigs; 0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("--published-formula", c.published_formula,
               "Position formulas by the published law v = (f(t+T) - f(t))/T (a distance a "
               "period misses is never made up; v_ref uncorrected where the correction has no "
               "root) instead of tracking the absolute trajectory x0 + f(t) - f(0)");
  cmd.add_option("--max-tracking-error", c.max_tracking_error_mm,
                 "Stop all axes when an axis' position deviates from its ideal trajectory by "
                 "more than this [mm] (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag(
      "--published-pid", o.published_pid,
      "Use the literal period-bound force law of docs/control_laws.md#force-pid instead of the "
      "rate-independent form");
}

int run_check(const RunOptions& cli) {
  session::RunSession session(cli.resolved(), cli.backend());
  const session::CheckResult c = session.check();
  const session::RunOptions& o = session.options();
  for (const auto& i : c.issues) std::printf("%s\n", i.text().c_str());
  for (const auto& p : c.rig_problems) std::printf("%s: %s\n", o.rig_file.c_str(), p.c_str());
  const std::size_t n = c.issues.size() + c.rig_problems.size();
  if (n != 0) {
    std::printf("%s: %zu problem%s; nothing would run\n", o.patterns_file.c_str(), n,
                n == 1 ? "" : "s");
    return 1;
  }
  std::printf("%s: OK, %zu pattern%s, %.3f s at %g Hz on the %s\n", o.patterns_file.c_str(),
              c.patterns, c.patterns == 1 ? "" : "s", c.total_s, session.control().frequency_hz,
              c.backend_name.c_str());
  return 0;
}

// The exit status of a run that ended (exit_status.h).
int status_of(const session::SessionResult& r) {
  switch (r.outcome()) {
    case session::Outcome::kCompleted:
      return kExitOk;
    case session::Outcome::kFault:
      return kExitRunFault;
    case session::Outcome::kStopFailure:
      return kExitStopFailure;
    case session::Outcome::kSignal:
      return kExitSignalBase + r.summary.stop_signal;
  }
  return kExitRunFault;
}

void run_patterns(const RunOptions& cli) {
  session::RunSession session(cli.resolved(), cli.backend());
  try {
    session.reference();  // validate → prepare the backend → readiness / referencing
  } catch (const session::Interrupted& e) {
    throw CommandFailure(kExitSignalBase + e.signal(), e.what());
  }
  const session::RunOptions& o = session.options();
  double total_s = 0;
  for (const auto& p : session.patterns().patterns) total_s += p.duration_ms * 1e-3;
  auto last = std::chrono::steady_clock::now();
  const bool tty = isatty(fileno(stderr));
  const session::SessionResult r = session.run([&](int k, int n, double t) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last).count() < 0.5) return;
    last = now;
    std::fprintf(stderr, "%s  pattern %d of %d, %.2f of %.2f s%s", tty ? "\r" : "", k + 1, n, t,
                 total_s, tty ? "   " : "\n");
  });
  if (tty) std::fprintf(stderr, "\r%60s\r", "");
  if (!r.summary.tracking_warning.empty()) {
    std::fprintf(stderr, "warning: %s\n", r.summary.tracking_warning.c_str());
  }
  std::fputs(session::format_run_summary(session, r).c_str(), stdout);
  if (!cli.plot.empty() && r.log_rows > 0) {
    plot_log({cli.plot,
              "ipamacs run " + o.patterns_file,
              o.log_file,
              "time [s]",
              "position [mm]",
              "force [mN]",
              {{3, "X [mm]", false},
               {4, "Y [mm]", false},
               {5, "Z [mm]", false},
               {6, "lateral force [mN]", true},
               {7, "normal force [mN]", true}}});
    std::printf("  plot:      %s\n", cli.plot.c_str());
  }
  if (r.outcome() != session::Outcome::kCompleted) {
    std::fputs(session::format_run_stop(r).c_str(), stdout);
    std::fflush(stdout);
    throw CommandFailure(status_of(r), session::run_stop_message(r));
  }
}

}  // namespace

void add_run(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* run = app.add_subcommand(
      "run",
      "Run a movement-pattern file with the control program on the rig of --rig\n"
      "(default: the simulated reference rig) and stream the 9-column log.\n"
      "Example: ipamacs run data/patterns/wedge_force_feedback.txt --log wedge.tsv --plot "
      "wedge.png");
  add_shared(*run, *o);
  run->footer(
      "Everything is validated before anything moves or is written; a fault during the run\n"
      "halts all axes and leaves the log complete up to it. Exit status: 0 done, 1 input\n"
      "refused (nothing moved), 2 usage, 3 a fault ended the run, 4 the stop did not reach\n"
      "every axis, 130/143 Ctrl-C/SIGTERM.");
  run->add_option("--seed", o->seed, "Noise seed of the simulated rig (default: rig file)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--log", o->session.log_file,
                  "Log file (9 TAB-separated columns, docs/file_formats.md#log)")
      ->capture_default_str();
  run->add_flag("--log-header", o->session.log_header, "Start the log with a '#' header line");
  run->add_option("--plot", o->plot, "Draw positions and forces as a PNG (gnuplot)");
  run->add_flag("--reference", o->session.reference,
                "Hardware axes: switch the servos on and reference them (FRF/FNL/FPL as the "
                "rig file says) before the run; without it a rig that is not ready is refused");
  run->callback([o]() { run_patterns(*o); });

  auto c = std::make_shared<RunOptions>();
  auto* check = app.add_subcommand(
      "check",
      "Validate a movement-pattern file without running it, exactly as 'run' would with the\n"
      "same options: syntax, expressions finite over the whole pattern, force references\n"
      "inside --force-limit, patterns at least half a period long, travel range, velocity\n"
      "limit, camera buffer, F() only where a force channel exists, calibration where\n"
      "forces are needed, the rig file and the rig's readiness. Exit status 1 on any problem.");
  add_shared(*check, *c);
  check->callback([c]() {
    if (run_check(*c) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace ipamacs::app
