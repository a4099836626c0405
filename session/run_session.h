#pragma once
// The run session: everything `ipamacs run` and `ipamacs check` do around the control
// program (controller/control_program.h), as a library, so that anyone embedding the
// controller gets the same order of checks, the same safe stop and the same summary.
//
// Phases, in this order (each calls the ones before it that have not run yet):
//   validate()         reads and checks, touching no device and writing nothing: the pattern
//                      file, the calibration file, the control options (the gains file, then
//                      ControlOptions::validate), the outputs (the log and extra_outputs
//                      against every input and each other, session/output_paths.h).
//   prepare_backend()  makes the backend (the factory), catches SIGINT/SIGTERM from here on
//                      (catch_signals), checks the program against the rig: without
//                      `reference` the ControlProgram is made now (its constructor checks
//                      everything), with it check_program() runs as far as positions are
//                      known; then the backend's notices are reported.
//   reference()        readiness: with `reference` the backend is prepared (servo on,
//                      referencing: this MOVES the stages), then readiness_problems() must be
//                      empty; a stop signal that came during the phases so far ends the
//                      session here (Interrupted); the program is made if it was not.
//   run()              the log writer (LogWriter on simulated time; ThreadedLogWriter, then
//                      hw::RealtimeSetup at realtime_priority, on real-time rigs), the control
//                      program's run, the writer finished; returns the SessionResult.
//   summary            format_run_summary() / format_run_stop() (session/run_report.h).
// check() is `ipamacs check`: validate() without the outputs, the backend, check_program()
// and readiness_problems(), all reported instead of thrown.
//
// Throws: every refusal before anything moves throws (std::runtime_error, or the file
// readers' and ControlOptions' std::invalid_argument / std::runtime_error with their located
// messages; the CLI's exit status 1), Interrupted for a stop signal before the run started
// (status 128 + signal). run() itself does not throw for a fault during the run: the
// SessionResult's outcome() says how it ended (the CLI's 0, 3, 4 or 128 + signal).
//
// `ipamacs tune` and `ipamacs experiment` do not run a RunSession: they run many control
// programs at once (threads) on simulated rigs, with in-memory log sinks and tapped axes, so
// process-wide signal handlers, readiness and referencing (a simulated rig is always ready),
// a log file and real-time scheduling have no place there. They share the control defaults
// (ControlOptions) and the run summary's text (session/run_report.h: run_note).
//
// One session at a time per process catches signals (session/stop_on_signals.h). The
// session owns the backend, the program, the log writer and the real-time setup; they go in
// the reverse order (log writer, program, signal handlers, backend, real-time setup: memory
// stays locked until the backend's servo threads are gone).
//
//   RunSession s(options, [&] { return hw::make_rig_backend(options.rig_file); });
//   const SessionResult r = s.run();   // validate → prepare_backend → reference → run
//   std::fputs(format_run_summary(s, r).c_str(), stdout);

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/interfaces.h"
#include "session/output_paths.h"

namespace ipamacs::session {

/// What a session runs, and how. Control defaults are ControlOptions' (controller/
/// control_program.h): the one set the CLI shows as its defaults.
struct RunOptions {
  std::string patterns_file;  ///< movement-pattern file (PATTERNS)
  /// Rig description file (--rig): named in messages and checked as an input; the backend
  /// itself comes from the session's factory.
  std::string rig_file;
  /// Calibration file (--calib); empty or "none": no calibration.
  std::string calibration_file;
  /// Force-controller gains file (--gains); empty: control.gains and control.pid_form as set.
  std::string gains_file;
  /// --published-pid: the published force law, also over a gains file's form.
  bool published_pid = false;
  controller::ControlOptions control;  ///< stop_request is set by the session if catch_signals
  std::string log_file = "run.tsv";    ///< 9-column log (--log)
  bool log_header = false;             ///< start the log with a '#' header line
  /// With log_header: the metadata lines before it (docs/file_formats.md#log-metadata).
  std::string log_metadata;
  /// Further outputs of the caller (e.g. --plot), checked with the log in validate().
  std::vector<NamedPath> extra_outputs;
  /// Prepare the rig (servo on, referencing) before the run; without it a rig that is not
  /// ready is refused.
  bool reference = false;
  /// SIGINT/SIGTERM stop the run safely from prepare_backend() on (StopOnSignals). Off:
  /// control.stop_request is used as given.
  bool catch_signals = true;
  /// SCHED_FIFO priority asked for on real-time rigs (hw/realtime_setup.h; 0: none).
  int realtime_priority = 80;
  /// Lines for the user ("note: …", "warning: …", "preparing …"), as they happen; the CLI
  /// writes them to stderr. Null: dropped.
  std::function<void(const std::string&)> message;
};

/// How a run ended, for the exit status (app/exit_status.h).
enum class Outcome {
  kCompleted,    ///< every pattern ran (exit 0)
  kFault,        ///< a fault stopped it, all axes halted (exit 3)
  kStopFailure,  ///< the stop did not reach every axis (exit 4)
  kSignal,       ///< SIGINT/SIGTERM stopped it, all axes halted (exit 128 + summary.stop_signal)
};

struct SessionResult {
  /// The control program's summary, with a log failure found only when the writer finished
  /// (its last rows) folded in: aborted, log_failed, stop_reason.
  controller::RunSummary summary;
  long log_rows = 0;  ///< rows the log holds
  std::string backend_name;
  bool real_time = false;
  std::string realtime_text;  ///< hw::RealtimeSetup::text() on real-time rigs
  double wall_s = 0.0;        ///< wall time of the run [s]
  Outcome outcome() const;
};

/// `ipamacs check`'s findings: nothing would run unless ok().
struct CheckResult {
  std::vector<controller::CheckIssue> issues;  ///< check_program()
  std::vector<std::string> rig_problems;       ///< readiness_problems()
  std::size_t patterns = 0;
  double total_s = 0.0;  ///< the patterns' duration
  std::string backend_name;
  bool ok() const { return issues.empty() && rig_problems.empty(); }
};

/// A stop signal arrived before the run started (during the checks or referencing).
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal);
  int signal() const { return signal_; }

 private:
  int signal_;
};

using BackendFactory = std::function<std::unique_ptr<hw::RigBackend>()>;

/// The calibration file as validate() reads it: empty or "none" is none. Throws the
/// reader's located std::runtime_error.
std::optional<controller::CalibrationFile> load_calibration(const std::string& path);
/// The control options as validate() resolves them: the gains file's gains and PID form over
/// options.control, --published-pid over both, then ControlOptions::validate(). For callers
/// that run the control program themselves (`ipamacs fit rig`). Throws as validate().
controller::ControlOptions resolve_control(const RunOptions& options);

class RunSession {
 public:
  RunSession(RunOptions options, BackendFactory make_backend);
  ~RunSession();
  RunSession(const RunSession&) = delete;
  RunSession& operator=(const RunSession&) = delete;

  void validate();
  void prepare_backend();
  void reference();
  /// `progress` and `monitor` as ControlProgram::run's (controller/run_monitor.h: a live view).
  /// Runs once; a second call throws std::logic_error.
  SessionResult run(const controller::ProgressFn& progress = {},
                    controller::RunMonitor* monitor = nullptr);
  /// Instead of the phases (a session either checks or runs).
  CheckResult check();

  const RunOptions& options() const { return options_; }
  /// After validate(): the patterns and the control options as resolved (gains file read).
  const controller::PatternFile& patterns() const;
  const controller::ControlOptions& control() const;
  /// After prepare_backend(): the backend (null before).
  hw::RigBackend* backend();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RunOptions options_;
};

}  // namespace ipamacs::session
