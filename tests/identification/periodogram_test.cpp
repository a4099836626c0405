// The dominant frequency of a sampled sine: one period and many, against the sine's own
// frequency, and the inputs that have none.
#include "identification/periodogram.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "identification/motor_fit.h"

namespace ipamacs::identification {
namespace {

TEST(Periodogram, FrequencyOfOnePeriodAndOfManyIsTheSine) {
  SineLog log;
  for (int n = 0; n <= 10000; ++n) {
    log.time_s.push_back(n * 1e-3);
    log.voltage_v.push_back(2.0 * std::sin(2 * M_PI * 0.1 * n * 1e-3) + 0.3);
    log.position_mm.push_back(0.0);
  }
  EXPECT_NEAR(dominant_frequency_hz(log.time_s, log.voltage_v), 0.1, 1e-5);
  for (int n = 0; n <= 10000; ++n) log.voltage_v[n] = std::cos(2 * M_PI * 7.3 * n * 1e-3);
  EXPECT_NEAR(dominant_frequency_hz(log.time_s, log.voltage_v), 7.3, 1e-4);
}

TEST(Periodogram, NoFrequencyWithoutASignal) {
  // Fewer than 8 samples, or a constant (nothing above DC once the mean is removed): 0.
  EXPECT_EQ(dominant_frequency_hz({0, 1, 2, 3, 4, 5, 6}, {0, 1, 0, -1, 0, 1, 0}), 0.0);
  std::vector<double> t, u;
  for (int n = 0; n < 100; ++n) {
    t.push_back(n * 1e-3);
    u.push_back(1.5);
  }
  EXPECT_EQ(dominant_frequency_hz(t, u), 0.0);
}

}  // namespace
}  // namespace ipamacs::identification
