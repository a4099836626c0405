#pragma once
// Open-loop voltage run of one stage, as recorded for motor identification
// (SPEC §8.2): an armature-voltage signal U(t) drives the motor with the servo
// filter bypassed, and the encoder and motor speed are sampled at a fixed rate.
//
// Two ways to apply U(t):
//  - kServoRegister (what a motion card does): at every servo cycle the host value
//    is written to the 16-bit motor command register, so the armature sees U(t_k)
//    rounded to the register's resolution and held for one cycle;
//  - kContinuous: the ideal analogue drive, U(t) applied as a smooth signal.
//
//   OpenLoopOptions o;  o.duration_s = 2;  o.sample_rate_hz = 1000;
//   run_open_loop(params, [](double t) { return 6 * std::sin(6.283 * t); }, o,
//                 [](const OpenLoopSample& s) { /* log s */ });

#include <functional>

#include "model/stage.h"

namespace ipamacs::model {

enum class VoltageInput { kServoRegister, kContinuous };

struct OpenLoopOptions {
  double duration_s = 1.0;
  double sample_rate_hz = 1000.0;
  VoltageInput input = VoltageInput::kServoRegister;
  /// Throws std::invalid_argument (duration > 0, rate > 0 and at most 1 MHz).
  void validate() const;
};

struct OpenLoopSample {
  double time_s;
  double voltage_v;    ///< armature voltage applied (after register rounding)
  double position_mm;  ///< encoder position relative to the start
  double omega_rad_s;  ///< motor angular velocity
  double carriage_mm;  ///< carriage side (behind the lost motion)
};

struct OpenLoopSummary {
  long samples = 0;
  double final_position_mm = 0.0;
  double min_position_mm = 0.0;
  double max_position_mm = 0.0;
  double peak_omega_rad_s = 0.0;
  OdeStats solver;
  long exact_segments = 0;  ///< intervals advanced in closed form (LinearDriveSolution)
};

/// Runs from rest at position 0. `voltage` is called with absolute time [s]; the
/// sink receives one sample per 1/sample_rate_hz including t = 0.
OpenLoopSummary run_open_loop(const StageParams& params,
                              const std::function<double(double)>& voltage,
                              const OpenLoopOptions& options,
                              const std::function<void(const OpenLoopSample&)>& sink);

}  // namespace ipamacs::model
