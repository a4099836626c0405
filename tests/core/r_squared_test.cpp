// The one R² (core/r_squared.h) against hand-computed values and its documented edge cases.
#include "core/r_squared.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace ipamacs::core {
namespace {

TEST(RSquared, HandComputedValues) {
  // y = 1 2 3 4: ȳ = 2.5, SS_tot = 2.25 + 0.25 + 0.25 + 2.25 = 5; one miss by 1: SS_res = 1.
  EXPECT_DOUBLE_EQ(r_squared({1, 2, 3, 4}, {1, 2, 3, 5}), 0.8);
  EXPECT_EQ(r_squared({1, 2, 3, 4}, {1, 2, 3, 4}), 1.0);
  // The mean as the fit: exactly 0; worse than the mean: negative (SS_res = 4·5 = 20 → −3).
  EXPECT_EQ(r_squared({1, 2, 3, 4}, {2.5, 2.5, 2.5, 2.5}), 0.0);
  EXPECT_EQ(r_squared({1, 2, 3, 4}, {4, 5, 0, 1}), 1.0 - (9.0 + 9 + 9 + 9) / 5.0);
}

TEST(RSquared, FromSkipsTheFirstSamples) {
  // From 2 on: y = 3 5, ȳ = 4, SS_tot = 2; ŷ = 3 4: SS_res = 1 → 0.5. The first two,
  // however wrong, do not count.
  EXPECT_EQ(r_squared({100, -100, 3, 5}, {0, 0, 3, 4}, 2), 0.5);
}

TEST(RSquared, WhereCountsOnlyTheUsedSamples) {
  const std::vector<double> y = {1, 1e9, 2, 3, 4}, y_hat = {1, 0, 2, 3, 5};
  const std::vector<char> use = {1, 0, 1, 1, 1};
  EXPECT_DOUBLE_EQ(r_squared_where(y, y_hat, [&](std::size_t i) { return use[i] != 0; }), 0.8);
}

TEST(RSquared, NoCancellationFarFromZero) {
  // Positions around 1e8 mm varying by ±1: the one-pass Σy²/n − ȳ² would lose every digit
  // (1e16 against 1); the two-pass mean keeps 0.8 to ~1e-9 (the last digits of 1e8 + k).
  const double o = 1e8;
  EXPECT_NEAR(r_squared({o + 1, o + 2, o + 3, o + 4}, {o + 1, o + 2, o + 3, o + 5}), 0.8, 1e-9);
}

TEST(RSquared, EdgeCasesAsDocumented) {
  // No sample: NaN (empty, from past the end, nothing used).
  EXPECT_TRUE(std::isnan(r_squared({}, {})));
  EXPECT_TRUE(std::isnan(r_squared({1, 2}, {1, 2}, 2)));
  EXPECT_TRUE(std::isnan(r_squared_where({1, 2}, {1, 2}, [](std::size_t) { return false; })));
  // Constant y: 1 if reproduced exactly, else 0. 0.1 three times: the rounded mean of
  // 0.1 + 0.1 + 0.1 is not exactly 0.1, yet the data are constant.
  EXPECT_EQ(r_squared({0.1, 0.1, 0.1}, {0.1, 0.1, 0.1}), 1.0);
  EXPECT_EQ(r_squared({0.1, 0.1, 0.1}, {0.1, 0.2, 0.1}), 0.0);
  EXPECT_EQ(r_squared({7}, {7}), 1.0);
  // Lengths must match.
  EXPECT_THROW(r_squared({1, 2, 3}, {1, 2}), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::core
