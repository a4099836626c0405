#include "session/run_session.h"

#include <signal.h>

#include <chrono>
#include <cstdio>

#include "controller/gains_file.h"
#include "controller/log_writer.h"
#include "controller/threaded_log_writer.h"
#include "hw/realtime_setup.h"
#include "session/stop_on_signals.h"

namespace ipamacs::session {

Outcome SessionResult::outcome() const {
  if (!summary.stop_failures.empty()) return Outcome::kStopFailure;
  if (!summary.aborted) return Outcome::kCompleted;
  if (summary.stop_signal == SIGINT || summary.stop_signal == SIGTERM) return Outcome::kSignal;
  return Outcome::kFault;
}

Interrupted::Interrupted(int signal)
    : std::runtime_error(std::string(signal == SIGTERM ? "terminated" : "interrupted") +
                         " during the preparation; the run did not start"),
      signal_(signal) {}

struct RunSession::Impl {
  BackendFactory make_backend;
  enum class Phase { kNone, kValidated, kBackend, kReady, kRan } phase = Phase::kNone;
  std::optional<controller::PatternFile> patterns;
  std::optional<controller::CalibrationFile> calibration;
  controller::ControlOptions control;
  // Declaration order is destruction order reversed: the real-time setup goes last, since
  // its destructor unlocks the memory of the whole process, which the backend's servo
  // threads (analog axes) still rely on; the signal handlers stay until the backend is gone.
  std::unique_ptr<hw::RealtimeSetup> rt;
  std::unique_ptr<hw::RigBackend> backend;
  std::unique_ptr<StopOnSignals> signals;
  std::unique_ptr<controller::ControlProgram> program;
  std::unique_ptr<controller::LogWriter> direct;
  std::unique_ptr<controller::ThreadedLogWriter> threaded;

  // The constructor checks everything against the rig (std::invalid_argument listing it).
  void make_program() {
    try {
      program = std::make_unique<controller::ControlProgram>(*patterns, calibration, control,
                                                             backend->handles());
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string(e.what()) + "\nnothing was moved");
    }
  }

  const std::atomic<int>* stop() const { return signals ? signals->flag() : control.stop_request; }
};

namespace {

void say(const RunOptions& o, const std::string& line) {
  if (o.message) o.message(line);
}

// The files the run reads, for the output checks.
std::vector<NamedPath> inputs_of(const RunOptions& o) {
  std::vector<NamedPath> in = {{"PATTERNS", "pattern file", o.patterns_file},
                               {"--rig", "rig file", o.rig_file},
                               {"--gains", "gains file", o.gains_file}};
  if (o.calibration_file != "none") {
    in.push_back({"--calib", "calibration file", o.calibration_file});
  }
  return in;
}

}  // namespace

std::optional<controller::CalibrationFile> load_calibration(const std::string& path) {
  if (path.empty() || path == "none") return std::nullopt;
  return controller::load_calibration_file(path);
}

controller::ControlOptions resolve_control(const RunOptions& o) {
  controller::ControlOptions c = o.control;
  if (!o.gains_file.empty()) {
    const controller::GainsFile g = controller::load_gains_file(o.gains_file);
    c.gains = g.gains;
    c.pid_form = g.form;
  }
  if (o.published_pid) c.pid_form = controller::PidForm::kPublished;
  c.validate();
  return c;
}

RunSession::RunSession(RunOptions options, BackendFactory make_backend)
    : impl_(std::make_unique<Impl>()), options_(std::move(options)) {
  impl_->make_backend = std::move(make_backend);
}

RunSession::~RunSession() = default;

const controller::PatternFile& RunSession::patterns() const {
  if (!impl_->patterns) throw std::logic_error("RunSession::patterns() before validate()");
  return *impl_->patterns;
}

const controller::ControlOptions& RunSession::control() const { return impl_->control; }

hw::RigBackend* RunSession::backend() { return impl_->backend.get(); }

void RunSession::validate() {
  Impl& m = *impl_;
  if (m.phase != Impl::Phase::kNone) return;
  // Everything is read and validated before anything moves or is written: the files, the
  // options, the output paths (never an input), and only then is the backend made.
  m.patterns = controller::load_pattern_file(options_.patterns_file);
  m.calibration = load_calibration(options_.calibration_file);
  m.control = resolve_control(options_);
  std::vector<NamedPath> outputs = {{"--log", "log file", options_.log_file}};
  outputs.insert(outputs.end(), options_.extra_outputs.begin(), options_.extra_outputs.end());
  check_outputs(outputs, inputs_of(options_));
  m.phase = Impl::Phase::kValidated;
}

