#pragma once
// The calibration of one cantilever channel of the 2-D force transducer, and its law: the one
// type the simulated sensor (model/), the control program (controller/), the calibration fit
// (identification/) and the CLI share (docs/model.md, "Force transducer";
// docs/file_formats.md, "Calibration-coefficient files"):
//
//   lever arm          l      = |l_ofs| + Y                         [mm]   (Y: the Y stage)
//   volts/deflection   k_U(l) = a₂·l² + a₁·l + a₀                   [V/mm]
//   volts/force        U/F(l) = slope·l + offset                    [V/mN]
//   force              F      = U / (U/F(l))                        [mN]   (U tared) [V]
//   stiffness          k_F(l) = k_U(l) / (U/F(l))                   [mN/mm]
//
// k_U is evaluated as (a₂·l + a₁)·l + a₀ everywhere, so the simulated sensor and the
// controller that reads it agree to the last bit. In the calibration-coefficient file
// (controller/calibration_file.h) a, b, c are a₂, a₁, a₀ and slope, offset are
// slope_v_per_mn_mm, offset_v_per_mn.
//
// Bad input: the functions are pure arithmetic and never throw; where U/F(l) = 0 the force and
// k_F are the IEEE result (±inf or NaN). validate() checks a calibration over the published
// protocol's range; calibration_sense_problems() (controller/) over a rig's Y travel.
//
//   const core::ChannelCalibration z = core::reference_calibration_z();
//   double k = z.stiffness_mn_per_mm(z.lever_arm_mm(0.0));   // 3.3036 mN/mm at l = 27 mm

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::core {

struct ChannelCalibration {
  double a2 = 0.0;                 ///< [V/mm³]
  double a1 = 0.0;                 ///< [V/mm²]
  double a0 = 0.0;                 ///< [V/mm]
  double l_ofs_mm = 0.0;           ///< support offset of the beam; its sign does not matter
  double slope_v_per_mn_mm = 0.0;  ///< U/F per lever arm [V/(mN·mm)]
  double offset_v_per_mn = 0.0;    ///< U/F at lever arm 0 [V/mN]
  double crosstalk = 0.0;  ///< fraction of the other channel's bridge voltage added to this one

  /// l = |l_ofs| + Y [mm].
  double lever_arm_mm(double y_stage_mm) const { return std::fabs(l_ofs_mm) + y_stage_mm; }
  /// k_U(l) [V/mm].
  double volts_per_mm(double lever_arm_mm) const {
    return (a2 * lever_arm_mm + a1) * lever_arm_mm + a0;
  }
  /// U/F(l) [V/mN].
  double volts_per_mn(double lever_arm_mm) const {
    return slope_v_per_mn_mm * lever_arm_mm + offset_v_per_mn;
  }
  /// k_F(l) [mN/mm].
  double stiffness_mn_per_mm(double lever_arm_mm) const {
    return volts_per_mm(lever_arm_mm) / volts_per_mn(lever_arm_mm);
  }
  /// F [mN] from the (tared) voltage U [V] at lever arm l.
  double force_mn(double volts, double lever_arm_mm) const {
    return volts / volts_per_mn(lever_arm_mm);
  }

  /// Throws std::invalid_argument unless the lever arm, k_U and U/F are positive over
  /// the calibrated range of the published protocol, Y = −6 … +6 mm, and
  /// |crosstalk| < 1.
  void validate() const {
    for (double y : {-6.0, 0.0, 6.0}) {
      const double arm = lever_arm_mm(y);
      if (!(arm > 0.0) || !(volts_per_mm(arm) > 0.0) || !(volts_per_mn(arm) > 0.0)) {
        throw std::invalid_argument(
            "force calibration gives a non-positive lever arm, k_U or U/F at Y = " +
            std::to_string(y) + " mm (lever arm " + std::to_string(arm) + " mm)");
      }
    }
    if (!std::isfinite(crosstalk) || std::fabs(crosstalk) >= 1.0) {
      throw std::invalid_argument("crosstalk must be in (-1, 1)");
    }
  }
};

/// The reference (thesis) rig's calibration: the one place these numbers are
/// written in code. data/calibration/reference.calib and data/rig/reference.toml carry the
/// same values for users (tests/controller/calibration_file_test.cpp and
/// tests/model/rig_file_test.cpp check that they agree).
/// Lateral channel: k_F(9 mm) ≈ 8.97 mN/mm.
inline ChannelCalibration reference_calibration_x() {
  ChannelCalibration c;
  c.a2 = 4.3248e-5;
  c.a1 = -0.016406;
  c.a0 = 0.74106;
  c.l_ofs_mm = 9.0;
  c.slope_v_per_mn_mm = 0.0027836;
  c.offset_v_per_mn = 0.041505;
  return c;
}

/// Normal channel: k_F(27 mm) ≈ 3.30 mN/mm.
inline ChannelCalibration reference_calibration_z() {
  ChannelCalibration c;
  c.a2 = 0.0013044;
  c.a1 = -0.099907;
  c.a0 = 2.5497;
  c.l_ofs_mm = 27.0;
  c.slope_v_per_mn_mm = 0.0052878;
  c.offset_v_per_mn = 0.10033;
  return c;
}

}  // namespace ipamacs::core
