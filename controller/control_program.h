#pragma once
// The control program (docs/control_laws.md#control-program): runs movement patterns one after
// another on any rig behind the hardware boundary (hw/interfaces.h), at operation frequency f.
//
// Each period n (t = n·T): read the encoder positions, read the force voltages
// sampled since the last period, smooth them (mean / median / low-pass of the last N
// samples), convert to forces with the calibration at the current lever arm
// (F = (U − U_tare)/(slope·y + offset)), compute each axis' command from its mode —
//   abs(P)   once per pattern: trapezoidal move to P at v = (P − p)/t_exc, type-I
//            corrected (docs/control_laws.md#velocity-correction);
//   f(t)     every period, by default: follow the absolute trajectory
//            x*(t) = x₀ + f(t) − f(0), x₀ the ideal end of the previous pattern (for the
//            first, where the axis stood when the run began): the command that brings the
//            profile from where it is to x*(t+T), type-II corrected with a braking-curve
//            approach where one period cannot (controller/position_tracking.h), so what a
//            period could not do is made up later; planned from the instant the command
//            acts, command_latency_s (the host's estimate) after it is issued; without velocity
//            correction the same planning with v_ref = e/T in place of the type-II root; with
//            published_formula: v = (f(t+T) − f(t))/T, type-II corrected, v_ref uncorrected where
//            the correction has no root (the published program);
//   F(g(t))  every period: v from the force PID (docs/control_laws.md#force-pid), limited,
//            type-II corrected —
// clip every velocity to the axis limit and so that the soft travel limits are never
// crossed (counted as limit events), issue the commands, and stream one 9-column log
// row (docs/file_formats.md#log). Safety: a force above the force limit, a NaN or saturated
// reading, a following error beyond its limit, too many missed deadlines in a row, an external stop
// request (SIGINT/SIGTERM in `ipamacs run`) or any device error (an exception from a device
// call) stops all axes (each one, even if another fails), stops the camera trigger and
// ends the run; the log is complete up to that period and RunSummary says why. So does a
// tracking error (logged position − ideal trajectory) above max_tracking_error_mm.
// Tracking error is measured in every run against the ideal trajectory (formula: x*(t)
// above; abs(): the straight ramp from its start to its target over the pattern; force
// feedback: none), at each row's time (at the time of the reading for a period that ran a
// whole period late).
//
// All validation happens in check_program() / the constructor; run() allocates
// nothing per period and does not throw: device errors end the run as above.
//
//   ControlProgram program(patterns, calibration, options, backend->handles());
//   RunSummary summary = program.run(log_writer);

#include <array>
#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/expression.h"
#include "controller/force_pid.h"
#include "controller/pattern_file.h"
#include "controller/run_monitor.h"
#include "controller/smoothing.h"
#include "hw/interfaces.h"

