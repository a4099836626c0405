// Replica of the PMD chip's trajectory generator in its integer units (docs/model.md#tg).
#ifndef IPAMACS_PMD_TRAJECTORY_GENERATOR_H_
#define IPAMACS_PMD_TRAJECTORY_GENERATOR_H_

#include <cstdint>

#include "pmd/units.h"

namespace ipamacs::pmd {

/// Profile the generator is running.
enum class ProfileMode { kTrapezoidal, kVelocityContouring };

/// Per-axis profile generator of the PMD motion processor, one step() per servo cycle.
///
/// State, all integer: commanded position p (Fixed16, 1/65536 count), velocity v (Fixed16
/// counts/cycle, signed) and acceleration (Fixed16 counts/cycle², the change of v applied in
/// the last cycle). Each cycle first picks the new velocity v' and then moves p' = p + v', so
/// the position is always the exact sum of the velocities.
///
/// Trapezoidal point-to-point (move_to): with r = target − p, s = sign(r) and w = s·v the
/// speed towards the target, the new speed is
///   w' = max(w − decel, min(w + accel, vmax, u_stop(|r|)))   if w ≥ 0,
///   w' = min(w + decel, vmax, u_stop(|r|))                   if w < 0 (moving away: slow
///                                                             down and reverse at decel),
/// where u_stop(R) is the largest speed u whose discrete stop u + (u−d) + (u−2d) + … (positive
/// terms, d = decel) fits in R. Keeping that stop feasible every cycle makes the profile land
/// exactly on the target with a final step ≤ decel and reach v = 0 in the following cycle;
/// speed never rises by more than accel or falls by more than decel per cycle, never exceeds
/// vmax once at or below it, and a short move becomes a triangle. A command that arrives at a
/// speed above the new vmax, too close to stop, or moving away from the target slows at decel
/// (overshooting and coming back if it must).
///
/// Velocity contouring (set_velocity, stop): v ramps towards the signed command, by at most
/// accel while |v| grows in the same direction and by at most decel while slowing or crossing
/// zero, then holds it; the target is ignored.
///
/// Every command starts from the current commanded position and velocity (no jump). Commands
/// validate their arguments and throw std::invalid_argument, leaving the state unchanged;
/// step() never throws nor allocates. Register bounds (velocity, accel, decel ≤ kMaxRegister,
/// |target| ≤ kMaxRegister counts) mirror the chip's 32-bit registers and keep every
/// intermediate product inside 64 bits; the position itself does not wrap (48.16 in 64 bits).
///
/// Example:
///   TrajectoryGenerator tg(0);  tg.move_to(8000, 3221225, 5000, 5000);  // 1 mm at 15 mm/s
///   while (!tg.motion_complete()) tg.step();  // ends with tg.position_counts() == 8000
class TrajectoryGenerator {
 public:
  /// Largest velocity, acceleration or deceleration (raw Fixed16) and |target| (counts).
  static constexpr std::int64_t kMaxRegister = 0x7fffffff;

  /// At rest at position_counts, trapezoidal mode, motion complete.
  explicit TrajectoryGenerator(std::int64_t position_counts = 0);

  /// At rest at position_counts (|position_counts| ≤ kMaxRegister, else throws).
  void reset(std::int64_t position_counts);

  /// Trapezoidal move to target_counts with speed limit velocity, acceleration accel and
  /// deceleration decel (all Fixed16, in (0, kMaxRegister]); throws otherwise.
  void move_to(std::int64_t target_counts, Fixed16 velocity, Fixed16 accel, Fixed16 decel);

  /// Velocity contouring to the signed velocity (|velocity| ≤ kMaxRegister) with accel and
  /// decel in (0, kMaxRegister]; throws otherwise.
  void set_velocity(Fixed16 velocity, Fixed16 accel, Fixed16 decel);

  /// Smooth stop: contouring to velocity 0 at decel in (0, kMaxRegister]; throws otherwise.
  void stop(Fixed16 decel);

  /// Velocity 0 at once (position kept); contouring mode with command 0.
  void abrupt_stop();

  /// Advances one servo cycle.
  void step();

  /// Commanded position rounded to the nearest count (halves towards +∞).
  std::int64_t position_counts() const;
  Fixed16 position_fixed() const { return position_; }
  Fixed16 velocity() const { return velocity_; }
  /// Change of velocity applied by the last step() (0 after a command or reset).
  Fixed16 acceleration() const { return acceleration_; }
  /// Trapezoidal: at the target with v = 0. Contouring: v equals the commanded velocity.
  bool motion_complete() const;
  ProfileMode mode() const { return mode_; }

 private:
  void step_trapezoidal();
  void step_contouring();

  Fixed16 position_ = 0;
  Fixed16 velocity_ = 0;
  Fixed16 acceleration_ = 0;
  ProfileMode mode_ = ProfileMode::kTrapezoidal;
  Fixed16 target_ = 0;            // trapezoidal target position
  Fixed16 command_velocity_ = 0;  // trapezoidal: speed limit (> 0); contouring: signed command
  Fixed16 accel_ = 1;
  Fixed16 decel_ = 1;
};

}  // namespace ipamacs::pmd

#endif  // IPAMACS_PMD_TRAJECTORY_GENERATOR_H_
