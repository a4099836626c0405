#pragma once
// Leadscrew DC-motor drive (docs/model.md#drive): armature circuit, rotor + screw + load,
// input dead zone, viscous/Coulomb friction with stiction, load torque through the
// screw, and the two backlash elements. Integrated with CVODE (OdeSolver).
//
//   L·di/dt  = dz(U) − Ke·ω − R·i
//   Jt·dω/dt = Km·i − Mf(ω) − ML,     ML = −F·r,  r = 1/(2π·p) [m/rad]
//   dθ/dt    = ω
//   dθm/dt   = ω_b = play_D(ω)        (published velocity backlash; θm = θ when D = 0)
//   Jt       = Im + m_s·r_s²/2 + m_load·r²
//
// F [N] is the total axial force on the carriage along +axis: the external force
// (contact) plus −m·g on a vertical axis. θ is the motor-shaft angle; θm the angle
// the encoder reports (they differ only through the published velocity-backlash
// element, whose dead band D is in rad/s; note that element, like the Simulink block
// it reproduces, lets θm creep at up to D/2 while the motor is at rest). The carriage
// sits behind the physical lost motion b [mm]: x_c = play_b(θ·r) when the axial
// force is small; when |F| exceeds carriage_hold_force_n the carriage rests on the
// nut flank the force pushes it to (x_c = θ·r + sign(F)·b/2), so a loaded vertical
// axis shows no lost motion until the load reverses.
//
// Discontinuities are never integrated across: the armature voltage is either held
// (set_voltage, typically once per servo cycle) and the integrator restarts at every
// change, or a smooth function of time (set_voltage_function) and the integrator
// stops at the dead-zone edges. Friction is a stuck/slipping mode machine whose
// switches (ω = 0, |Km·i − ML| = Ms) are located by CVODE's root finder, and the
// velocity-backlash state is updated at every extremum of ω (dω/dt = 0 root). So
// each right-hand side CVODE sees is smooth. A held-voltage interval is linear
// between friction switches, so by default it is advanced by its closed-form solution
// instead, switches included (LinearDriveSolution;
// DriveIntegratorOptions::exact_linear_segments = false gives the pure CVODE path):
// exact, and far cheaper than restarting CVODE at every servo cycle. CVODE integrates
// what has no closed form here: a smooth voltage function and complex poles (the
// velocity backlash has one: LinearDriveSolution::played_angle). Tests hold both
// paths against a tight-tolerance CVODE reference.
//
//   LeadscrewDrive drive(params);          // at rest at 0 mm
//   drive.set_voltage(6.0);
//   drive.advance_to(0.5);                 // 0.5 s later
//   double x = drive.carriage_position_mm();

#include <functional>
#include <memory>

#include "model/dead_zone.h"
#include "model/friction.h"
#include "model/ode_solver.h"

namespace ipamacs::model {

class LinearDriveSolution;

struct DriveParams {
  // Electrical
  double resistance_ohm = 4.0;              ///< R
  double inductance_h = 0.4e-3;             ///< L
  double back_emf_v_s_per_rad = 0.041;      ///< Ke
  double torque_constant_nm_per_a = 0.041;  ///< Km
  // Mechanical
  double rotor_inertia_kg_m2 = 4.2e-6;  ///< Im
  double screw_mass_kg = 0.011;         ///< m_s (solid steel cylinder)
  double screw_radius_m = 0.003;        ///< r_s
  double carried_mass_kg = 1.0;         ///< m_load (carriage and everything on it)
  double pitch_rev_per_mm = 2.0;        ///< p
  bool vertical = false;                ///< weight loads the screw (Z axis)
  double gravity_m_s2 = 9.81;
  FrictionParams friction{1e-6, 0.8e-3, 1.0e-3};
  DeadZone dead_zone{0.3, -0.3};
  // Backlash (0 disables)
  double velocity_backlash_rad_s = 0.0;  ///< D of the published element [rad/s]
  double lost_motion_mm = 0.001;         ///< b, motor shaft ↔ carriage [mm]
  double carriage_hold_force_n = 0.5;    ///< |F| above which the carriage rests on a flank

  /// Jt [kg·m²].
  double total_inertia_kg_m2() const;
  /// Carriage travel per motor radian [mm/rad] = 1/(2π·p).
  double mm_per_rad() const;
  /// Axial force on the carriage from gravity [N] (−m·g on a vertical axis, else 0).
  double gravity_force_n() const { return vertical ? -carried_mass_kg * gravity_m_s2 : 0.0; }
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Integrator settings. The defaults are the accuracy the tests certify against a
/// tight-tolerance reference (tests/model/leadscrew_drive_test.cpp).
struct DriveIntegratorOptions {
  double relative_tolerance = 1e-5;
  double atol_current_a = 1e-5;
  double atol_omega_rad_s = 1e-3;
  double atol_angle_rad = 1e-5;  ///< ≈ 0.006 encoder counts
  double max_step_s = 0.0;       ///< 0: unlimited
  /// Advance held-voltage intervals without a mode switch by the closed-form solution
  /// of the then linear ODE (LinearDriveSolution) instead of CVODE. Exact, and about
  /// a hundred times cheaper; CVODE still integrates every interval that contains a
  /// switch or a smooth voltage function.
  bool exact_linear_segments = true;

