// ipamacs run PATTERNS / ipamacs check PATTERNS: the control program on the rig the
// rig file describes (default: the simulated reference rig).
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/exit_status.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/gains_file.h"
#include "controller/log_writer.h"
#include "controller/pattern_file.h"
#include "controller/threaded_log_writer.h"
#include "hw/realtime_setup.h"
#include "hw/rig/rig_factory.h"

namespace ipamacs::app {
namespace {

struct RunOptions {
  std::string patterns;
  std::string rig = IPAMACS_DEFAULT_RIG;
  std::string calib = IPAMACS_DEFAULT_CALIB;
  std::string gains;
  double freq_hz = 50.0;
  std::string filter = "mean";
  std::size_t samples = 10;
  double cutoff_hz = 10.0;
  bool no_correction = false;
  std::int64_t seed = -1;
  std::string log = "run.tsv";
  bool log_header = false;
  std::string plot;
  double force_limit_mn = 40.0;
  bool trigger_with_motion = false;
  bool published_pid = false;
  bool published_formula = false;
  double max_tracking_error_mm = 0.0;
  std::vector<double> zero;
  double following_error_limit_mm = 0.5;
  long max_missed = 10;
  bool reference = false;
};

// SIGINT/SIGTERM during a run: the first one asks the control loop to stop (it halts every
// axis at its next period, stops the trigger and finishes the log); later ones only say that
// the stop is under way, so a second Ctrl-C never cuts the stop short and never leaves a
// stage moving. The previous handlers come back when the run is over.
std::atomic<int> g_stop_request{0};

extern "C" void on_stop_signal(int sig) {
  int expected = 0;
  if (!g_stop_request.compare_exchange_strong(expected, sig)) {
    static const char kMsg[] = "\nipamacs: stopping all axes and finishing the log...\n";
    const ssize_t ignored = write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
    (void)ignored;
  }
}

class StopOnSignals {
 public:
  StopOnSignals() {
    g_stop_request.store(0);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopOnSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
  const std::atomic<int>* flag() const { return &g_stop_request; }

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// Hardware backends: servo and reference state before the first move. With --reference the
// axes are switched on and referenced (the only way referencing ever happens); without it a
// rig that is not ready is refused with what is wrong.
void make_ready(hw::RigBackend& backend, bool reference, const std::atomic<int>* stop) {
  if (reference) {
    std::fprintf(stderr, "preparing %s: servo on, referencing...\n", backend.name());
    backend.activate(true, stop);
  }
  const std::vector<std::string> problems = backend.readiness_problems();
  if (problems.empty()) {
    backend.activate(false, stop);  // ready: switches nothing on (after --reference: no-op)
    return;
  }
  std::string text = reference ? "the rig is not ready after referencing; the run did not start:"
                               : "the rig is not ready, nothing was moved:";
  for (const std::string& p : problems) text += "\n  " + p;
  if (!reference) {
    text += "\n(run with --reference to switch the servos on and reference the axes first)";
  }
  throw std::runtime_error(text);
}

controller::ControlOptions control_options(const RunOptions& o) {
  controller::ControlOptions c;
  c.frequency_hz = o.freq_hz;
  c.smoothing = controller::parse_smoothing_kind(o.filter);
  c.samples = o.samples;
  c.cutoff_hz = o.cutoff_hz;
  c.velocity_correction = !o.no_correction;
  c.force_limit_mn = o.force_limit_mn;
  c.trigger_with_motion = o.trigger_with_motion;
  c.published_formula = o.published_formula;
  c.max_tracking_error_mm = o.max_tracking_error_mm;
  c.following_error_limit_mm = o.following_error_limit_mm;
  c.max_missed_deadlines = o.max_missed;
  if (!o.gains.empty()) {
    const controller::GainsFile g = controller::load_gains_file(o.gains);
    c.gains = g.gains;
    c.pid_form = g.form;
  }
  if (o.published_pid) c.pid_form = controller::PidForm::kPublished;
  if (!o.zero.empty()) c.zero_mm = std::array<double, 3>{o.zero[0], o.zero[1], o.zero[2]};
  c.validate();
  return c;
}

std::optional<controller::CalibrationFile> load_calibration(const std::string& path) {
  if (path.empty() || path == "none") return std::nullopt;
  return controller::load_calibration_file(path);
}

// The options of both `run` and `check`: check validates exactly what run would (the same
// control options, gains, calibration and rig).
void add_shared(CLI::App& cmd, RunOptions& o) {
  cmd.add_option("PATTERNS", o.patterns, "Movement-pattern file (SPEC §7.1)")->required();
  cmd.add_option("--rig", o.rig, "Rig description file: which rig ([rig] backend) and its model")
      ->capture_default_str();
  cmd.add_option("--calib", o.calib, "Calibration-coefficient file (SPEC §7.2), 'none' for none")
      ->capture_default_str();
  cmd.add_option("--freq", o.freq_hz, "Operation frequency [Hz] (published program: 50)")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  cmd.add_option("--zero", o.zero,
                 "Zero position X,Y,Z [mm from the middle of travel]: the axes move there "
                 "first; abs() targets and logged positions are relative to it")
      ->delimiter(',')
      ->expected(3);
  cmd.add_option("--gains", o.gains, "Force-controller gains file (TOML; default: published)");
  cmd.add_option("--filter", o.filter, "Force smoothing per period: mean, median or lowpass")
      ->check(CLI::IsMember({"mean", "median", "lowpass"}))
      ->capture_default_str();
  cmd.add_option("--samples", o.samples, "Use the last N samples of each period (0: all)")
      ->capture_default_str();
  cmd.add_option("--cutoff", o.cutoff_hz, "Low-pass cut-off [Hz]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--no-velocity-correction", o.no_correction,
               "Send the intended velocities uncorrected (SPEC §6.5)");
  cmd.add_option("--force-limit", o.force_limit_mn,
                 "|F| above this stops all axes [mN]; force references must stay inside it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--trigger-with-motion", o.trigger_with_motion,
               "Start the camera trigger after the first motion command of each pattern, "
               "so the published ~32 ms trigger-to-motion lag disappears");
  cmd.add_option("--following-error-limit", o.following_error_limit_mm,
                 "Stop all axes when an axis' following error (profile - actual) exceeds "
                 "this [mm] (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--max-missed-deadlines", o.max_missed,
                 "Stop all axes after this many control periods missed in a row "
                 "(real-time rigs; 0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("--published-formula", o.published_formula,
               "Position formulas by the published law v = (f(t+T) - f(t))/T (a distance a "
               "period misses is never made up; v_ref uncorrected where the correction has no "
               "root) instead of tracking the absolute trajectory x0 + f(t) - f(0)");
  cmd.add_option("--max-tracking-error", o.max_tracking_error_mm,
                 "Stop all axes when an axis' position deviates from its ideal trajectory by "
                 "more than this [mm] (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("--published-pid", o.published_pid,
               "Use the literal period-bound force law of SPEC §6.4 instead of the "
               "rate-independent form");
}

// The files the run reads, for the output checks.
std::vector<NamedPath> inputs_of(const RunOptions& o) {
  std::vector<NamedPath> in = {{"PATTERNS", "pattern file", o.patterns},
                               {"--rig", "rig file", o.rig},
                               {"--gains", "gains file", o.gains}};
  if (o.calib != "none") in.push_back({"--calib", "calibration file", o.calib});
  return in;
}

int run_check(const RunOptions& o) {
  const controller::PatternFile patterns = controller::load_pattern_file(o.patterns);
  const auto calibration = load_calibration(o.calib);
  const controller::ControlOptions options = control_options(o);
  auto backend = hw::make_rig_backend(o.rig);
  for (const std::string& n : backend->notices()) std::fprintf(stderr, "note: %s\n", n.c_str());
  const auto issues = controller::check_program(patterns, calibration, options, backend->handles());
  const std::vector<std::string> rig_problems = backend->readiness_problems();
  double total_ms = 0;
  for (const auto& p : patterns.patterns) total_ms += p.duration_ms;
  for (const auto& i : issues) std::printf("%s\n", i.text().c_str());
  for (const auto& p : rig_problems) std::printf("%s: %s\n", o.rig.c_str(), p.c_str());
  const std::size_t n = issues.size() + rig_problems.size();
  if (n != 0) {
    std::printf("%s: %zu problem%s; nothing would run\n", o.patterns.c_str(), n, n == 1 ? "" : "s");
    return 1;
  }
  std::printf("%s: OK, %zu pattern%s, %.3f s at %g Hz on the %s\n", o.patterns.c_str(),
              patterns.patterns.size(), patterns.patterns.size() == 1 ? "" : "s", total_ms * 1e-3,
              o.freq_hz, backend->name());
  return 0;
}

// The exit status of a run that ended (exit_status.h).
int status_of(const controller::RunSummary& s) {
  if (!s.stop_failures.empty()) return kExitStopFailure;
  if (!s.aborted) return kExitOk;
  if (s.stop_signal == SIGINT || s.stop_signal == SIGTERM) return kExitSignalBase + s.stop_signal;
  return kExitRunFault;
}

// Tracking error per axis and pattern (the worst named), and the late-period warning.
void print_tracking(const controller::RunSummary& s, const controller::PatternFile& patterns) {
  if (s.worst_tracking >= 0) {
    const controller::TrackingError& w = s.tracking[static_cast<std::size_t>(s.worst_tracking)];
    const controller::Pattern& p = patterns.patterns[static_cast<std::size_t>(w.pattern)];
    std::printf(
        "  tracking:  worst: pattern %d (%s:%d) %c axis, max %.3f µm at %.3f s, RMS %.3f µm\n",
        w.pattern + 1, patterns.source.c_str(), p.line, "XYZ"[w.axis], w.max_mm * 1e3, w.max_at_s,
        w.rms_mm * 1e3);
    constexpr std::size_t kListed = 30;
    for (std::size_t k = 0; k < s.tracking.size() && k < kListed; ++k) {
      const controller::TrackingError& t = s.tracking[k];
      std::printf("    pattern %d %c: RMS %.3f µm, max %.3f µm\n", t.pattern + 1, "XYZ"[t.axis],
                  t.rms_mm * 1e3, t.max_mm * 1e3);
    }
    if (s.tracking.size() > kListed) {
      std::printf("    (%zu more axis-patterns not listed)\n", s.tracking.size() - kListed);
    }
  }
  if (!s.tracking_warning.empty()) {
    std::fprintf(stderr, "warning: %s\n", s.tracking_warning.c_str());
    std::printf("  WARNING:   %s\n", s.tracking_warning.c_str());
  }
}

void run_patterns(const RunOptions& o) {
  // Everything is read and validated before anything moves or is written: the files, the
  // options, the output paths (never an input), the patterns against the rig (before the
  // servos are switched on or referenced), and only then does anything reach a device.
  const controller::PatternFile patterns = controller::load_pattern_file(o.patterns);
  const auto calibration = load_calibration(o.calib);
  const controller::ControlOptions options = control_options(o);
  check_outputs({{"--log", "log file", o.log}, {"--plot", "plot", o.plot}}, inputs_of(o));
  // Declared before the backend so that it goes after it: its destructor unlocks the memory
  // of the whole process, which the backend's servo threads (analog axes) still rely on.
  std::unique_ptr<hw::RealtimeSetup> rt;
  auto backend = hw::make_rig_backend(
      o.rig, o.seed >= 0 ? std::optional<std::uint64_t>(o.seed) : std::nullopt);
  StopOnSignals signals;  // from here on, Ctrl-C stops the axes instead of killing us
  controller::ControlOptions run_options = options;
  run_options.stop_request = signals.flag();
  // The program checks everything against the rig when it is made. Without --reference the
  // rig stands where the run starts, so it is made now, before anything reaches a device;
  // with --reference the patterns are checked now as far as positions are known, and the
  // program is made (and checks again, from the referenced positions) after the preparation.
  auto make_program = [&]() {
    try {
      return std::make_unique<controller::ControlProgram>(patterns, calibration, run_options,
                                                          backend->handles());
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string(e.what()) + "\nnothing was moved");
    }
  };
  std::unique_ptr<controller::ControlProgram> program;
  if (o.reference) {
    const auto issues =
        controller::check_program(patterns, calibration, options, backend->handles(), false);
    if (!issues.empty()) {
      std::string text;
      for (const auto& i : issues) text += (text.empty() ? "" : "\n") + i.text();
      throw std::runtime_error(text + "\nnothing was moved");
    }
  } else {
    program = make_program();
  }
  for (const std::string& n : backend->notices()) std::fprintf(stderr, "note: %s\n", n.c_str());
  make_ready(*backend, o.reference, signals.flag());
  if (const int sig = signals.flag()->load()) {  // during the checks or referencing: no run
    throw CommandFailure(kExitSignalBase + sig,
                         std::string(sig == SIGTERM ? "terminated" : "interrupted") +
                             " during the preparation; the run did not start");
  }
  if (!program) program = make_program();
  // Simulated time: rows are written as they come (the loop waits for nothing). Wall
  // time: a writer thread takes them from a preallocated ring, so the period never
  // waits for the disk, and the loop asks for real-time scheduling.
  std::unique_ptr<controller::LogWriter> direct;
  std::unique_ptr<controller::ThreadedLogWriter> threaded;
  controller::LogSink* log = nullptr;
  if (backend->real_time()) {
    threaded = std::make_unique<controller::ThreadedLogWriter>(o.log, o.log_header);
    log = threaded.get();
    rt = std::make_unique<hw::RealtimeSetup>(80);
    for (const std::string& w : rt->warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());
  } else {
    direct = std::make_unique<controller::LogWriter>(o.log, o.log_header);
    log = direct.get();
  }

  double total_s = 0;
  for (const auto& p : patterns.patterns) total_s += p.duration_ms * 1e-3;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  const bool tty = isatty(fileno(stderr));
  const controller::RunSummary s = program->run(*log, [&](int k, int n, double t) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last).count() < 0.5) return;
    last = now;
    std::fprintf(stderr, "%s  pattern %d of %d, %.2f of %.2f s%s", tty ? "\r" : "", k + 1, n, t,
                 total_s, tty ? "   " : "\n");
  });
  backend->deactivate();  // the lifecycle's end: halts what activate() started
  if (tty) std::fprintf(stderr, "\r%60s\r", "");
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf(
      "run: %s on the %s at %g Hz (%s, %zu samples, velocity correction %s, formulas: %s)\n",
      o.patterns.c_str(), backend->name(), o.freq_hz, o.filter.c_str(), o.samples,
      o.no_correction ? "off" : "on", s.formula_law.c_str());
  std::printf("  patterns:  %d of %zu run, %ld periods, %.3f s\n", s.patterns_run,
              patterns.patterns.size(), s.periods, s.duration_s);
  controller::RunSummary summary = s;
  if (threaded) threaded->finish();
  const long rows = threaded ? threaded->rows() : direct->rows();
  if (const char* lost = log->failure(); lost && !summary.aborted) {
    // The writer thread failed on the last rows, after the loop had ended.
    summary.aborted = true;
    summary.log_failed = true;
    summary.stop_reason = lost;
  }
  std::printf("  log:       %ld rows -> %s%s\n", rows, o.log.c_str(),
              summary.log_failed ? " (INCOMPLETE: the log lost rows, see below)" : "");
  std::printf("  forces:    lateral %.3f … %.3f mN, normal %.3f … %.3f mN\n", s.force_min_mn[0],
              s.force_max_mn[0], s.force_min_mn[1], s.force_max_mn[1]);
  std::printf(
      "  events:    %ld limit clips, %ld periods without exact velocity correction, "
      "%ld camera frames, %ld overruns\n",
      s.limit_events, s.uncorrectable, s.trigger_edges, s.overruns);
  if (s.first_limit_axis >= 0) {
    std::printf("  limits:    first clip at %.3f s: %c axis at its %s\n", s.first_limit_s,
                "XYZ"[s.first_limit_axis], s.first_limit_what.c_str());
  }
  print_tracking(s, patterns);
  if (backend->real_time()) {
    std::printf("  timing:    %s; %s\n", s.latency.text().c_str(), rt->text().c_str());
  } else {
    std::printf("  speed:     %.3f s in %.3f s wall (%.0fx real time)\n", s.duration_s, wall,
                s.duration_s / wall);
  }
  if (!o.plot.empty() && rows > 0) {
    plot_log({o.plot,
              "ipamacs run " + o.patterns,
              o.log,
              "time [s]",
              "position [mm]",
              "force [mN]",
              {{3, "X [mm]", false},
               {4, "Y [mm]", false},
               {5, "Z [mm]", false},
               {6, "lateral force [mN]", true},
               {7, "normal force [mN]", true}}});
    std::printf("  plot:      %s\n", o.plot.c_str());
  }
  const int status = status_of(summary);
  if (!summary.stop_failures.empty()) {
    std::printf("  STOP FAILURES: %s (check the stages!)\n", summary.stop_failures.c_str());
    std::printf(
        "  stopped:   %s; the stop did NOT reach every axis (above), log %s\n",
        summary.aborted ? summary.stop_reason.c_str() : "at the end of the run",
        summary.log_failed ? "complete only up to the failed write" : "complete up to the stop");
    std::fflush(stdout);
    throw CommandFailure(
        status,
        "run stopped: " + (summary.aborted ? summary.stop_reason : std::string("stop failed")) +
            "; some axes may still move: check the stages");
  }
  if (summary.aborted) {
    std::printf("  stopped:   %s; all axes halted, log %s\n", summary.stop_reason.c_str(),
                summary.log_failed ? "complete up to the last row written before the failure"
                                   : "complete up to the stop");
    std::fflush(stdout);
    throw CommandFailure(status, "run stopped: " + summary.stop_reason);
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
  run->add_option("--log", o->log, "Log file (9 TAB-separated columns, SPEC §7.3)")
      ->capture_default_str();
  run->add_flag("--log-header", o->log_header, "Start the log with a '#' header line");
  run->add_option("--plot", o->plot, "Draw positions and forces as a PNG (gnuplot)");
  run->add_flag("--reference", o->reference,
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
