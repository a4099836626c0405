#include "model/dead_zone.h"

#include <gtest/gtest.h>

namespace ipamacs::model {
namespace {

TEST(DeadZone, PiecewiseLinearWithGap) {
  const DeadZone dz{0.3, -0.5};
  EXPECT_DOUBLE_EQ(dz.apply(0.0), 0.0);
  EXPECT_DOUBLE_EQ(dz.apply(0.29), 0.0);
  EXPECT_DOUBLE_EQ(dz.apply(-0.49), 0.0);
  EXPECT_DOUBLE_EQ(dz.apply(0.3), 0.0);  // continuous at the edges
  EXPECT_DOUBLE_EQ(dz.apply(-0.5), 0.0);
  EXPECT_DOUBLE_EQ(dz.apply(1.3), 1.0);
  EXPECT_DOUBLE_EQ(dz.apply(-1.5), -1.0);
}

TEST(DeadZone, OffWhenZeroAndValidated) {
  const DeadZone off{0.0, 0.0};
  EXPECT_DOUBLE_EQ(off.apply(0.123), 0.123);
  EXPECT_DOUBLE_EQ(off.apply(-7.0), -7.0);
  EXPECT_NO_THROW(off.validate());
  EXPECT_THROW((DeadZone{-0.1, -0.2}.validate()), std::invalid_argument);
  EXPECT_THROW((DeadZone{0.1, 0.2}.validate()), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