  void validate() const;
};

class LeadscrewDrive {
 public:
  /// At rest (stuck, i = 0) at carriage position `position_mm`. Throws
  /// std::invalid_argument on invalid parameters.
  explicit LeadscrewDrive(const DriveParams& params, const DriveIntegratorOptions& options = {},
                          double position_mm = 0.0);
  ~LeadscrewDrive();
  LeadscrewDrive(const LeadscrewDrive&) = delete;
  LeadscrewDrive& operator=(const LeadscrewDrive&) = delete;

  /// Armature voltage U [V], held from now on (zero-order hold).
  void set_voltage(double u_v);
  /// Armature voltage as a smooth function of absolute time t [s] (e.g. an open-loop
  /// sine). Replaces any held voltage until the next set_voltage().
  void set_voltage_function(std::function<double(double)> u_of_t);
  /// External axial force on the carriage along +axis [N] (e.g. a contact force),
  /// held from now on. Gravity on a vertical axis is added internally.
  void set_external_force_n(double force_n);

  /// Integrates to absolute time t_s ≥ time_s(). Pass `sample_only` when the inputs
  /// will not change at t_s (a log sample inside a servo cycle): the integrator may
  /// then step past t_s and interpolate, which is cheaper. Throws std::runtime_error
  /// if the integrator fails (it does not for physical parameters).
  void advance_to(double t_s, bool sample_only = false);

  double time_s() const { return t_; }
  double current_a() const { return y_[kCurrent]; }
  double omega_rad_s() const { return y_[kOmega]; }
  /// Motor-shaft angle θ [rad].
  double motor_angle_rad() const { return y_[kAngle]; }
  /// Angle the encoder reports, θm [rad] (= θ unless the velocity backlash is on).
  double encoder_angle_rad() const { return y_[kMeasuredAngle]; }
  /// Velocity behind the published backlash element, ω_b = dθm/dt [rad/s].
  double encoder_omega_rad_s() const;
  /// Carriage position [mm], behind the lost motion.
  double carriage_position_mm() const { return carriage_mm_; }
  /// Nut position [mm] = θ·r, the motor side of the lost motion.
  double nut_position_mm() const { return y_[kAngle] * mm_per_rad_; }
  /// Armature voltage applied now [V] (before the dead zone).
  double voltage_v() const;
  /// External axial force on the carriage set by set_external_force_n() [N].
  double external_force_n() const { return external_force_n_; }
  bool stuck() const { return stuck_; }
  const DriveParams& params() const { return params_; }
  OdeStats solver_stats() const;
  /// Intervals advanced by the closed-form linear solution instead of CVODE.
  long exact_segments() const { return exact_segments_; }
  /// Friction mode switches so far (breakaway, stop, reversal), however located.
  long mode_switches() const { return mode_switches_; }

 private:
  class System;
  enum : int { kCurrent = 0, kOmega = 1, kAngle = 2, kMeasuredAngle = 3, kStates = 4 };

  double input_v(double t) const { return u_function_ ? u_function_(t) : u_held_; }
  double load_torque_nm() const;
  void resolve_mode();
  void restart();
  void handle_root(const std::vector<int>& flags);
  void switch_at_zero_speed();
  void update_carriage();
  bool advance_exactly(double t_s, int depth = 0);
  void advance_stuck_play(double h);
  void advance_slipping_play(double angle_end_rad, double u_eff, double opposing, double h);

  DriveParams params_;
  double inertia_;
  double mm_per_rad_;
  double m_per_rad_;
  std::function<double(double)> u_function_;
  double u_held_ = 0.0;
  double external_force_n_ = 0.0;
  double t_ = 0.0;
  double y_[kStates] = {0, 0, 0, 0};
  bool stuck_ = true;
  int direction_ = 1;              // slipping direction (+1/−1)
  double velocity_play_y0_ = 0.0;  // ω_b at the start of the current monotone segment
  double carriage_mm_ = 0.0;
  double carriage_play_mm_ = 0.0;  // play-operator output (carriage when not pressed)
  bool needs_restart_ = true;
  long exact_segments_ = 0;
  long mode_switches_ = 0;
  std::unique_ptr<LinearDriveSolution> exact_;  // null when disabled or not applicable
  std::unique_ptr<System> system_;
  std::unique_ptr<OdeSolver> solver_;
};

}  // namespace ipamacs::model
