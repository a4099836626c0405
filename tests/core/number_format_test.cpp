// The one number formatter (core/number_format.h): printf forms of any length, non-finite
// placeholders and the shortest exact round trip, against hand-written text.
#include "core/number_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

namespace ipamacs::core {
namespace {

TEST(NumberFormat, FormatIsPrintf) {
  EXPECT_EQ(format("%.6g", 0.0052878), "0.0052878");
  EXPECT_EQ(format("%.6g", 1.0 / 3.0), "0.333333");
  EXPECT_EQ(format("%+.2f %%", 3.2199), "+3.22 %");
  EXPECT_EQ(format("%.6f", -1.5), "-1.500000");
  EXPECT_EQ(format("%.10g", 0.1), "0.1");
  EXPECT_EQ(format("%g", 1e-7), "1e-07");
  EXPECT_EQ(format("%s = %d", "n", 42), "n = 42");
  EXPECT_EQ(format("no arguments"), "no arguments");
  EXPECT_EQ(format("%s", ""), "");
}

TEST(NumberFormat, FormatHasNoLengthLimit) {
  // Longer than the 127-character first try and than any old fixed buffer (≤ 160).
  const std::string long_text(300, 'x');
  EXPECT_EQ(format("[%s] %d", long_text.c_str(), 7), "[" + long_text + "] 7");
  EXPECT_EQ(format("%.200f", 1.0).size(), 202u);  // "1." and 200 zeros
}

TEST(NumberFormat, FormatFiniteReplacesNonFinite) {
  EXPECT_EQ(format_finite("%.3f", 2.0), "2.000");
  EXPECT_EQ(format_finite("%.3f", std::nan("")), "n/a");
  EXPECT_EQ(format_finite("%.3f", -HUGE_VAL), "n/a");
  EXPECT_EQ(format_finite("%.3f", HUGE_VAL, "-"), "-");
}

TEST(NumberFormat, RoundTripIsShortestExactText) {
  EXPECT_EQ(round_trip(0.1), "0.1");
  EXPECT_EQ(round_trip(0.25), "0.25");
  EXPECT_EQ(round_trip(-2.5), "-2.5");
  EXPECT_EQ(round_trip(0.0), "0");
  EXPECT_EQ(round_trip(4.3248e-5), "4.3248e-05");
  // Integers keep all their digits (never fewer significant digits than integer digits).
  EXPECT_EQ(round_trip(100000.0), "100000");
  EXPECT_EQ(round_trip(123456789.0), "123456789");
  EXPECT_EQ(round_trip(1e21), "1e+21");
  // 1/3 needs all 16 digits; 0.1 + 0.2 needs 17.
  EXPECT_EQ(round_trip(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(round_trip(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(round_trip(HUGE_VAL), "inf");
  const double values[] = {1.0 / 7.0, 6.02214076e23, 5e-324, -123.456, 27.0, 0.0052878};
  for (double v : values) EXPECT_EQ(std::strtod(round_trip(v).c_str(), nullptr), v) << v;
}

}  // namespace
}  // namespace ipamacs::core
