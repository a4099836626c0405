// The motion card's settings of one stage axis: servo cycle, servo-filter registers and the
// profile limits (docs/model.md, the motion controller).
#ifndef IPAMACS_PMD_AXIS_PARAMS_H_
#define IPAMACS_PMD_AXIS_PARAMS_H_

#include "pmd/servo_filter.h"
#include "pmd/units.h"

namespace ipamacs::pmd {

/// What the host programs into the card for one axis (or into the host-side replicas of
/// hw/analog), in user units: the servo cycle, the PID registers, and the limits every motion
/// command is checked against. No drive, no amplifier: model::StageParams adds those.
///
/// units.cycle_s is the servo cycle [s]. units.counts_per_mm is not one of these settings and
/// is not read: the encoder scale follows from the stage's encoder and leadscrew
/// (model::StageParams::counts_per_mm()), so whoever needs it (hw::AnalogAxisOptions::
/// for_stage) takes it as a separate argument.
///
///   AxisParams a;  a.servo = reference_servo_gains();
///   a.validate();  // throws std::invalid_argument naming the first bad value
struct AxisParams {
  PmdUnits units;    ///< cycle_s: the servo cycle [s], > 0; counts_per_mm: not read (see above)
  ServoGains servo;  ///< the servo-filter registers (all 0: no gain)
  double travel_mm = 25.0;            ///< full travel [mm], centred on the zero position, > 0
  double max_velocity_mm_s = 15.0;    ///< faster commands are refused [mm/s], > 0
  double acceleration_mm_s2 = 200.0;  ///< default for commands that give none [mm/s²], > 0
  /// The profile acceleration the host sets per operation mode [mm/s²] (rig keys [stage]
  /// formula_acceleration_mm_s2, force_acceleration_mm_s2): position formulae, force feedback.
  /// 0: acceleration_mm_s2 (the default). Read through the accessors below.
  double formula_acceleration_mm_s2 = 0.0;
  double force_acceleration_mm_s2 = 0.0;
  double formula_acceleration() const {
    return formula_acceleration_mm_s2 > 0.0 ? formula_acceleration_mm_s2 : acceleration_mm_s2;
  }
  double force_acceleration() const {
    return force_acceleration_mm_s2 > 0.0 ? force_acceleration_mm_s2 : acceleration_mm_s2;
  }

  /// servo.validate(), then each value above in turn; throws std::invalid_argument
  /// "stage parameter <name> must be > 0" for the first that is not finite and > 0 (the two
  /// per-mode accelerations: finite and >= 0).
  void validate() const;
};

/// The servo-filter registers of the reference stage (the derivation is in axis_params.cpp):
/// kp 60, kd 1500, ki 400, kvff 860, kaff 42000, kout 65536, bias 0, integration limit 3200,
/// output limit 32767. Designed for the 409.6 µs cycle of the reference card.
ServoGains reference_servo_gains();

}  // namespace ipamacs::pmd

#endif  // IPAMACS_PMD_AXIS_PARAMS_H_
