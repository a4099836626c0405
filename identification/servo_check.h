#pragma once
// Servo-filter replica check (docs/model.md#servo-filter): feed a logged position-error sequence
// (with the commanded velocity and acceleration, as a motion card's trace provides) through
// the replica and compare its motor command with the logged one (R², docs/model.md#servo-filter:
// > 0.97); and estimate the gains from the trace by linear least squares,
//
//   M ≈ Kp·E + Kd·ΔE + (Ki/256)·ΣE + (Kvff/4)·V + (Kaff/8)·A + Bias     (Kout = 65536)
//
// on the samples where the output is not at its limit (V, A in counts/cycle and
// counts/cycle², ΣE unclamped: a trace that hit the integration limit biases Ki).
//
//   ServoTrace trace = servo_trace_from_log(log);
//   ServoReplay r = replay_servo(trace, gains);   // r.r2

#include <cstdint>
#include <vector>

#include "identification/log_table.h"
#include "pmd/servo_filter.h"

namespace ipamacs::identification {

struct ServoTrace {
  std::vector<std::int64_t> error_counts;
  std::vector<std::int64_t> velocity_raw;  ///< 16.16 counts/cycle
  std::vector<std::int64_t> accel_raw;     ///< 16.16 counts/cycle²
  std::vector<double> command;             ///< logged motor command
};

/// Columns error_counts, velocity_raw, accel_raw, motor_command (as written by
/// `ipamacs simulate move --trace`); throws LogError if one is missing.
ServoTrace servo_trace_from_log(const LogTable& log);

struct ServoReplay {
  double r2 = 0.0;
  long samples = 0;
  long identical = 0;  ///< samples where replica and log agree exactly
};
ServoReplay replay_servo(const ServoTrace& trace, const pmd::ServoGains& gains);

struct ServoGainEstimate {
  double kp = 0, ki = 0, kd = 0, kvff = 0, kaff = 0, bias = 0;
  long samples_used = 0;
  double r2 = 0.0;  ///< of the linear fit on the samples used
};
/// Throws std::invalid_argument if fewer than 20 unsaturated samples remain.
ServoGainEstimate estimate_servo_gains(const ServoTrace& trace, std::int32_t output_limit = 32767);

}  // namespace ipamacs::identification
