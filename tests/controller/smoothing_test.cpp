#include "controller/smoothing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace ipamacs::controller {
namespace {

constexpr double kT = 0.02;  // s, 50 Hz

TEST(ForceSmoother, MeanOfOddEvenAndSingleSample) {
  ForceSmoother s(SmoothingKind::kMean, kT, 0);
  const double odd[] = {1.0, 2.0, 4.0, 8.0, 10.0};  // 25/5
  EXPECT_DOUBLE_EQ(s.update(odd, 5), 5.0);
  const double even[] = {-1.0, 0.5, 2.0, 3.5};  // 5/4
  EXPECT_DOUBLE_EQ(s.update(even, 4), 1.25);
  const double one[] = {-0.7};
  EXPECT_DOUBLE_EQ(s.update(one, 1), -0.7);
}

TEST(ForceSmoother, MedianOfOddEvenAndSingleSample) {
  ForceSmoother s(SmoothingKind::kMedian, kT, 0);
  const double odd[] = {5.0, 1.0, 4.0, 2.0, 3.0};  // sorted 1 2 [3] 4 5
  EXPECT_DOUBLE_EQ(s.update(odd, 5), 3.0);
  const double even[] = {4.0, 1.0, 3.0, 2.0};  // sorted 1 [2 3] 4
  EXPECT_DOUBLE_EQ(s.update(even, 4), 2.5);
  const double outlier[] = {0.1, 0.2, 50.0, 0.15};  // sorted 0.1 [0.15 0.2] 50: robust
  EXPECT_DOUBLE_EQ(s.update(outlier, 4), 0.175);
  const double ties[] = {2.0, 7.0, 2.0, 2.0, 7.0, 7.0};  // sorted 2 2 [2 7] 7 7
  EXPECT_DOUBLE_EQ(s.update(ties, 6), 4.5);
  const double one[] = {-0.7};
  EXPECT_DOUBLE_EQ(s.update(one, 1), -0.7);
  // The caller's samples are left as they were.
  EXPECT_EQ(odd[0], 5.0);
  EXPECT_EQ(odd[4], 3.0);
}

TEST(ForceSmoother, MedianMatchesSortingOnRandomData) {
  ForceSmoother s(SmoothingKind::kMedian, kT, 0, 64);
  std::vector<double> x(64);
  unsigned state = 12345;
  for (std::size_t n = 1; n <= 64; ++n) {
    for (double& v : x) {
      state = state * 1103515245u + 12345u;  // deterministic LCG
      v = static_cast<double>(state % 1000) / 7.0;
    }
    std::vector<double> sorted(x.begin(), x.begin() + static_cast<long>(n));
    std::sort(sorted.begin(), sorted.end());
    const double expected = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    ASSERT_EQ(s.update(x.data(), n), expected) << n;
  }
}

TEST(ForceSmoother, MoreThanMaxSamplesUsesTheLatest) {
  std::vector<double> x(10);
  std::iota(x.begin(), x.end(), 1.0);  // 1 … 10; the latest 4 are 7 8 9 10
  ForceSmoother median(SmoothingKind::kMedian, kT, 0, 4);
  EXPECT_DOUBLE_EQ(median.update(x.data(), x.size()), 8.5);  // all ten would give 5.5
  ForceSmoother mean(SmoothingKind::kMean, kT, 0, 4);
  EXPECT_DOUBLE_EQ(mean.update(x.data(), x.size()), 8.5);
  ForceSmoother median3(SmoothingKind::kMedian, kT, 0, 3);  // 8 [9] 10
  EXPECT_DOUBLE_EQ(median3.update(x.data(), x.size()), 9.0);
}

TEST(ForceSmoother, UseLastNIsThePublishedTenSampleMean) {
  // 20 samples per 50 Hz period at 1 kHz: 1 … 20. The last 10 (11 … 20) average 15.5; all 20
  // average 10.5.
  std::vector<double> x(20);
  std::iota(x.begin(), x.end(), 1.0);
  ForceSmoother last10(SmoothingKind::kMean, kT, 0, 1024, 10);
  EXPECT_DOUBLE_EQ(last10.update(x.data(), x.size()), 15.5);
  ForceSmoother all(SmoothingKind::kMean, kT, 0, 1024, 0);
  EXPECT_DOUBLE_EQ(all.update(x.data(), x.size()), 10.5);
  // Fewer samples than N: all of them.
  EXPECT_DOUBLE_EQ(last10.update(x.data(), 4), 2.5);
  // The median honours N too: last 5 of 1 … 20 = 16 … 20.
  ForceSmoother median5(SmoothingKind::kMedian, kT, 0, 1024, 5);
  EXPECT_DOUBLE_EQ(median5.update(x.data(), x.size()), 18.0);
}

TEST(ForceSmoother, NoSamplesKeepsThePreviousValue) {
  ForceSmoother s(SmoothingKind::kMedian, kT, 0);
  EXPECT_FALSE(s.has_value());
  EXPECT_EQ(s.update(nullptr, 0), 0.0);  // nothing yet
  const double x[] = {3.0, 1.0, 2.0};
  EXPECT_DOUBLE_EQ(s.update(x, 3), 2.0);
  EXPECT_TRUE(s.has_value());
  EXPECT_DOUBLE_EQ(s.update(x, 0), 2.0);
  s.reset();
  EXPECT_FALSE(s.has_value());
  EXPECT_EQ(s.update(x, 0), 0.0);
}

TEST(ForceSmoother, LowPassAlphaAndStepResponseMatchTheClosedForm) {
  // α = T/(1/(2π·f_c) + T) = 0.02/(0.0159155 + 0.02) = 0.5568627 at T = 20 ms, f_c = 10 Hz.
  ForceSmoother s(SmoothingKind::kLowPass, kT, 10.0);
  const double alpha = 0.02 / (1 / (2 * M_PI * 10.0) + 0.02);
  EXPECT_DOUBLE_EQ(s.alpha(), alpha);
  EXPECT_NEAR(s.alpha(), 0.5568627, 1e-7);
  // Start at 0 (the filter starts at its first input), then a unit step, fed as two samples per
  // period whose mean is 1: U_lpₙ = 1 − (1 − α)ⁿ.
  const double zero[] = {0.0, 0.0};
  EXPECT_EQ(s.update(zero, 2), 0.0);
  const double step[] = {0.5, 1.5};
  for (int n = 1; n <= 20; ++n) {
    EXPECT_NEAR(s.update(step, 2), 1 - std::pow(1 - alpha, n), 1e-14) << n;
  }
  // Hand values of the first periods: 0.5568627, 0.8036294, 0.9129808.
  ForceSmoother h(SmoothingKind::kLowPass, kT, 10.0);
  h.update(zero, 2);
  EXPECT_NEAR(h.update(step, 2), 0.5568627, 1e-7);
  EXPECT_NEAR(h.update(step, 2), 0.8036294, 1e-7);
  EXPECT_NEAR(h.update(step, 2), 0.9129808, 1e-7);
  // A period without samples holds the state: the next step continues from it.
  EXPECT_NEAR(h.update(step, 0), 0.9129808, 1e-7);
  EXPECT_NEAR(h.update(step, 2), 1 - std::pow(1 - alpha, 4), 1e-14);
}

TEST(ForceSmoother, LowPassStartsAtItsFirstInput) {
  ForceSmoother s(SmoothingKind::kLowPass, kT, 10.0);
  const double x[] = {2.0, 4.0};
  EXPECT_DOUBLE_EQ(s.update(x, 2), 3.0);  // no transient from 0
  EXPECT_DOUBLE_EQ(s.update(x, 2), 3.0);
  s.reset();
  const double y[] = {-1.0};
  EXPECT_DOUBLE_EQ(s.update(y, 1), -1.0);
}

TEST(ForceSmoother, ASeedIsWhatAnEmptyPeriodRepeatsAndWhereTheLowPassStarts) {
  for (SmoothingKind kind : {SmoothingKind::kMean, SmoothingKind::kMedian}) {
    ForceSmoother s(kind, kT, 10.0);
    s.seed(0.25);
    EXPECT_DOUBLE_EQ(s.update(nullptr, 0), 0.25);
    const double x[] = {1.0};
    EXPECT_DOUBLE_EQ(s.update(x, 1), 1.0);  // the window alone, as before
  }
  ForceSmoother lp(SmoothingKind::kLowPass, kT, 10.0);
  lp.seed(1.0);
  const double zero[] = {0.0};
  EXPECT_DOUBLE_EQ(lp.update(zero, 1), 1.0 - lp.alpha());  // y = α·0 + (1 − α)·1
}

TEST(ForceSmoother, NonFiniteSampleGivesNaN) {
  const double bad[] = {1.0, NAN, 2.0};
  for (SmoothingKind kind :
       {SmoothingKind::kMean, SmoothingKind::kMedian, SmoothingKind::kLowPass}) {
    ForceSmoother s(kind, kT, 10.0);
    EXPECT_TRUE(std::isnan(s.update(bad, 3))) << smoothing_kind_name(kind);
  }
  // Outside the window it does not matter.
  ForceSmoother last1(SmoothingKind::kMedian, kT, 0, 1024, 1);
  EXPECT_DOUBLE_EQ(last1.update(bad, 3), 2.0);
}

TEST(ForceSmoother, ParsesKindNames) {
  EXPECT_EQ(parse_smoothing_kind("mean"), SmoothingKind::kMean);
  EXPECT_EQ(parse_smoothing_kind("median"), SmoothingKind::kMedian);
  EXPECT_EQ(parse_smoothing_kind("lowpass"), SmoothingKind::kLowPass);
  for (SmoothingKind kind :
       {SmoothingKind::kMean, SmoothingKind::kMedian, SmoothingKind::kLowPass}) {
    EXPECT_EQ(parse_smoothing_kind(smoothing_kind_name(kind)), kind);
  }
  try {
    parse_smoothing_kind("low-pass");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'low-pass'"), std::string::npos);
  }
}

TEST(ForceSmoother, BadConstructionThrowsNamingTheField) {
  auto message_of = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message_of([] { ForceSmoother(SmoothingKind::kMean, 0.0, 0); }).find("period_s"),
            std::string::npos);
  EXPECT_NE(message_of([] { ForceSmoother(SmoothingKind::kLowPass, kT, 0); }).find("cutoff_hz"),
            std::string::npos);
  EXPECT_NE(message_of([] { ForceSmoother(SmoothingKind::kLowPass, kT, NAN); }).find("cutoff_hz"),
            std::string::npos);
  EXPECT_NE(message_of([] { ForceSmoother(SmoothingKind::kMedian, kT, 0, 0); }).find("max_samples"),
            std::string::npos);
  EXPECT_NO_THROW(ForceSmoother(SmoothingKind::kMedian, kT, 0));  // cut-off unused
}

}  // namespace
}  // namespace ipamacs::controller

