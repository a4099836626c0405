#pragma once
// Open-loop voltage run of one stage, as recorded for motor identification
// (docs/protocols.md#motor-fit): an armature-voltage signal U(t) drives the motor with the servo
// filter bypassed, and the encoder and motor speed are sampled at a fixed rate.
//
// Two ways to apply U(t):
//  - kServoRegister (what a motion card does): at every servo cycle the host value
//    is written to the 16-bit motor command register, so the armature sees U(t_k)
//    rounded to the register's resolution and held for one cycle;
//  - kContinuous: the ideal analogue drive, U(t) applied as a smooth signal.
//
// What a rig adds to such a log, optional and seeded (for identification data sets):
// amplifier noise (white, Gaussian, one value per servo cycle, added to the armature
// voltage; the log keeps the commanded voltage, as a host program would), and
// encoder read-out glitches (single samples off by ±glitch_counts: the outliers a
// robust fit must ignore).
//
//   OpenLoopOptions o;  o.duration_s = 2;  o.sample_rate_hz = 1000;
//   run_open_loop(params, [](double t) { return 6 * std::sin(6.283 * t); }, o,
//                 [](const OpenLoopSample& s) { /* log s */ });

#include <cstdint>
#include <functional>

#include "model/stage.h"

namespace ipamacs::model {

enum class VoltageInput { kServoRegister, kContinuous };

struct OpenLoopOptions {
  double duration_s = 1.0;
  double sample_rate_hz = 1000.0;
  VoltageInput input = VoltageInput::kServoRegister;
  /// Register input: round U(t_k) to the 16-bit register. False applies U(t_k) as
  /// given — for a reconstruction of a logged register sequence (identification/
  /// motor_fit), whose values between the logged ones are estimates.
  bool quantise_register = true;
  double voltage_noise_v = 0.0;  ///< σ of the amplifier noise [V] (register input only)
  int encoder_glitches = 0;      ///< samples whose reading is off by ±glitch_counts
  double glitch_counts = 50.0;
  std::uint64_t seed = 1;
  /// Throws std::invalid_argument (duration > 0, rate > 0 and at most 1 MHz, noise ≥ 0
  /// and only with register input, glitches ≥ 0).
  void validate() const;
};

struct OpenLoopSample {
  double time_s;
  double voltage_v;    ///< commanded armature voltage (after register rounding, no noise)
  double position_mm;  ///< encoder position relative to the start (glitches included)
  /// The encoder's angle before quantisation [mm]: position_mm = ⌊exact·c⌋/c with
  /// c counts/mm (no glitches); the smooth quantity a model fit compares with.
  double encoder_exact_mm;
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
