#include "model/friction.h"

#include <gtest/gtest.h>

namespace ipamacs::model {
namespace {

TEST(Friction, SlipTorqueIsViscousPlusCoulombInTheSlipDirection) {
  const FrictionParams f{2e-6, 0.8e-3, 1e-3};
  EXPECT_DOUBLE_EQ(slip_friction_nm(f, 100.0, 1), 2e-4 + 0.8e-3);
  EXPECT_DOUBLE_EQ(slip_friction_nm(f, -100.0, -1), -2e-4 - 0.8e-3);
  // At ω = 0 the direction, not the sign of ω, decides (no chattering sign()).
  EXPECT_DOUBLE_EQ(slip_friction_nm(f, 0.0, -1), -0.8e-3);
}

TEST(Friction, BreakawayOnlyAboveStaticFriction) {
  const FrictionParams f{0.0, 0.8e-3, 1e-3};
  EXPECT_EQ(breakaway_direction(f, 0.99e-3), 0);
  EXPECT_EQ(breakaway_direction(f, -1e-3), 0);
  EXPECT_EQ(breakaway_direction(f, 1.01e-3), 1);
  EXPECT_EQ(breakaway_direction(f, -1.01e-3), -1);
}

TEST(Friction, Validation) {
  EXPECT_NO_THROW((FrictionParams{1e-6, 0.0, 0.0}.validate()));
  EXPECT_THROW((FrictionParams{-1e-6, 0.0, 0.0}.validate()), std::invalid_argument);
  EXPECT_THROW((FrictionParams{0.0, 1e-3, 0.5e-3}.validate()), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
