#pragma once
// What a live view sees of a run while it runs: once per period the control program hands a
// RunMonitor one PeriodView (the period's log row with what the log does not hold: the ideal
// trajectory, the force reference, the pattern and mode per axis, the event counters).
//
// The monitor is called on the control loop's thread, between the period's log row and the
// wait for the next period: period() must not block, allocate or throw (the loop's timing is
// the monitor's to keep; live/live_feed.h copies the view into a lock-free ring and returns).
// ended() is called once, after every axis was stopped, with the run's summary.
//
//   struct Printer : RunMonitor {
//     void period(const PeriodView& v) noexcept override { last = v.time_s; }
//     double last = 0;
//   } p;
//   program.run(log, {}, &p);

#include <array>

#include "controller/pattern_file.h"

namespace ipamacs::controller {

struct RunSummary;

/// Which limit a command was clipped at (the codes the live view sends: 0, 1, 2).
enum class LimitKind { kNone = 0, kVelocity = 1, kTravel = 2 };
/// "velocity limit", "travel limit" ("" for kNone): RunSummary::first_limit_what's words.
inline const char* limit_kind_text(LimitKind k) {
  return k == LimitKind::kVelocity ? "velocity limit"
         : k == LimitKind::kTravel ? "travel limit"
                                   : "";
}

struct PeriodView {
  double time_s = 0.0;  ///< n·T, the log row's column 1
  int pattern = 0;      ///< index in the pattern file (0-based)
  int pattern_count = 0;
  double pattern_time_s = 0.0;    ///< time into the pattern [s]
  double pattern_length_s = 0.0;  ///< the pattern's executed length (whole periods) [s]
  std::array<ModeKind, 3> modes{};
  std::array<double, 3> position_mm{};  ///< as logged (relative to the zero position)
  /// The ideal trajectory at the reading (formula, abs() ramp) as logged; NaN in force mode.
  std::array<double, 3> ideal_mm{};
  std::array<double, 2> force_mn{};  ///< lateral X, normal Z (NaN: no calibration)
  /// The force reference g(t) of the channel's axis (X lateral, Z normal); NaN unless that
  /// axis is in force mode.
  std::array<double, 2> force_ref_mn{};
  std::array<double, 2> volts{};
  int camera = 0;  ///< the row's camera flag (column 2 of the log)
  // Counters since the run began (RunSummary's names).
  long limit_events = 0;
  long uncorrectable = 0;
  long camera_frames = 0;  ///< trigger edges
  long overruns = 0;
  long missed_streak = 0;
  int last_limit_axis = -1;                      ///< axis of the latest clip (−1: none yet)
  LimitKind last_limit_kind = LimitKind::kNone;  ///< what it was clipped at
};

class RunMonitor {
 public:
  virtual ~RunMonitor() = default;
  virtual void period(const PeriodView& view) noexcept = 0;
  virtual void ended(const RunSummary& /*summary*/) noexcept {}
};

}  // namespace ipamacs::controller
