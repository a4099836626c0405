#include "pmd/encoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "pmd/units.h"

namespace ipamacs::pmd {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCount = 2 * kPi / 4000;  // one count of the reference encoder [rad]

TEST(EncoderTest, KnownAnglesToCounts) {
  const Encoder enc;  // 4000 counts/rev
  EXPECT_EQ(enc.counts(0.0), 0);
  EXPECT_EQ(enc.counts(0.5 * kCount), 0);
  EXPECT_EQ(enc.counts(1.5 * kCount), 1);
  EXPECT_EQ(enc.counts(1.0), 636);              // 4000/2π = 636.62
  EXPECT_EQ(enc.counts(100.0), 63661);          // 63661.98
  EXPECT_EQ(enc.counts(-100.0), -63662);        // floor, not truncation
  EXPECT_EQ(enc.counts(-1e-9), -1);             // just below the zero edge
  EXPECT_EQ(enc.counts(2 * kPi - 1e-9), 3999);  // 1e-9 rad ≪ one count (1.6e-3 rad)
  EXPECT_EQ(enc.counts(2 * kPi + 1e-9), 4000);
  EXPECT_EQ(enc.counts(-7 * 2 * kPi - 0.5 * kCount), -28001);
}

TEST(EncoderTest, CountsToCarriageTravel) {
  const Encoder enc;  // 4000 counts/rev, 2 rev/mm
  EXPECT_DOUBLE_EQ(enc.counts_per_mm(), 8000.0);
  EXPECT_DOUBLE_EQ(enc.mm_per_count(), 0.125e-3);  // 0.125 µm
  EXPECT_DOUBLE_EQ(enc.counts_to_mm(8000), 1.0);
  EXPECT_DOUBLE_EQ(enc.counts_to_mm(-100000), -12.5);
  EXPECT_DOUBLE_EQ(enc.counts_to_mm(enc.counts(2 * 2 * kPi + 1e-9)), 1.0);  // 2 rev = 1 mm
  EXPECT_DOUBLE_EQ(enc.counts_per_mm(), PmdUnits{}.counts_per_mm);
}

TEST(EncoderTest, OtherResolutionAndPitch) {
  const Encoder enc(500, 0.5);  // 250 counts/mm
  EXPECT_EQ(enc.counts_per_rev(), 500);
  EXPECT_DOUBLE_EQ(enc.pitch_rev_per_mm(), 0.5);
  EXPECT_EQ(enc.counts(3 * 2 * kPi + 1e-9), 1500);
  EXPECT_EQ(enc.counts(1.0), 79);  // 500/2π = 79.58
  EXPECT_DOUBLE_EQ(enc.counts_to_mm(250), 1.0);
}

TEST(EncoderTest, InvalidParametersThrow) {
  EXPECT_THROW(Encoder(0, 2.0), std::invalid_argument);
  EXPECT_THROW(Encoder(-4000, 2.0), std::invalid_argument);
  EXPECT_THROW(Encoder(4000, 0.0), std::invalid_argument);
  EXPECT_THROW(Encoder(4000, -2.0), std::invalid_argument);
  EXPECT_THROW(Encoder(4000, std::nan("")), std::invalid_argument);
  EXPECT_THROW(Encoder(4000, std::numeric_limits<double>::infinity()), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::pmd
