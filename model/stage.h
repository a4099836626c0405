#pragma once
// One positioning stage as the motion card sees it (docs/model.md#rig, docs/model.md#motion-card):
// the PMD trajectory generator and PID servo filter replicas, the PWM amplifier
// (motor command → duty → armature voltage), the leadscrew drive ODE and the
// quadrature encoder, stepped once per servo cycle.
//
// Order inside a cycle, as on the chip: the trajectory generator advances, the
// encoder is latched, the servo filter turns the position error into the motor
// command, and the drive runs for one cycle with the resulting voltage held. In
// open-loop mode the motor command register is written by the host instead.
//
//   Stage stage(default_stage_params(/*vertical=*/false));
//   stage.move_to(1.0, 2.0, 100.0, 100.0);           // mm, mm/s, mm/s², mm/s²
//   while (!stage.motion_complete()) stage.step();
//   double x = stage.actual_position_mm();

#include <cstdint>

#include "model/leadscrew_drive.h"
#include "pmd/axis_params.h"
#include "pmd/encoder.h"
#include "pmd/servo_filter.h"
#include "pmd/trajectory_generator.h"
#include "pmd/units.h"

namespace ipamacs::model {

/// One stage: the card's settings of its axis (pmd::AxisParams: servo cycle, servo gains,
/// travel and profile limits) plus what the card drives: the encoder, the PWM amplifier and
/// the leadscrew drive. units.counts_per_mm is not read; counts_per_mm() follows from the
/// encoder and the pitch.
struct StageParams : pmd::AxisParams {
  DriveParams drive;
  DriveIntegratorOptions integrator;
  double counts_per_rev = 4000.0;
  double supply_v = 24.0;  ///< PWM supply: ±100 % duty = ±supply_v

  double counts_per_mm() const { return counts_per_rev * drive.pitch_rev_per_mm; }
  /// Throws std::invalid_argument naming the first bad value.
  void validate() const;
};

/// The reference stage of docs/model.md#reference-values with the servo gains chosen in
/// README/CONTRIBUTING (see stage.cpp for how they were derived). `vertical` selects the Z-axis
/// load.
StageParams default_stage_params(bool vertical);

class Stage {
 public:
  /// At rest, servo on, encoder and commanded position at `position_mm`.
  explicit Stage(const StageParams& params, double position_mm = 0.0);

  // Commands of the motion card; they take effect at the next step().
  /// Trapezoidal point-to-point move (closed loop). Throws std::invalid_argument on
  /// non-positive velocity/acceleration or velocity above the stage maximum.
  void move_to(double target_mm, double velocity_mm_s, double accel_mm_s2, double decel_mm_s2);
  /// Velocity contouring (closed loop), signed velocity.
  void set_velocity(double velocity_mm_s, double accel_mm_s2, double decel_mm_s2);
  /// Smooth stop at `decel_mm_s2`; abrupt_stop() sets the commanded velocity to 0.
  void stop(double decel_mm_s2);
  void abrupt_stop();
  /// Open loop: the motor command register (±32767 ≙ ±100 % duty) is written
  /// directly; the servo filter is bypassed until close_loop().
  void set_motor_command(std::int16_t command);
  /// Back to closed loop: the trajectory generator restarts at rest at the actual
  /// position, the servo filter is reset.
  void close_loop();
  /// Throws std::invalid_argument unless |v| ≤ the stage maximum and a, d > 0.
  void validate_motion(double velocity_mm_s, double accel_mm_s2, double decel_mm_s2) const;
  /// External axial force on the carriage along +axis [N] (contact force).
  void set_external_force_n(double force_n) { drive_.set_external_force_n(force_n); }

  /// Advances one servo cycle.
  void step();
  /// Steps until time ≥ t_s.
  void run_until(double t_s);

  double time_s() const { return static_cast<double>(cycles_) * params_.units.cycle_s; }
  std::int64_t cycles() const { return cycles_; }
  std::int64_t encoder_counts() const { return encoder_counts_; }
  double actual_position_mm() const;
  double commanded_position_mm() const;
  /// Encoder difference over the last cycle [mm/s] (what the card reports).
  double actual_velocity_mm_s() const;
  double commanded_velocity_mm_s() const;
  double carriage_position_mm() const { return drive_.carriage_position_mm(); }
  std::int16_t motor_command() const { return motor_command_; }
  /// The position error the servo filter saw this cycle [counts]: commanded position
  /// of this cycle minus the encoder latched at its start (0 in open loop).
  std::int64_t following_error_counts() const { return following_error_; }
  double armature_voltage_v() const;
  bool open_loop() const { return open_loop_; }
  /// Trapezoid finished (at target, v = 0) or contouring velocity reached.
  bool motion_complete() const { return tg_.motion_complete(); }
  const LeadscrewDrive& drive() const { return drive_; }
  const pmd::ServoFilter& servo_filter() const { return filter_; }
  const pmd::TrajectoryGenerator& trajectory() const { return tg_; }
  const StageParams& params() const { return params_; }

 private:
  std::int64_t read_encoder() const;

  StageParams params_;
  pmd::PmdUnits units_;
  LeadscrewDrive drive_;
  pmd::TrajectoryGenerator tg_;
  pmd::ServoFilter filter_;
  pmd::Encoder encoder_;
  std::int64_t cycles_ = 0;
  std::int64_t encoder_counts_ = 0;
  std::int64_t previous_counts_ = 0;
  std::int16_t motor_command_ = 0;
  std::int64_t following_error_ = 0;
  bool open_loop_ = false;
};

}  // namespace ipamacs::model