void RunSession::prepare_backend() {
  validate();
  Impl& m = *impl_;
  if (m.phase != Impl::Phase::kValidated) return;
  m.backend = m.make_backend();
  if (!m.backend) throw std::logic_error("RunSession: the backend factory returned no backend");
  if (options_.catch_signals) {  // from here on, Ctrl-C stops the axes instead of killing us
    m.signals = std::make_unique<StopOnSignals>();
  }
  m.control.stop_request = m.stop();
  // The program checks everything against the rig when it is made. Without referencing the
  // rig stands where the run starts, so it is made now, before anything reaches a device;
  // with referencing the patterns are checked now as far as positions are known, and the
  // program is made (and checks again, from the referenced positions) after the preparation.
  if (options_.reference) {
    const auto issues = controller::check_program(*m.patterns, m.calibration, m.control,
                                                  m.backend->handles(), false);
    if (!issues.empty()) {
      std::string text;
      for (const auto& i : issues) text += (text.empty() ? "" : "\n") + i.text();
      throw std::runtime_error(text + "\nnothing was moved");
    }
  } else {
    m.make_program();
  }
  for (const std::string& n : m.backend->notices()) say(options_, "note: " + n);
  m.phase = Impl::Phase::kBackend;
}

void RunSession::reference() {
  prepare_backend();
  Impl& m = *impl_;
  if (m.phase != Impl::Phase::kBackend) return;
  // Hardware backends: servo and reference state before the first move. With referencing
  // the axes are switched on and referenced (the only way referencing ever happens); without
  // it a rig that is not ready is refused with what is wrong.
  if (options_.reference) {
    say(options_, std::string("preparing ") + m.backend->name() + ": servo on, referencing...");
    m.backend->activate(true, m.stop());
  }
  const std::vector<std::string> problems = m.backend->readiness_problems();
  if (problems.empty()) {
    m.backend->activate(false, m.stop());  // ready: switches nothing on (after referencing: no-op)
  } else {
    std::string text = options_.reference
                           ? "the rig is not ready after referencing; the run did not start:"
                           : "the rig is not ready, nothing was moved:";
    for (const std::string& p : problems) text += "\n  " + p;
    if (!options_.reference) {
      text += "\n(run with --reference to switch the servos on and reference the axes first)";
    }
    throw std::runtime_error(text);
  }
  if (const std::atomic<int>* stop = m.stop()) {  // during the checks or referencing: no run
    if (const int sig = stop->load()) throw Interrupted(sig);
  }
  if (!m.program) m.make_program();
  m.phase = Impl::Phase::kReady;
}

SessionResult RunSession::run(const controller::ProgressFn& progress,
                              controller::RunMonitor* monitor) {
  if (impl_->phase == Impl::Phase::kRan) throw std::logic_error("RunSession::run() twice");
  reference();
  Impl& m = *impl_;
  m.phase = Impl::Phase::kRan;
  // Simulated time: rows are written as they come (the loop waits for nothing). Wall time: a
  // writer thread takes them from a preallocated ring, so the period never waits for the
  // disk, and the loop asks for real-time scheduling.
  controller::LogSink* log = nullptr;
  SessionResult r;
  r.backend_name = m.backend->name();
  r.real_time = m.backend->real_time();
  if (r.real_time) {
    m.threaded = std::make_unique<controller::ThreadedLogWriter>(
        options_.log_file, options_.log_header, std::size_t{1} << 16, options_.log_metadata);
    log = m.threaded.get();
    m.rt = std::make_unique<hw::RealtimeSetup>(options_.realtime_priority);
    for (const std::string& w : m.rt->warnings()) say(options_, "warning: " + w);
  } else {
    // 64 rows per write(2): on simulated time a system call per row would cost more than
    // simulating the period (controller/log_writer.h).
    m.direct = std::make_unique<controller::LogWriter>(options_.log_file, options_.log_header, 64,
                                                       options_.log_metadata);
    log = m.direct.get();
  }
  const auto start = std::chrono::steady_clock::now();
  r.summary = m.program->run(*log, progress, monitor);
  m.backend->deactivate();  // the lifecycle's last step (hw/interfaces.h): halted, outputs off
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (m.threaded) m.threaded->finish();
  if (m.direct) m.direct->flush();
  r.log_rows = m.threaded ? m.threaded->rows() : m.direct->rows();
  if (const char* lost = log->failure(); lost && !r.summary.aborted) {
    // The writer thread failed on the last rows, after the loop had ended.
    r.summary.aborted = true;
    r.summary.log_failed = true;
    r.summary.stop_reason = lost;
  }
  if (m.rt) r.realtime_text = m.rt->text();
  return r;
}

CheckResult RunSession::check() {
  Impl& m = *impl_;
  if (m.phase != Impl::Phase::kNone) throw std::logic_error("RunSession::check() after a phase");
  // check validates exactly what run would (the same control options, gains, calibration and
  // rig), and no outputs: it writes none.
  m.patterns = controller::load_pattern_file(options_.patterns_file);
  m.calibration = load_calibration(options_.calibration_file);
  m.control = resolve_control(options_);
  m.backend = m.make_backend();
  if (!m.backend) throw std::logic_error("RunSession: the backend factory returned no backend");
  for (const std::string& n : m.backend->notices()) say(options_, "note: " + n);
  CheckResult c;
  c.issues = controller::check_program(*m.patterns, m.calibration, m.control, m.backend->handles());
  c.rig_problems = m.backend->readiness_problems();
  c.total_s = m.patterns->duration_s();
  c.patterns = m.patterns->patterns.size();
  c.backend_name = m.backend->name();
  return c;
}

}  // namespace ipamacs::session
