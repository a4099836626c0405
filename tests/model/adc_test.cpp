#include "model/adc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ipamacs::model {
namespace {

// 16 bit over ±10 V: LSB = 20 V / 65536 = 305.17578125 µV, exactly representable, so the
// hand-computed codes and volts below are exact.
constexpr double kLsb = 20.0 / 65536.0;

void expect_sample(const AdcSample& s, std::int32_t code, double volts, bool saturated) {
  EXPECT_EQ(s.code, code);
  EXPECT_DOUBLE_EQ(s.volts, volts);
  EXPECT_EQ(s.saturated, saturated);
}

TEST(Adc, LsbAndCodeRange) {
  const AdcParams adc;  // 16 bit, ±10 V
  EXPECT_EQ(adc.lsb_v(), kLsb);
  EXPECT_EQ(adc.lsb_v(), 305.17578125e-6);
  EXPECT_EQ(adc.min_code(), -32768);
  EXPECT_EQ(adc.max_code(), 32767);
  const AdcParams twelve{12, 5.0};
  EXPECT_EQ(twelve.lsb_v(), 10.0 / 4096.0);
  EXPECT_EQ(twelve.min_code(), -2048);
  EXPECT_EQ(twelve.max_code(), 2047);
  const AdcParams widest{32, 10.0};
  EXPECT_EQ(widest.min_code(), std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(widest.max_code(), std::numeric_limits<std::int32_t>::max());
}

TEST(Adc, RoundsKnownVoltagesToNearestCode) {
  const AdcParams adc;
  expect_sample(quantise(0.0, adc), 0, 0.0, false);  // mid-tread: 0 V is a code
  // 1 V / LSB = 3276.8 → 3277; 3277·20/65536 = 1.00006103515625 V.
  expect_sample(quantise(1.0, adc), 3277, 1.00006103515625, false);
  expect_sample(quantise(-1.0, adc), -3277, -1.00006103515625, false);
  expect_sample(quantise(5.0, adc), 16384, 5.0, false);  // exactly on a code
  // 2.5 mV / LSB = 8.192 → 8 codes = 2.44140625 mV.
  expect_sample(quantise(2.5e-3, adc), 8, 0.00244140625, false);
  // 9.9997 V / LSB = 32767.017 → the top code.
  expect_sample(quantise(9.9997, adc), 32767, 10.0 - kLsb, false);
  // 12 bit, ±5 V: 1 V / (10/4096) = 409.6 → 410 codes = 1.0009765625 V.
  expect_sample(quantise(1.0, AdcParams{12, 5.0}), 410, 1.0009765625, false);
}

TEST(Adc, CodeEdgesLieHalfAnLsbFromEachCode) {
  const AdcParams adc;
  expect_sample(quantise(0.49 * kLsb, adc), 0, 0.0, false);
  expect_sample(quantise(0.5 * kLsb, adc), 1, kLsb, false);  // an edge belongs to the upper code
  expect_sample(quantise(-0.5 * kLsb, adc), 0, 0.0, false);
  expect_sample(quantise(-0.51 * kLsb, adc), -1, -kLsb, false);
  expect_sample(quantise(1.5 * kLsb, adc), 2, 2 * kLsb, false);
  expect_sample(quantise(-1.5 * kLsb, adc), -1, -kLsb, false);
}

TEST(Adc, RangeEdges) {
  const AdcParams adc;
  // −range is the bottom code exactly; the bottom code still covers ½ LSB below it.
  expect_sample(quantise(-10.0, adc), -32768, -10.0, false);
  expect_sample(quantise(-10.0 - 0.5 * kLsb, adc), -32768, -10.0, false);
  expect_sample(quantise(-10.0 - 0.51 * kLsb, adc), -32768, -10.0, true);
  // +range is not a code (the top code is range − 1 LSB): +range saturates, and so does
  // everything from range − ½ LSB up.
  expect_sample(quantise(10.0, adc), 32767, 10.0 - kLsb, true);
  expect_sample(quantise(10.0 - 0.5 * kLsb, adc), 32767, 10.0 - kLsb, true);
  expect_sample(quantise(10.0 - 0.51 * kLsb, adc), 32767, 10.0 - kLsb, false);
}

TEST(Adc, SaturatesBothSides) {
  const AdcParams adc;
  expect_sample(quantise(12.0, adc), 32767, 10.0 - kLsb, true);
  expect_sample(quantise(-12.0, adc), -32768, -10.0, true);
  expect_sample(quantise(1e300, adc), 32767, 10.0 - kLsb, true);  // no overflowing cast
  expect_sample(quantise(-1e300, adc), -32768, -10.0, true);
  const double inf = std::numeric_limits<double>::infinity();
  expect_sample(quantise(inf, adc), 32767, 10.0 - kLsb, true);
  expect_sample(quantise(-inf, adc), -32768, -10.0, true);
  expect_sample(quantise(std::numeric_limits<double>::quiet_NaN(), adc), 0, 0.0, true);
  // The widest converter saturates without overflowing int32.
  const AdcParams widest{32, 10.0};
  EXPECT_EQ(quantise(11.0, widest).code, std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(quantise(-11.0, widest).code, std::numeric_limits<std::int32_t>::min());
  EXPECT_TRUE(quantise(11.0, widest).saturated);
}

TEST(Adc, ErrorWithinHalfLsbUnlessSaturated) {
  // A deterministic sweep across and beyond the span, with a step incommensurate with the LSB.
  const AdcParams adc;
  int inside = 0, outside = 0;
  for (double v = -10.01; v <= 10.01; v += 0.000123456789) {
    const AdcSample s = quantise(v, adc);
    const double error = std::abs(s.volts - v);
    if (s.saturated) {
      ++outside;
      EXPECT_GE(error, 0.5 * kLsb) << v;
    } else {
      ++inside;
      EXPECT_LE(error, 0.5 * kLsb * (1 + 1e-9)) << v;
    }
    EXPECT_GE(s.code, adc.min_code());
    EXPECT_LE(s.code, adc.max_code());
  }
  EXPECT_GT(inside, 100000);
  EXPECT_GT(outside, 100);
}

void expect_rejected(const AdcParams& adc, const std::string& field) {
  try {
    adc.validate();
    ADD_FAILURE() << "accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Adc, ValidateRejectsBadValues) {
  EXPECT_NO_THROW(AdcParams{}.validate());
  EXPECT_NO_THROW((AdcParams{1, 1.0}.validate()));
  EXPECT_NO_THROW((AdcParams{32, 1.0}.validate()));
  expect_rejected(AdcParams{0, 10.0}, "bits");
  expect_rejected(AdcParams{33, 10.0}, "bits");
  expect_rejected(AdcParams{-16, 10.0}, "bits");
  expect_rejected(AdcParams{16, 0.0}, "range_v");
  expect_rejected(AdcParams{16, -10.0}, "range_v");
  expect_rejected(AdcParams{16, std::numeric_limits<double>::quiet_NaN()}, "range_v");
  expect_rejected(AdcParams{16, std::numeric_limits<double>::infinity()}, "range_v");
}

}  // namespace
}  // namespace ipamacs::model
