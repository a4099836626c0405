#include "model/force_calibration.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {

double ChannelCalibration::lever_arm_mm(double y_stage_mm) const {
  return std::fabs(l_ofs_mm) + y_stage_mm;
}

void ChannelCalibration::validate() const {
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

ChannelCalibration reference_calibration_x() {
  ChannelCalibration c;
  c.a2 = 4.3248e-5;
  c.a1 = -0.016406;
  c.a0 = 0.74106;
  c.l_ofs_mm = 9.0;
  c.slope_v_per_mn_mm = 0.0027836;
  c.offset_v_per_mn = 0.041505;
  return c;
}

ChannelCalibration reference_calibration_z() {
  ChannelCalibration c;
  c.a2 = 0.0013044;
  c.a1 = -0.099907;
  c.a0 = 2.5497;
  c.l_ofs_mm = 27.0;
  c.slope_v_per_mn_mm = 0.0052878;
  c.offset_v_per_mn = 0.10033;
  return c;
}

}  // namespace ipamacs::model
