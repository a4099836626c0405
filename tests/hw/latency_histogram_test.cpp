// Wake-up lateness statistics, the real-time setup, and the loopback rig's clock.
#include "hw/latency_histogram.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <cmath>

#include "hw/loopback_rig.h"
#include "hw/realtime_setup.h"

namespace ipamacs::hw {
namespace {

TEST(LatencyHistogram, PercentilesOfKnownSamples) {
  LatencyHistogram h;
  // 1000 samples: 10 µs … 1000 µs in 1 µs steps, then one of 5 ms.
  for (int k = 1; k <= 1000; ++k) h.record(k * 1e-6 + 0.3e-6);
  h.record(5e-3);
  const LatencyStats s = h.stats();
  EXPECT_EQ(s.samples, 1001);
  EXPECT_NEAR(s.median_s, 501.5e-6, 1e-6);  // rank 501
  EXPECT_NEAR(s.p99_s, 991.5e-6, 1e-6);     // rank 991
  EXPECT_NEAR(s.p999_s, 1000.5e-6, 1e-6);   // rank 1000
  EXPECT_DOUBLE_EQ(s.max_s, 5e-3);
  EXPECT_EQ(s.missed, 0);
  EXPECT_NEAR(s.mean_s, (500.5e-3 + 0.3e-3 + 5e-3) / 1001, 1e-12);
}

TEST(LatencyHistogram, MissedDeadlinesAndTheirLongestRun) {
  LatencyHistogram h;
  h.record(1e-6);
  h.record_missed(2e-3);
  h.record_missed(1e-3);
  h.record_missed(1e-3);
  EXPECT_EQ(h.current_streak(), 3);
  h.record(1e-6);
  h.record_missed(1e-3);
  EXPECT_EQ(h.current_streak(), 1);
  const LatencyStats s = h.stats();
  EXPECT_EQ(s.missed, 4);
  EXPECT_EQ(s.longest_streak, 3);
  EXPECT_NE(s.text().find("4 missed deadlines"), std::string::npos) << s.text();
  h.clear();
  EXPECT_EQ(h.stats().samples, 0);
  // Beyond 100 ms: the last bin, exact maximum.
  h.record(2.0);
  EXPECT_DOUBLE_EQ(h.stats().max_s, 2.0);
  EXPECT_DOUBLE_EQ(h.stats().median_s, 2.0);
}

// Either the scheduler grants SCHED_FIFO or the setup says plainly that it did not;
// the previous policy comes back afterwards.
TEST(RealtimeSetup, FallsBackWithAWarningAndRestoresThePolicy) {
  int before = 0;
  sched_param p{};
  pthread_getschedparam(pthread_self(), &before, &p);
  {
    const RealtimeSetup rt(10);
    if (!rt.fifo()) {
      ASSERT_FALSE(rt.warnings().empty());
      EXPECT_NE(rt.warnings()[0].find("normal scheduling"), std::string::npos);
    }
    EXPECT_NE(rt.text().find(rt.fifo() ? "SCHED_FIFO 10" : "normal scheduling"), std::string::npos);
  }
  int after = 0;
  pthread_getschedparam(pthread_self(), &after, &p);
  EXPECT_EQ(after, before);
  const RealtimeSetup none(0);
  EXPECT_TRUE(none.warnings().empty());
  EXPECT_FALSE(none.fifo());
}

// The loopback rig's clock is wall time: its devices follow it, and its wake-ups are
// recorded.
TEST(LoopbackRig, DevicesFollowWallTime) {
  LoopbackRig rig;
  RigHandles h = rig.handles();
  EXPECT_TRUE(rig.real_time());
  // The ideal devices are advanced to each deadline (not to whenever the wake-up came), from
  // time 0 at the rig's construction: after the last deadline t_end they have run t_end,
  // however long this machine took to get to t0 (a loaded or instrumented one: tens of ms).
  h.axes[0]->set_velocity(2.0, 1e9, 1e9);  // at device time 0: no wait has advanced them
  const double t0 = h.clock->now_s();
  for (int n = 1; n <= 20; ++n) h.clock->wait_until(t0 + n * 0.005);
  const double t_end = t0 + 20 * 0.005;
  EXPECT_NEAR(h.axes[0]->position_mm(), 2.0 * t_end, 1e-9);
  VoltageSample buf[512];
  const std::size_t got = h.force->read(buf, 512);
  EXPECT_NEAR(static_cast<double>(got), 1000.0 * t_end, 1.0);  // 1 kHz up to t_end
  const LatencyStats s = h.clock->latency();
  EXPECT_EQ(s.samples, 20);
  EXPECT_TRUE(std::isfinite(s.max_s));
}

}  // namespace
}  // namespace ipamacs::hw
