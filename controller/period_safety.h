#pragma once
// The safety step of a control-program period (controller/control_program.h): from what the
// period read, whether the run must stop and why. ControlProgram runs it every period after
// the read step and before any command; on a stop it stops every axis and ends the run.
//
// The checks, in this order (each one only while no earlier one has stopped, except where
// said):
//   1. a force sample of the period at the ADC's full scale: "force sensor saturated (ADC at
//      full scale)";
//   2. an external stop request (replaces 1): "interrupted (SIGINT)", "terminated (SIGTERM)",
//      any other value "stop requested";
//   3. following_error_limit_mm > 0: the first axis with |MotionAxis::following_error_mm()|
//      above it, "X axis: following error above its limit" (Y, Z alike) — read only then;
//   4. the log sink's failure (its message; log_failed set);
//   5. max_tracking_error_mm > 0: the first axis whose tracking error exceeds it (NaN: the
//      axis has no reference), "X axis: tracking error above the limit
//      (--max-tracking-error)"; the axis and its error are reported;
//   6. max_missed_deadlines > 0 and as many deadlines missed in a row (replaces 1–5): "too
//      many consecutive missed deadlines (the machine cannot keep the period)";
//   7. per channel, lateral X then normal Z: a required force that is not finite, "force
//      reading is not a number"; a finite |F| above force_limit_mn, "lateral force above the
//      force limit" / "normal force above the force limit".
//
// Per period: allocates nothing; the reasons are static strings (or the log sink's). Throws
// only what following_error_mm() throws (a device error, which ends the run as such).
//
//   PeriodSafetyInput in;  in.force_mn = {0.5, 41.0};  in.force_required = {true, true};
//   if (const SafetyVerdict v = check_period_safety(options, in, rig.axes); v.stop) …

#include <array>
#include <limits>

#include "controller/control_program.h"
#include "hw/interfaces.h"

namespace ipamacs::controller {

/// What the safety step judges, as read in one period.
struct PeriodSafetyInput {
  bool saturated = false;             ///< a sample of the period at the ADC's full scale
  int stop_signal = 0;                ///< the external stop request's value (0: none)
  const char* log_failure = nullptr;  ///< LogSink::failure() (nullptr: none)
  /// Logged position − ideal trajectory per axis [mm] (NaN: no reference this pattern).
  std::array<double, 3> tracking_error_mm{std::numeric_limits<double>::quiet_NaN(),
                                          std::numeric_limits<double>::quiet_NaN(),
                                          std::numeric_limits<double>::quiet_NaN()};
  long missed_streak = 0;  ///< Clock::missed_streak(): deadlines missed in a row
  /// Lateral X and normal Z force [mN] (NaN: not read or not a number).
  std::array<double, 2> force_mn{std::numeric_limits<double>::quiet_NaN(),
                                 std::numeric_limits<double>::quiet_NaN()};
  /// Channel read and calibrated: its force must be a number.
  std::array<bool, 2> force_required{false, false};
};

/// The decision (see the header comment).
struct SafetyVerdict {
  const char* stop = nullptr;      ///< why the run must stop; nullptr: carry on
  bool log_failed = false;         ///< the stop is the log sink's failure
  int tracking_axis = -1;          ///< axis whose tracking error exceeded the limit (−1: none)
  double tracking_error_mm = 0.0;  ///< its tracking error
};

/// The safety step: `options` gives the limits, `axes` the following errors (read only when
/// following_error_limit_mm > 0 and nothing has stopped yet).
SafetyVerdict check_period_safety(const ControlOptions& options, const PeriodSafetyInput& in,
                                  const std::array<hw::MotionAxis*, 3>& axes);

}  // namespace ipamacs::controller