namespace ipamacs::controller {

/// The control program's options. Their defaults are the one set of control defaults: the
/// values `ipamacs run` and `check` use when an option is not given (the CLI takes them from
/// here, session/run_session.h), and what every embedder, experiment and tuning run gets.
struct ControlOptions {
  /// Operation frequency [Hz] (the published program: 50 Hz; `--freq`).
  double frequency_hz = 50.0;
  /// Force smoothing per period: mean of the last `samples` (the published program; `--filter`).
  SmoothingKind smoothing = SmoothingKind::kMean;
  /// Use the last N samples of each period (0: all). 10 of the 20 a 1 kHz DAQ gives at 50 Hz
  /// (`--samples`).
  std::size_t samples = 10;
  /// The window is the newest `samples` samples across period boundaries (a moving window:
  /// the same 10 ms at 50 Hz and at 1 kHz) instead of the period's own (one at 1 kHz);
  /// identical wherever a period brings `samples` or more (`--across-periods`).
  bool smoothing_across_periods = false;
  /// Low-pass cut-off [Hz] for SmoothingKind::kLowPass (`--cutoff`).
  double cutoff_hz = 10.0;
  /// Type-I/II velocity correction on (`--no-velocity-correction` turns it off).
  bool velocity_correction = true;
  /// Position formulas by the published law v = (f(t+T) − f(t))/T (a distance one period
  /// does not travel is never made up) instead of tracking the absolute trajectory
  /// (default: tracking; `--published-formula`).
  bool published_formula = false;
  /// The host's estimate of how late a command acts on the card [s] (a rig's command path,
  /// `[command_path] latency_s` as `fit rig` finds it; `--command-latency`). The
  /// position-tracking law plans from where the profile will be when its command acts — the
  /// profile state now carried on for this long while the commands still in flight act in turn
  /// (controller/in_flight_commands.h) — and for the period after that; a law that plans from "now"
  /// against a late command overcorrects by the distance it travels meanwhile, and rings
  /// (docs/control_laws.md#modes). The type-II velocity correction of force feedback starts from
  /// the velocity the stage will have then, too: from the velocity now, each of the commands in
  /// flight (16 at 1 kHz on the twin) makes up the same ramp deficit again, and the force loop
  /// overshoots by hundreds of per cent; the braking curve (force_pid.h) takes its lead from the
  /// same replay. 0: commands act when issued.
  double command_latency_s = 0.0;
  /// The host's estimate of how late the force signal is before the DAQ samples it [s]: the
  /// bridge amplifier's low-pass, whose delay at low frequencies is 1/(2π·f_c) for one pole
  /// at f_c (model/low_pass_filter.h's group_delay_s for any order). Part of the reading lag
  /// (reading_lag_s) that the braking curve's lead makes up (force_pid.h). 0: none.
  double sensor_lag_s = 0.0;
  /// Stop all axes and end the run when an axis' tracking error exceeds this [mm] (0: never,
  /// the default: tracking error is measured, not enforced; `--max-tracking-error`).
  double max_tracking_error_mm = 0.0;
  /// Force law: rate-independent by default (`--published-pid`: the literal published one).
  PidForm pid_form = PidForm::kRateIndependent;
  /// Per axis (X, Y, Z); default: the published gains (ForcePidGains; `--gains FILE`).
  std::array<ForcePidGains, 3> gains{};
  /// |v| of force feedback [mm/s] (the published limit).
  double force_velocity_limit_mm_s = 10.0;
  /// |F| above this stops the run [mN] (`--force-limit`).
  double force_limit_mn = 40.0;
  /// Start the camera after the first motion command instead of at the pattern's start
  /// (default: at the start, as published; `--trigger-with-motion`).
  bool trigger_with_motion = false;
  /// The force zero is taken over this time at the start [s].
  double tare_s = 0.2;
  /// Stop all axes and end the run after this many deadlines missed in a row (real-time
  /// clocks; 0: never). 10 periods (0.2 s at 50 Hz): a host that stalls that long no longer
  /// controls the stage; simulated clocks never miss one (`--max-missed-deadlines`).
  long max_missed_deadlines = 10;
  /// Stop all axes and end the run when an axis' following error (MotionAxis::
  /// following_error_mm) exceeds this [mm] (0: never; `--following-error-limit`).
  double following_error_limit_mm = 0.5;
  /// Set (non-zero: the signal number, or any value) from outside — a signal handler, another
  /// thread — to stop all axes and end the run at the next period. Not owned; may be null.
  const std::atomic<int>* stop_request = nullptr;
  /// Zero position [mm, in the axes' own frame, where 0 is the middle of travel]: at
  /// start the axes move there and it becomes the origin of abs() targets and of the
  /// logged positions (travel limits follow). Unset: the middle of travel.
  std::optional<std::array<double, 3>> zero_mm;
  /// Throws std::invalid_argument naming the option.
  void validate() const;
};

/// One problem found by check_program(), located in its file.
struct CheckIssue {
  std::string where;  ///< "file:line:column"
  std::string message;
  std::string text() const { return where + ": " + message; }
};

/// Everything run() would refuse, without moving anything: options; modes against the
/// rig's force channels; calibration where forces are needed, and its physical sense
/// (calibration_sense_problems over the Y travel); patterns too short to run a
/// single period (dt < T/2: an error, never silently skipped); position formulas finite
/// and force references finite and inside ±force_limit_mn over the whole pattern (at every
/// period the run evaluates and on a ≤ 1 ms grid between); travel range (intended positions
/// simulated pattern by pattern); velocity limit; camera buffer
/// (docs/control_laws.md#camera-trigger). `start_positions_known` false (a hardware rig that is
/// referenced only later): the travel range of relative formulas is checked only once a zero
/// position or an abs() move fixes where an axis stands; everything else is checked as usual.
std::vector<CheckIssue> check_program(const PatternFile& patterns,
                                      const std::optional<CalibrationFile>& calibration,
                                      const ControlOptions& options, const hw::RigHandles& rig,
                                      bool start_positions_known = true);

/// Camera buffer of docs/control_laws.md#camera-trigger for a rate [Hz] (samples).
std::size_t camera_buffer_samples(double rate_hz);

/// How old, at worst, the smoothed force of a period is at its reading [s] with `options`'
/// smoothing on a DAQ sampling at `sample_rate_hz`: the window's lag (smoothing_delay_s; the
/// window is `samples` of the period's samples, or of the newest across periods, all of the
/// period's with samples = 0) plus one sample period (the newest sample's age), plus the
/// force path's own lag before the DAQ (ControlOptions::sensor_lag_s). The braking
/// curve's lead uses it (force_pid.h); so does the approach bound at a loop's rate.
double reading_lag_s(const ControlOptions& options, double sample_rate_hz);

struct LogRow {
  double time_s = 0.0;  ///< n·T, the log's column 1 (docs/file_formats.md#log: a multiple of the
                        ///< period)
  /// When the positions were read [s since the first period's start]: the clock's time at the
  /// encoder reads. A motion card latches its encoders at its servo cycle, so the reading
  /// belongs to a servo-cycle instant, not to n·T: on the simulated rig wait_until(n·T) ends
  /// at the first servo cycle at or after it and this is exactly that latch (0 … one 409.6 µs
  /// cycle after time_s); on hardware the host's read time, at most a cycle after the card's
  /// latch. Not written to the log file (its column 1 stays n·T); compare a position with an
  /// ideal trajectory at this time.
  double read_time_s = 0.0;
  int camera = 0;
  std::array<double, 3> position_mm{};
  std::array<double, 2> force_mn{};  ///< lateral X, normal Z
  std::array<double, 2> volts{};
};

/// Where the run's rows go. A sink that loses a row (disk full, write error, a ring that
/// overflowed) says so through failure(): the run then stops like at any other fault, since
/// data would be lost (all axes halted, RunSummary::log_failed set).
class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void write(const LogRow& row) noexcept = 0;
  /// Null while every row so far is stored; afterwards a fixed text saying what failed. Cheap
  /// (called once per period) and safe to call from the control loop's thread.
  virtual const char* failure() const noexcept { return nullptr; }
};

