#pragma once
// Calibrated description of one cantilever channel of the 2-D force transducer
// (SPEC §4, §7.2, §11):
//
//   lever arm         y      = |l_ofs| + pos_Y                       [mm]
//   volts/deflection  k_U(y) = a₂·y² + a₁·y + a₀                     [V/mm]
//   volts/force       U/F(y) = slope·y + offset                      [V/mN]
//   stiffness         k_F(y) = k_U(y) / (U/F(y))                     [mN/mm]
//
// The same coefficients appear in the calibration-coefficient file (§7.2: a, b, c
// are a₂, a₁, a₀). Here they describe the simulated sensor's truth.
//
//   ChannelCalibration z = reference_calibration_z();
//   double k = z.stiffness_mn_per_mm(z.lever_arm_mm(0.0));   // ≈ 3.3 mN/mm

namespace ipamacs::model {

struct ChannelCalibration {
  double a2 = 0.0;  ///< [V/mm³]
  double a1 = 0.0;  ///< [V/mm²]
  double a0 = 0.0;  ///< [V/mm]
  double l_ofs_mm = 0.0;
  double slope_v_per_mn_mm = 0.0;
  double offset_v_per_mn = 0.0;
  double crosstalk = 0.0;  ///< fraction of the other channel's bridge voltage added to this one

  double lever_arm_mm(double y_stage_mm) const;
  double volts_per_mm(double lever_arm_mm) const {
    return (a2 * lever_arm_mm + a1) * lever_arm_mm + a0;
  }
  double volts_per_mn(double lever_arm_mm) const {
    return slope_v_per_mn_mm * lever_arm_mm + offset_v_per_mn;
  }
  double stiffness_mn_per_mm(double lever_arm_mm) const {
    return volts_per_mm(lever_arm_mm) / volts_per_mn(lever_arm_mm);
  }
  /// Throws std::invalid_argument unless the lever arm, k_U and U/F are positive over
  /// the calibrated range of the published protocol, Y = −6 … +6 mm (SPEC §10.3).
  void validate() const;
};

/// The contact law of SPEC §4 (dead-zone dynamics): with d the sensor displacement
/// in the feedback direction and gaps dist₊ > 0 > dist₋ to the objects on either side,
///   F = k_F·(d − dist₊) for d ≥ dist₊;  k_F·(d − dist₋) for d ≤ dist₋;  0 otherwise.
/// The simulated rig reaches it as the quasi-static limit of a stiff contact.
inline double dead_zone_contact_force_mn(double d_mm, double dist_pos_mm, double dist_neg_mm,
                                         double k_f_mn_per_mm) {
  if (d_mm >= dist_pos_mm) return k_f_mn_per_mm * (d_mm - dist_pos_mm);
  if (d_mm <= dist_neg_mm) return k_f_mn_per_mm * (d_mm - dist_neg_mm);
  return 0.0;
}

ChannelCalibration reference_calibration_x();  ///< SPEC §11, lateral channel
ChannelCalibration reference_calibration_z();  ///< SPEC §11, normal channel

}  // namespace ipamacs::model
