#include "model/command_path.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace ipamacs::model {
namespace {

constexpr double kCycle = 409.6e-6;

// With L = J = 0 a command acts at the first cycle start at or after it; one on a cycle start
// acts there.
TEST(CommandPath, WithoutLatencyACommandActsAtTheNextCycleStart) {
  CommandPath p({0.0, 0.0, kCycle, 1});
  EXPECT_TRUE(p.immediate());
  EXPECT_DOUBLE_EQ(p.schedule(0.0), 0.0);
  EXPECT_NEAR(p.schedule(0.02), 49 * kCycle, 1e-15);  // 0.02 / 409.6 µs = 48.83
  EXPECT_NEAR(p.schedule(49 * kCycle), 49 * kCycle, 1e-15);
}

// Constant latency: ⌈(t + L)/T_c⌉·T_c, hand-computed: 0.1 + 0.003 = 0.103 s = 251.46 cycles.
TEST(CommandPath, ConstantLatencyShiftsToTheCycleAfterArrival) {
  CommandPath p({0.003, 0.0, kCycle, 1});
  EXPECT_FALSE(p.immediate());
  EXPECT_NEAR(p.schedule(0.1), 252 * kCycle, 1e-15);
}

// Jitter: every effect time within [t + L, t + L + J + T_c), the same sequence for the same
// seed, another for another, and commands never overtake each other.
TEST(CommandPath, JitterIsBoundedSeededAndInOrder) {
  CommandPath a({0.002, 0.004, kCycle, 42}), b({0.002, 0.004, kCycle, 42}),
      c({0.002, 0.004, kCycle, 43});
  double last = -1;
  int differ = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 1e-3;  // 1 kHz: commands closer than the jitter, so order matters
    const double ta = a.schedule(t), tb = b.schedule(t), tc = c.schedule(t);
    EXPECT_EQ(ta, tb);
    differ += ta != tc;
    EXPECT_GE(ta, t + 0.002 - 1e-12);
    EXPECT_GE(ta, last);
    last = ta;
  }
  EXPECT_GT(differ, 100);
  // The bound without queueing: one command alone.
  for (int k = 0; k < 200; ++k) {
    CommandPath one({0.002, 0.004, kCycle, static_cast<std::uint64_t>(k)});
    const double t = one.schedule(1.0);
    EXPECT_LT(t, 1.0 + 0.006 + kCycle);
  }
}

// The camera start's hold: commands issued before the hold's end act at it (or the cycle
// start after it), exempt ones and later ones do not wait.
TEST(CommandPath, HoldDelaysCommandsIssuedBeforeItsEnd) {
  CommandPath p({0.0, 0.0, kCycle, 1});
  p.hold_until(1.032);
  EXPECT_NEAR(p.schedule(1.0), std::ceil(1.032 / kCycle - 1e-9) * kCycle, 1e-15);
  EXPECT_NEAR(p.schedule(1.0, /*exempt=*/true), std::ceil(1.0 / kCycle - 1e-9) * kCycle, 1e-15);
  EXPECT_NEAR(p.schedule(1.04), std::ceil(1.04 / kCycle - 1e-9) * kCycle, 1e-15);
  p.clear_hold();
  EXPECT_TRUE(p.immediate());
}

TEST(CommandPath, BadParametersAreRefused) {
  EXPECT_THROW(CommandPath({-1e-3, 0, kCycle, 1}), std::invalid_argument);
  EXPECT_THROW(CommandPath({0, NAN, kCycle, 1}), std::invalid_argument);
  EXPECT_THROW(CommandPath({0, 0, 0, 1}), std::invalid_argument);
  CommandPath p({0, 0, kCycle, 1});
  EXPECT_THROW(p.schedule(INFINITY), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
