#pragma once
// Bearing and brush friction of the drive, referred to the motor shaft (docs/model.md#drive):
//
//   Mf(ω) = µ·ω + Mc·sign(ω)          while slipping (ω ≠ 0)
//   |Mf|  ≤ Ms                          while stuck (ω = 0)
//
// Stiction is handled as two modes, not by a smoothed sign(): a stuck motor stays
// stuck while the drive torque τ (motor torque minus load torque) satisfies
// |τ| ≤ Ms; it breaks away in the direction of τ once |τ| > Ms. While slipping the
// direction is fixed until ω crosses zero, so the right-hand side is smooth inside
// a mode and the integrator never chatters. Mc = Ms = 0 reproduces the published
// (viscous-only) model.
//
//   FrictionParams f{.viscous_nm_s_per_rad = 1e-6, .coulomb_nm = 8e-4, .static_nm = 1e-3};
//   int dir = breakaway_direction(f, 2e-3);   // +1: the motor starts forwards

namespace ipamacs::model {

struct FrictionParams {
  double viscous_nm_s_per_rad = 0.0;  ///< µ [N·m·s/rad], ≥ 0
  double coulomb_nm = 0.0;            ///< Mc [N·m], ≥ 0 (kinetic)
  double static_nm = 0.0;             ///< Ms [N·m], ≥ Mc (breakaway)

  /// Throws std::invalid_argument on negative values or static < coulomb.
  void validate() const;
};

/// Friction torque [N·m] while slipping in `direction` (+1 or −1) at speed ω.
inline double slip_friction_nm(const FrictionParams& f, double omega_rad_s, int direction) {
  return f.viscous_nm_s_per_rad * omega_rad_s + f.coulomb_nm * direction;
}

/// Direction in which a motor at rest starts under drive torque τ [N·m]:
/// 0 (stays stuck) while |τ| ≤ Ms, else sign(τ).
inline int breakaway_direction(const FrictionParams& f, double drive_torque_nm) {
  if (drive_torque_nm > f.static_nm) return 1;
  if (drive_torque_nm < -f.static_nm) return -1;
  return 0;
}

}  // namespace ipamacs::model
