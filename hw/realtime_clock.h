#pragma once
// Monotonic clock with absolute-deadline sleeps for hardware runs: now_s() is
// CLOCK_MONOTONIC relative to construction; wait_until() sleeps with
// clock_nanosleep(TIMER_ABSTIME), so periods do not accumulate drift, and counts a
// deadline that had already passed as an overrun. Every wake-up's lateness (actual
// wake-up − deadline) goes into a preallocated histogram (latency()); nothing in
// wait_until() allocates.
//
//   RealTimeClock clock;
//   for (int n = 1; n <= 50; ++n) clock.wait_until(n * 0.02);   // 50 Hz

#include "hw/interfaces.h"

namespace ipamacs::hw {

class RealTimeClock final : public Clock {
 public:
  RealTimeClock();
  double now_s() override;
  void wait_until(double t_s) override;
  long overruns() const override { return overruns_; }
  LatencyStats latency() const override { return histogram_.stats(); }
  long missed_streak() const override { return histogram_.current_streak(); }

 private:
  double origin_s_;
  long overruns_ = 0;
  LatencyHistogram histogram_;
};

}  // namespace ipamacs::hw
