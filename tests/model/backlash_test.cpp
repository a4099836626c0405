#include "model/backlash.h"

#include <gtest/gtest.h>

namespace ipamacs::model {
namespace {

TEST(PlayOperator, HoldsThroughTheDeadBandAfterAReversal) {
  PlayOperator play(1.0);                   // D = 1, output starts at 0 with input 0 (centred)
  EXPECT_DOUBLE_EQ(play.update(0.4), 0.0);  // inside the band
  EXPECT_DOUBLE_EQ(play.update(2.0), 1.5);  // engaged: u − D/2
  EXPECT_DOUBLE_EQ(play.update(3.0), 2.5);  // follows one-to-one
  EXPECT_DOUBLE_EQ(play.update(2.2), 2.5);  // reversed: holds
  EXPECT_DOUBLE_EQ(play.update(2.0), 2.5);  // input moved through D exactly
  EXPECT_DOUBLE_EQ(play.update(1.0), 1.5);  // engaged backwards: u + D/2
}

TEST(PlayOperator, ZeroWidthIsIdentity) {
  PlayOperator play(0.0);
  for (double u : {0.0, 1.0, -3.0, 2.5}) EXPECT_DOUBLE_EQ(play.update(u), u);
  EXPECT_THROW(PlayOperator(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
