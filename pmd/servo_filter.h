// Replica of the PMD chip's PID servo filter in its integer arithmetic
// (docs/model.md#servo-filter).
#ifndef IPAMACS_PMD_SERVO_FILTER_H_
#define IPAMACS_PMD_SERVO_FILTER_H_

#include <algorithm>
#include <cstdint>

#include "pmd/units.h"

namespace ipamacs::pmd {

/// Largest motor command magnitude; ±kMaxMotorCommand is ±100 % PWM duty.
constexpr std::int32_t kMaxMotorCommand = 32767;

/// PWM duty in [−1, 1] of a signed motor command: duty = command / 32767. The amplifier puts
/// duty × supply (24 V on the reference rig) across the armature.
inline double command_to_duty(std::int16_t command) {
  return std::max(-1.0, static_cast<double>(command) / kMaxMotorCommand);
}

/// Servo-filter registers, in the chip's integer units.
struct ServoGains {
  std::int32_t kp = 0;        ///< proportional gain, ≥ 0
  std::int32_t ki = 0;        ///< integral gain (applied /256), ≥ 0
  std::int32_t kd = 0;        ///< derivative gain, ≥ 0
  std::int32_t kvff = 0;      ///< velocity feed-forward (applied /4 per count/cycle), ≥ 0
  std::int32_t kaff = 0;      ///< acceleration feed-forward (applied /8 per count/cycle²), ≥ 0
  std::int32_t kout = 65536;  ///< output scale (applied /65536), in [0, 65536]
  std::int32_t bias = 0;      ///< constant output offset, in [−32767, 32767]
  /// Bound on |Σ E| [counts·cycles], ≥ 0; 0 holds the sum at 0 (integrator off).
  std::int64_t integration_limit = 0;
  std::int32_t output_limit = kMaxMotorCommand;  ///< bound on |output|, in [0, 32767]

  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// PID servo filter, one update() per servo cycle:
///
///   E_n  = commanded − actual position [counts]
///   Σ_n  = clamp(Σ_{n−1} + E_n, ±integration_limit)
///   M    = kp·E_n + kd·(E_n − E_{n−1}) + (ki·Σ_n)/256 + (kvff·V)/(4·65536) + (kaff·A)/(8·65536)
///   M    = (M·kout)/65536 + bias
///   out  = clamp(M, ±output_limit)
///
/// V and A are the trajectory generator's raw Fixed16 velocity (counts/cycle) and acceleration
/// (counts/cycle²), so the feed-forward keeps their fractional part. Every division truncates
/// towards zero, as the chip's integer arithmetic does; the terms are summed in 128 bits, so
/// no input overflows. E_{−1} = 0 after construction or reset(). The output is the signed motor
/// command (see command_to_duty()).
///
/// Example:
///   ServoGains g;  g.kp = 20;  g.ki = 4;  g.integration_limit = 1000;  ServoFilter pid(g);
///   std::int16_t u = pid.update(tg.position_counts() - encoder, tg.velocity(), tg.acceleration());
class ServoFilter {
 public:
  /// Throws std::invalid_argument if gains.validate() does.
  explicit ServoFilter(const ServoGains& gains);

  /// One cycle of the filter; returns the motor command. Never throws.
  std::int16_t update(std::int64_t error_counts, Fixed16 commanded_velocity,
                      Fixed16 commanded_accel);

  /// Clears the integrator sum, the previous error and the last output.
  void reset();

  /// Σ E after the last update [counts·cycles].
  std::int64_t integral() const { return integral_; }
  /// M after kout scaling and bias, before the output limit (saturated to 64 bits).
  std::int64_t last_output_raw() const { return last_output_raw_; }
  const ServoGains& gains() const { return gains_; }
  /// Validates (throws, keeping the old gains) and replaces the gains; the state is kept, with
  /// the integrator sum clamped to the new integration limit.
  void set_gains(const ServoGains& gains);

 private:
  ServoGains gains_;
  std::int64_t integral_ = 0;
  std::int64_t previous_error_ = 0;
  std::int64_t last_output_raw_ = 0;
};

}  // namespace ipamacs::pmd

#endif  // IPAMACS_PMD_SERVO_FILTER_H_
