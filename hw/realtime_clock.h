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
//
// WallClock is the clock of a rig that runs in real time but has simulated parts behind it
// (HardwareRig, LoopbackRig): each wait_until(t) sleeps to t on its RealTimeClock, then
// advances a follower clock (the simulated parts' own time) to t and calls an after-wait hook,
// so the simulated parts catch up with wall time once a period. now_s(), overruns(), latency()
// and missed_streak() are the real-time clock's. The follower's and the hook's exceptions
// propagate (as the rigs' previous per-rig clocks let them).
//
//   WallClock clock;
//   clock.set_follower(sim.handles().clock);   // then clock.wait_until(t) in the loop

#include <functional>
#include <utility>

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

class WallClock final : public Clock {
 public:
  /// The clock advanced to t after each wall-clock wait (not owned; nullptr: none).
  void set_follower(Clock* follower) { follower_ = follower; }
  /// Called after the follower has caught up, once per wait (empty: none). Set it before the
  /// loop: assigning may allocate, calling does not.
  void set_after_wait(std::function<void()> hook) { after_wait_ = std::move(hook); }
  Clock* follower() const { return follower_; }
  /// The wall clock itself, for parts that need wall time without the catching up.
  RealTimeClock& real_time() { return rt_; }

  double now_s() override { return rt_.now_s(); }
  void wait_until(double t_s) override {
    rt_.wait_until(t_s);
    if (follower_) follower_->wait_until(t_s);
    if (after_wait_) after_wait_();
  }
  long overruns() const override { return rt_.overruns(); }
  LatencyStats latency() const override { return rt_.latency(); }
  long missed_streak() const override { return rt_.missed_streak(); }

 private:
  RealTimeClock rt_;
  Clock* follower_ = nullptr;
  std::function<void()> after_wait_;
};

}  // namespace ipamacs::hw
