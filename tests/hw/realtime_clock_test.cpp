// The real-time clock for hardware runs: absolute deadlines, overruns counted.
#include "hw/realtime_clock.h"

#include <gtest/gtest.h>

namespace ipamacs::hw {
namespace {

TEST(RealTimeClock, SleepsToAbsoluteDeadlinesWithoutDrift) {
  RealTimeClock clock;
  const double start = clock.now_s();
  EXPECT_GE(start, 0.0);
  EXPECT_LT(start, 0.1);
  // 20 periods of 5 ms: the end is at 100 ms after the first deadline base, not 20 ×
  // (5 ms + wake-up latency) — absolute deadlines do not accumulate lateness.
  for (int n = 1; n <= 20; ++n) clock.wait_until(start + n * 0.005);
  const double end = clock.now_s();
  EXPECT_GE(end, start + 0.100);
  EXPECT_LT(end, start + 0.100 + 0.050);  // generous: a loaded CI machine
}

TEST(RealTimeClock, CountsDeadlinesAlreadyPassedAsOverruns) {
  RealTimeClock clock;
  clock.wait_until(0.01);
  EXPECT_EQ(clock.overruns(), 0);
  clock.wait_until(0.0);  // in the past
  clock.wait_until(0.005);
  EXPECT_EQ(clock.overruns(), 2);
}

}  // namespace
}  // namespace ipamacs::hw
