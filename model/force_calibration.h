#pragma once
// The force-transducer channel calibration of the simulated sensor: the one calibration type
// and law of core/force_calibration.h (lever arm l = |l_ofs| + Y, k_U(l) = a₂·l² + a₁·l + a₀
// [V/mm], U/F(l) = slope·l + offset [V/mN], k_F = k_U / (U/F) [mN/mm]), and the contact law
// of the dead-zone dynamics. Here the coefficients describe the simulated sensor's truth.
//
//   ChannelCalibration z = reference_calibration_z();
//   double k = z.stiffness_mn_per_mm(z.lever_arm_mm(0.0));   // ≈ 3.3 mN/mm

#include "core/force_calibration.h"

namespace ipamacs::model {

using core::ChannelCalibration;
using core::reference_calibration_x;  ///< docs/model.md#reference-values, lateral channel
using core::reference_calibration_z;  ///< docs/model.md#reference-values, normal channel

/// The contact law of docs/model.md#force-sensor (dead-zone dynamics): with d the sensor
/// displacement in the feedback direction and gaps dist₊ > 0 > dist₋ to the objects on either side,
///   F = k_F·(d − dist₊) for d ≥ dist₊;  k_F·(d − dist₋) for d ≤ dist₋;  0 otherwise.
/// The simulated rig reaches it as the quasi-static limit of a stiff contact.
inline double dead_zone_contact_force_mn(double d_mm, double dist_pos_mm, double dist_neg_mm,
                                         double k_f_mn_per_mm) {
  if (d_mm >= dist_pos_mm) return k_f_mn_per_mm * (d_mm - dist_pos_mm);
  if (d_mm <= dist_neg_mm) return k_f_mn_per_mm * (d_mm - dist_neg_mm);
  return 0.0;
}

}  // namespace ipamacs::model
