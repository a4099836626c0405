// The one calibration type and law of the force sensor (core/force_calibration.h), against
// hand-computed values of the reference channels.
#include "core/force_calibration.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace ipamacs::core {
namespace {

// A calibration given by its coefficients, as the tests below write them out by hand.
ChannelCalibration channel(double a2, double a1, double a0, double slope, double offset,
                           double l_ofs_mm) {
  ChannelCalibration c;
  c.a2 = a2;
  c.a1 = a1;
  c.a0 = a0;
  c.slope_v_per_mn_mm = slope;
  c.offset_v_per_mn = offset;
  c.l_ofs_mm = l_ofs_mm;
  return c;
}

// Reference Z channel: a₂ = 0.0013044, a₁ = −0.099907, a₀ = 2.5497, slope = 0.0052878,
// offset = 0.10033, l_ofs = 27 mm (moved here from tests/controller/force_pid_test.cpp with the
// law it tests).
constexpr double kZa2 = 0.0013044, kZa1 = -0.099907, kZa0 = 2.5497;
constexpr double kZslope = 0.0052878, kZoffset = 0.10033, kZlofs = 27;

double stiffness(const ChannelCalibration& c, double y_stage_mm) {
  return c.stiffness_mn_per_mm(c.lever_arm_mm(y_stage_mm));
}

TEST(ChannelCalibration, LeverArmStiffnessOfTheReferenceZChannel) {
  const ChannelCalibration z = channel(kZa2, kZa1, kZa0, kZslope, kZoffset, kZlofs);
  // Y = 0, d = 27: (0.9509076 − 2.697489 + 2.5497)/(0.1427706 + 0.10033)
  //              = 0.8031186/0.2431006 = 3.3036471 mN/mm (published: ≈ 3.3).
  const double k0 = stiffness(z, 0);
  EXPECT_NEAR(k0, 0.8031186 / 0.2431006, 1e-12);
  EXPECT_NEAR(k0, 3.3, 0.01);
  // Y = +5, d = 32: (1.3357056 − 3.197024 + 2.5497)/(0.1692096 + 0.10033) = 0.6883816/0.2695396
  //              = 2.5539164: a longer lever arm is a softer sensor.
  const double k5 = stiffness(z, 5.0);
  EXPECT_NEAR(k5, 0.6883816 / 0.2695396, 1e-12);
  // Y = −5, d = 22: (0.6313296 − 2.197954 + 2.5497)/(0.1163316 + 0.10033) = 0.9830756/0.2166616
  //              = 4.5373781.
  const double km5 = stiffness(z, -5.0);
  EXPECT_NEAR(km5, 0.9830756 / 0.2166616, 1e-12);
  EXPECT_GT(km5, k0);
  EXPECT_GT(k0, k5);
  // The sign of l_ofs does not matter (|l_ofs|).
  EXPECT_EQ(stiffness(channel(kZa2, kZa1, kZa0, kZslope, kZoffset, -kZlofs), 5.0), k5);
  // Reference X channel, d = 9: 0.596909088/0.0665574 = 8.9683354 (published: ≈ 9.0).
  EXPECT_NEAR(stiffness(channel(4.3248e-5, -0.016406, 0.74106, 0.0027836, 0.041505, 9), 0),
              0.596909088 / 0.0665574, 1e-12);
}

TEST(ChannelCalibration, EachTermOfTheLawByHand) {
  const ChannelCalibration z = channel(kZa2, kZa1, kZa0, kZslope, kZoffset, kZlofs);
  EXPECT_EQ(z.lever_arm_mm(0.0), 27.0);
  EXPECT_EQ(z.lever_arm_mm(-2.5), 24.5);
  // k_U(27) = 0.0013044·729 − 0.099907·27 + 2.5497 = 0.9509076 − 2.697489 + 2.5497 = 0.8031186
  EXPECT_NEAR(z.volts_per_mm(27.0), 0.8031186, 1e-13);
  // U/F(27) = 0.0052878·27 + 0.10033 = 0.1427706 + 0.10033 = 0.2431006 V/mN
  EXPECT_NEAR(z.volts_per_mn(27.0), 0.2431006, 1e-15);
  // F = U/(U/F): −0.2431006 V at Y = 0 is −1 mN; 0.4862012 V at Y = 0 is +2 mN.
  EXPECT_NEAR(z.force_mn(-0.2431006, 27.0), -1.0, 1e-14);
  EXPECT_NEAR(z.force_mn(0.4862012, 27.0), 2.0, 1e-14);
  // A simple channel: k_U = 1·l² + 0·l + 1, U/F = 0.5·l + 1; at l = 2: k_U = 5, U/F = 2, k_F = 2.5,
  // and 3 V is 1.5 mN — exact in binary.
  const ChannelCalibration s = channel(1.0, 0.0, 1.0, 0.5, 1.0, 2.0);
  EXPECT_EQ(s.volts_per_mm(2.0), 5.0);
  EXPECT_EQ(s.volts_per_mn(2.0), 2.0);
  EXPECT_EQ(s.stiffness_mn_per_mm(s.lever_arm_mm(0.0)), 2.5);
  EXPECT_EQ(s.force_mn(3.0, 2.0), 1.5);
}

TEST(ChannelCalibration, ZeroSensitivityGivesTheIeeeResultWithoutThrowing) {
  // U/F(l) = 0 at l = 2 (slope −0.5, offset 1): the force is ±inf, 0/0 is NaN.
  const ChannelCalibration c = channel(0.0, 0.0, 1.0, -0.5, 1.0, 2.0);
  EXPECT_EQ(c.volts_per_mn(2.0), 0.0);
  EXPECT_EQ(c.force_mn(1.0, 2.0), HUGE_VAL);
  EXPECT_TRUE(std::isnan(c.force_mn(0.0, 2.0)));
  EXPECT_EQ(c.stiffness_mn_per_mm(2.0), HUGE_VAL);
}

TEST(ChannelCalibration, ReferenceChannelsAreTheSpecValuesAndValid) {
  const ChannelCalibration z = reference_calibration_z(), x = reference_calibration_x();
  EXPECT_EQ(z.a2, kZa2);
  EXPECT_EQ(z.a1, kZa1);
  EXPECT_EQ(z.a0, kZa0);
  EXPECT_EQ(z.slope_v_per_mn_mm, kZslope);
  EXPECT_EQ(z.offset_v_per_mn, kZoffset);
  EXPECT_EQ(z.l_ofs_mm, kZlofs);
  EXPECT_EQ(z.crosstalk, 0.0);
  EXPECT_NEAR(stiffness(z, 0.0), 0.8031186 / 0.2431006, 1e-12);
  EXPECT_NEAR(stiffness(x, 0.0), 0.596909088 / 0.0665574, 1e-12);
  EXPECT_NO_THROW(z.validate());
  EXPECT_NO_THROW(x.validate());
}

TEST(ChannelCalibration, ValidateRefusesNonPositiveTermsAndLargeCrosstalk) {
  ChannelCalibration c = reference_calibration_z();
  c.l_ofs_mm = 5.0;  // lever arm 5 − 6 = −1 mm at Y = −6
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = reference_calibration_z();
  c.offset_v_per_mn = -1.0;  // U/F(21) = 0.111 − 1 < 0
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = reference_calibration_z();
  c.a0 = -10.0;  // k_U < 0 everywhere in range
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = reference_calibration_z();
  c.crosstalk = 1.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c.crosstalk = -0.5;
  EXPECT_NO_THROW(c.validate());
}

}  // namespace
}  // namespace ipamacs::core