/// Tracking error of one axis in one pattern: logged position − ideal trajectory.
struct TrackingError {
  int pattern = 0;  ///< index in the pattern file (0-based)
  int axis = 0;     ///< 0 X, 1 Y, 2 Z
  long rows = 0;
  double rms_mm = 0.0;
  double max_mm = 0.0;      ///< largest |deviation|
  double max_at_s = 0.0;    ///< run time of it
  double sum_sq_mm2 = 0.0;  ///< Σ deviation² (rms_mm = √(sum_sq/rows))
};

struct RunSummary {
  /// Which law ran position formulas: "absolute trajectory" or "published increments".
  std::string formula_law;
  /// Per pattern and axis with an ideal trajectory (formulas, abs()), in pattern order.
  std::vector<TrackingError> tracking;
  int worst_tracking = -1;  ///< index into `tracking` of the largest max_mm (−1: none)
  /// Largest growth of an axis' |tracking error| within 0.5 s after a period that ran a whole
  /// period late or overran [mm], its axis, and that growth in encoder counts (NaN where the
  /// axis does not know its resolution).
  double late_cost_mm = 0.0;
  int late_cost_axis = -1;
  double late_cost_counts = 0.0;
  /// Non-empty when late periods cost more than 2 encoder counts of tracking (or 1 µm where
  /// the resolution is unknown): what to tell the user.
  std::string tracking_warning;
  double duration_s = 0.0;
  long periods = 0;
  long limit_events = 0;         ///< commands clipped at a travel or velocity limit
  double first_limit_s = -1.0;   ///< run time of the first clip (−1: none)
  int first_limit_axis = -1;     ///< its axis (0 X, 1 Y, 2 Z)
  std::string first_limit_what;  ///< "velocity limit" or "travel limit"
  long uncorrectable = 0;        ///< periods whose velocity correction had no exact root
  long trigger_edges = 0;
  long overruns = 0;         ///< real-time clocks only
  hw::LatencyStats latency;  ///< wake-up lateness per period (real-time clocks only)
  std::array<double, 2> force_min_mn{0, 0}, force_max_mn{0, 0};
  bool aborted = false;
  std::string stop_reason;  ///< empty when all patterns ran
  bool log_failed = false;  ///< the run stopped because the log lost a row (LogSink::failure)
  /// The stop could not be delivered to some axis (device error): they may still move.
  std::string stop_failures;
  int stop_signal = 0;  ///< the stop_request value that ended the run (0: none)
  int patterns_run = 0;
};

/// Called once per period with (pattern index, pattern count, run time [s]).
using ProgressFn = std::function<void(int, int, double)>;

class ControlProgram {
 public:
  /// Throws std::invalid_argument listing every problem check_program() finds.
  ControlProgram(PatternFile patterns, std::optional<CalibrationFile> calibration,
                 ControlOptions options, hw::RigHandles rig);
  ~ControlProgram();

  /// `monitor` (may be null) sees every period (controller/run_monitor.h) and the end.
  RunSummary run(LogSink& log, const ProgressFn& progress = {}, RunMonitor* monitor = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ipamacs::controller
