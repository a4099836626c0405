#pragma once
// Test helper: two calibrations are the same, value by value (exact: both come from the same
// decimal text or literal). Used where a user's reference file is checked against
// core::reference_calibration_x/z.
//
//   expect_same_calibration(load_rig_params(f).sensor.z.calibration, reference_calibration_z());

#include <gtest/gtest.h>

#include "core/force_calibration.h"

namespace ipamacs::core {

inline void expect_same_calibration(const ChannelCalibration& got, const ChannelCalibration& want) {
  EXPECT_EQ(got.a2, want.a2);
  EXPECT_EQ(got.a1, want.a1);
  EXPECT_EQ(got.a0, want.a0);
  EXPECT_EQ(got.l_ofs_mm, want.l_ofs_mm);
  EXPECT_EQ(got.slope_v_per_mn_mm, want.slope_v_per_mn_mm);
  EXPECT_EQ(got.offset_v_per_mn, want.offset_v_per_mn);
  EXPECT_EQ(got.crosstalk, want.crosstalk);
}

}  // namespace ipamacs::core
