// The real-time clock for hardware runs: absolute deadlines, overruns counted.
#include "hw/realtime_clock.h"

#include <gtest/gtest.h>

#include <vector>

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
  // Past the last deadline by that wake-up's lateness only (which the clock recorded), not
  // by the sum of all 20: a relative sleep would add them up. The one allowance is the
  // now_s() call right after the wake-up: a thread that has just woken runs for at least the
  // scheduler's minimum granularity (CFS: 0.75 ms × (1 + log2 CPUs) ≤ 3 ms) before it can be
  // preempted, so 3 ms covers it on a loaded machine too.
  EXPECT_LE(end, start + 0.100 + clock.latency().max_s + 0.003)
      << "max wake-up lateness " << clock.latency().max_s << " s";
}

TEST(RealTimeClock, CountsDeadlinesAlreadyPassedAsOverruns) {
  RealTimeClock clock;
  clock.wait_until(clock.now_s() + 0.05);  // ahead of now by far more than one call takes
  EXPECT_EQ(clock.overruns(), 0);
  clock.wait_until(0.0);  // in the past
  clock.wait_until(0.005);
  EXPECT_EQ(clock.overruns(), 2);
}

// A follower that records where it was sent.
struct RecordingClock final : Clock {
  double t = -1;
  int waits = 0;
  double now_s() override { return t; }
  void wait_until(double t_s) override {
    t = t_s;
    ++waits;
  }
};

TEST(WallClock, AdvancesTheFollowerAndThenCallsTheHookAfterEachWallWait) {
  WallClock clock;
  RecordingClock sim;
  std::vector<double> seen;  // the follower's time when the hook ran
  clock.set_follower(&sim);
  clock.set_after_wait([&] { seen.push_back(sim.t); });
  EXPECT_EQ(clock.follower(), &sim);
  const double start = clock.now_s();
  clock.wait_until(start + 0.002);
  clock.wait_until(start + 0.004);
  EXPECT_EQ(sim.waits, 2);
  EXPECT_EQ(sim.t, start + 0.004);  // exactly the deadline passed, not the wall time of waking
  EXPECT_EQ(seen, (std::vector<double>{start + 0.002, start + 0.004}));
  EXPECT_GE(clock.now_s(), start + 0.004);  // the wall clock really slept
  const long before = clock.overruns();
  clock.wait_until(0.0);  // in the past: an overrun of the wall clock
  EXPECT_EQ(clock.overruns(), before + 1);
  EXPECT_EQ(clock.overruns(), clock.real_time().overruns());
  EXPECT_EQ(sim.waits, 3);  // the follower is still told
}

TEST(WallClock, WithoutFollowerOrHookIsTheRealTimeClock) {
  WallClock clock;
  EXPECT_EQ(clock.follower(), nullptr);
  const double start = clock.now_s();
  clock.wait_until(start + 0.002);
  EXPECT_GE(clock.now_s(), start + 0.002);
  EXPECT_EQ(clock.overruns(), clock.real_time().overruns());
}

}  // namespace
}  // namespace ipamacs::hw