namespace ipamacs::controller {
namespace {

// Across periods: with one sample per period (1 kHz) the window is the newest N of them; with
// N or more per period (50 Hz) it is the period's own last N, bit for bit the plain smoother.
TEST(ForceSmoother, AcrossPeriodsTheWindowIsTheNewestSamples) {
  ForceSmoother across(SmoothingKind::kMean, 0.001, 0, 16, 4, true);
  ForceSmoother plain(SmoothingKind::kMean, 0.001, 0, 16, 4);
  const double samples[] = {1, 2, 3, 4, 5, 6};
  const double expected[] = {1, 1.5, 2, 2.5, 3.5, 4.5};  // the mean of the newest ≤ 4
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(across.update(&samples[i], 1), expected[i]) << i;
    EXPECT_DOUBLE_EQ(plain.update(&samples[i], 1), samples[i]) << i;
  }
  // Two samples a period: 7, 8 join 5, 6 → 6.5; the median of 8, 9, 10 and 7 → 8.5.
  const double two[] = {7, 8};
  EXPECT_DOUBLE_EQ(across.update(two, 2), 6.5);
  ForceSmoother median(SmoothingKind::kMedian, 0.001, 0, 16, 4, true);
  const double m[] = {10, 7, 9, 8};
  for (double x : m) median.update(&x, 1);
  EXPECT_DOUBLE_EQ(median.value(), 8.5);
  // A whole window in one period: the period's own last 4, as without it.
  ForceSmoother a(SmoothingKind::kMean, 0.02, 0, 64, 4, true);
  ForceSmoother b(SmoothingKind::kMean, 0.02, 0, 64, 4);
  const double period[] = {0.1, 0.7, 0.3, 0.9, 0.2, 0.4, 0.8};
  EXPECT_EQ(a.update(period, 7), b.update(period, 7));
  // ... and the next short period continues from those.
  const double one = 1.0;
  EXPECT_DOUBLE_EQ(a.update(&one, 1), (0.4 + 0.8 + 0.2 + 1.0) / 4);
  // After reset() the history is gone; a window of 0 cannot span periods.
  a.reset();
  EXPECT_DOUBLE_EQ(a.update(&one, 1), 1.0);
  EXPECT_THROW(ForceSmoother(SmoothingKind::kMean, 0.02, 0, 64, 0, true), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::controller
