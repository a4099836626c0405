#pragma once
// A ServoIo backed by the model's leadscrew drive (model::LeadscrewDrive: DC motor ODE with
// dead zone, friction with stiction, backlash; docs/model.md#drive) and a quantising motor-shaft
// encoder (pmd::Encoder), so the analog stage drive can be run in closed loop against the very
// model the simulated rig uses, deterministically. It is part of ipamacs::hw_sim, beside the
// simulated rig, because it needs the model; the analog axis (ipamacs::hw_analog) does not.
//
//   armature voltage  U_a = amplifier_gain_v_per_v · clamp(U_cmd, ±command_limit_v)
//   encoder           counts = ⌊θm / 2π · counts_per_rev⌋   (counts_per_mm = counts_per_rev · p)
//
// Timing: with advance_per_write (default), every output update — write_command_v() or
// safe_off() — holds the new voltage and advances the drive by tick_s, so the servo loop's
// read → compute → write sequence reproduces model::Stage's cycle exactly (the encoder a tick
// reads is the one latched at the end of the previous tick). advance(dt) advances the drive
// with the held voltage without a write (e.g. when advance_per_write is off and a test keeps
// its own time). Not thread-safe: one servo loop drives it.
//
//   const model::StageParams p = model::default_stage_params(false);
//   ModelServoIo io(ModelServoIoOptions::for_stage(p));
//   AnalogAxis x(io, AnalogAxisOptions::for_stage(p, p.counts_per_mm()));

#include <cstdint>

#include "hw/analog/servo_io.h"
#include "model/leadscrew_drive.h"
#include "model/stage.h"
#include "pmd/encoder.h"

namespace ipamacs::hw {

struct ModelServoIoOptions {
  model::DriveParams drive;
  model::DriveIntegratorOptions integrator;
  std::int32_t counts_per_rev = 4000;   ///< encoder resolution; counts/mm = this · pitch
  double tick_s = 409.6e-6;             ///< drive time per output update [s], > 0
  double command_limit_v = 10.0;        ///< the AO range: |U_cmd| is clipped to it [V], > 0
  double amplifier_gain_v_per_v = 2.4;  ///< armature V per command V (24 V supply / 10 V)
  double position_mm = 0.0;             ///< start position (mid-count, encoder reads its count)
  bool advance_per_write = true;        ///< see the header comment

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
  /// The stage's drive, integrator, encoder and servo cycle; amplifier gain
  /// stage.supply_v / command_limit_v, so a full-scale command gives the full supply, as the
  /// card's ±100 % PWM does.
  static ModelServoIoOptions for_stage(const model::StageParams& stage,
                                       double command_limit_v = 10.0);
};

class ModelServoIo final : public ServoIo {
 public:
  /// Throws std::invalid_argument on bad options (or drive parameters).
  explicit ModelServoIo(const ModelServoIoOptions& options);

  std::int64_t read_encoder_counts() override;
  /// Clips to ±command_limit_v, holds U_a, and (advance_per_write) advances one tick.
  /// Throws std::invalid_argument on a non-finite voltage, std::runtime_error if the
  /// integrator fails (it does not for physical parameters).
  void write_command_v(double volts) override;
  double command_limit_v() const override { return options_.command_limit_v; }
  /// 0 V, and (advance_per_write) one tick; never throws (an integrator failure is counted).
  void safe_off() noexcept override;

  /// Advances the drive by dt_s ≥ 0 with the held voltage.
  void advance(double dt_s);
  /// External axial force on the carriage along +axis [N], held from now on.
  void set_external_force_n(double force_n) { drive_.set_external_force_n(force_n); }

  double time_s() const { return drive_.time_s(); }
  double last_command_v() const { return command_v_; }
  long writes() const { return writes_; }
  long safe_offs() const { return safe_offs_; }
  long failures() const { return failures_; }
  double counts_per_mm() const { return encoder_.counts_per_mm(); }
  const model::LeadscrewDrive& drive() const { return drive_; }
  const ModelServoIoOptions& options() const { return options_; }

 private:
  void hold(double command_v);

  ModelServoIoOptions options_;
  model::LeadscrewDrive drive_;
  pmd::Encoder encoder_;
  std::int64_t ticks_ = 0;  // output updates advanced so far
  double base_s_ = 0.0;     // time added by advance()
  double command_v_ = 0.0;
  long writes_ = 0, safe_offs_ = 0, failures_ = 0;
};

}  // namespace ipamacs::hw
