#include "pmd/trajectory_generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <stdexcept>

#include "pmd/units.h"

namespace ipamacs::pmd {
namespace {

constexpr Fixed16 kOne = kFixedOne;  // 1 count/cycle (or /cycle²) in Fixed16

struct Limits {
  Fixed16 vmax, accel, decel;
};

struct RunStats {
  int cycles = 0;          // steps until motion_complete()
  Fixed16 peak_speed = 0;  // max |v|
  int cycles_at_vmax = 0;  // steps with |v| == vmax
  bool reversed = false;   // velocity changed sign
};

// Checks the invariants of one step from (p0, v0): the position integrates the new velocity, the
// reported acceleration is the velocity change, and the change respects the rate limits: at most
// accel while |v| grows in one direction, at most decel while slowing or crossing zero.
testing::AssertionResult check_step(const TrajectoryGenerator& tg, Fixed16 p0, Fixed16 v0,
                                    Fixed16 accel, Fixed16 decel) {
  const Fixed16 v = tg.velocity();
  if (tg.position_fixed() - p0 != v) {
    return testing::AssertionFailure()
           << "position moved " << tg.position_fixed() - p0 << " but v = " << v;
  }
  if (tg.acceleration() != v - v0) {
    return testing::AssertionFailure()
           << "acceleration " << tg.acceleration() << " != Δv " << v - v0;
  }
  const bool speeding_up = (v0 == 0 || (v0 > 0) == (v > 0)) && std::abs(v) > std::abs(v0);
  const Fixed16 limit = speeding_up ? accel : decel;
  if (std::abs(v - v0) > limit) {
    return testing::AssertionFailure()
           << "Δv = " << v - v0 << " exceeds " << (speeding_up ? "accel " : "decel ") << limit;
  }
  return testing::AssertionSuccess();
}

// Steps a trapezoidal move to completion, checking every step; also checks that |v| ≤ vmax and,
// unless overshoot_allowed, that the position never passes the target.
testing::AssertionResult run_move(TrajectoryGenerator& tg, std::int64_t target, const Limits& l,
                                  RunStats* stats, bool overshoot_allowed = false,
                                  int max_cycles = 200000) {
  const Fixed16 target_fixed = target * kOne;
  const bool from_below = tg.position_fixed() < target_fixed;
  RunStats s;
  while (!tg.motion_complete()) {
    if (s.cycles == max_cycles) return testing::AssertionFailure() << "no completion";
    const Fixed16 p0 = tg.position_fixed(), v0 = tg.velocity();
    tg.step();
    ++s.cycles;
    const Fixed16 v = tg.velocity();
    if (auto r = check_step(tg, p0, v0, l.accel, l.decel); !r) return r << " at cycle " << s.cycles;
    if (std::abs(v) > l.vmax) return testing::AssertionFailure() << "|v| = " << v << " > vmax";
    if (!overshoot_allowed && tg.position_fixed() != target_fixed &&
        (tg.position_fixed() < target_fixed) != from_below) {
      return testing::AssertionFailure() << "passed the target at cycle " << s.cycles;
    }
    s.peak_speed = std::max(s.peak_speed, std::abs(v));
    s.cycles_at_vmax += std::abs(v) == l.vmax;
    s.reversed |= (v0 > 0 && v < 0) || (v0 < 0 && v > 0);
  }
  if (tg.position_fixed() != target_fixed || tg.position_counts() != target) {
    return testing::AssertionFailure()
           << "ended at " << tg.position_fixed() << ", target " << target_fixed;
  }
  for (int i = 0; i < 5; ++i) {  // stays put: no creeping
    tg.step();
    if (tg.position_fixed() != target_fixed || tg.velocity() != 0 || !tg.motion_complete()) {
      return testing::AssertionFailure() << "moved after completion";
    }
  }
  if (stats) *stats = s;
  return testing::AssertionSuccess();
}

// Continuous-time trapezoid duration in cycles: D/v + v/(2a) + v/(2d) (units counts, cycles).
double closed_form_cycles(double distance_counts, const Limits& l) {
  const double v = double(l.vmax) / kOne, a = double(l.accel) / kOne, d = double(l.decel) / kOne;
  return distance_counts / v + v / (2 * a) + v / (2 * d);
}

TEST(PmdUnitsTest, ReferenceRigConversions) {
  const PmdUnits u;
  // 15 mm/s · 8000 counts/mm · 409.6 µs = 49.152 counts/cycle; ·65536 = 3221225.47 → 3221225.
  EXPECT_EQ(velocity_to_fixed(15.0, u), 3221225);
  EXPECT_NEAR(fixed_to_velocity(3221225, u), 15.0, 1.0 / kOne / (8000 * 409.6e-6));
  // 1000 mm/s² · 8000 · (409.6 µs)² = 1.34217728 counts/cycle²; ·65536 = 87960.93 → 87961.
  EXPECT_EQ(accel_to_fixed(1000.0, u), 87961);
  EXPECT_NEAR(fixed_to_accel(87961, u), 1000.0, 1e-3);
  EXPECT_EQ(velocity_to_fixed(-15.0, u), -3221225);
  EXPECT_EQ(mm_to_counts(1.0, u), 8000);
  EXPECT_EQ(mm_to_counts(-12.5, u), -100000);
  EXPECT_EQ(mm_to_counts(0.49 / 8000, u), 0);  // rounds to nearest
  EXPECT_EQ(mm_to_counts(0.51 / 8000, u), 1);
  EXPECT_DOUBLE_EQ(counts_to_mm(1, u), 0.125e-3);
}

TEST(TrajectoryGeneratorTest, StartsAtRest) {
  TrajectoryGenerator tg(-1234);
  EXPECT_EQ(tg.position_counts(), -1234);
  EXPECT_EQ(tg.position_fixed(), -1234 * kOne);
  EXPECT_EQ(tg.mode(), ProfileMode::kTrapezoidal);
  EXPECT_TRUE(tg.motion_complete());
  for (int i = 0; i < 3; ++i) tg.step();
  EXPECT_EQ(tg.position_fixed(), -1234 * kOne);
  EXPECT_EQ(tg.velocity(), 0);
  tg.reset(77);
  EXPECT_EQ(tg.position_counts(), 77);
}

// Many seeded random moves, from 1 count to 200000 counts, both signs, speeds 0.01…50
// counts/cycle, rates 0.001…2 counts/cycle² (capped to ~20000 cycles per move): each lands on
// the target exactly, within the rate and speed limits, without overshoot, and stays there.
TEST(TrajectoryGeneratorTest, RandomMovesLandExactlyWithinLimits) {
  std::mt19937_64 rng(20080607);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::log(lo) + unit(rng) * std::log(hi / lo));
  };
  int cases = 0;
  std::int64_t start = 0;
  TrajectoryGenerator tg(start);
  while (cases < 400) {
    const Limits l{std::llround(log_uniform(0.01, 50) * kOne),
                   std::llround(log_uniform(1e-3, 2) * kOne),
                   std::llround(log_uniform(1e-3, 2) * kOne)};
    std::int64_t distance = cases < 20 ? 1 : std::llround(log_uniform(1, 2e5));
    if (unit(rng) < 0.5) distance = -distance;
    if (closed_form_cycles(std::abs(distance), l) > 20000) continue;
    const std::int64_t target = start + distance;
    tg.move_to(target, l.vmax, l.accel, l.decel);
    ASSERT_TRUE(run_move(tg, target, l, nullptr))
        << "move " << cases << ": " << start << " → " << target << ", vmax " << l.vmax << ", accel "
        << l.accel << ", decel " << l.decel;
    start = target;
    ++cases;
  }
}

TEST(TrajectoryGeneratorTest, OneCountMoves) {
  for (const Limits& l : {Limits{kOne, kOne, kOne}, Limits{40 * kOne, 3 * kOne, kOne / 7},
                          Limits{kOne / 1000, kOne / 50000, 2 * kOne}}) {
    TrajectoryGenerator tg(5);
    tg.move_to(6, l.vmax, l.accel, l.decel);
    ASSERT_TRUE(run_move(tg, 6, l, nullptr));
    tg.move_to(5, l.vmax, l.accel, l.decel);
    ASSERT_TRUE(run_move(tg, 5, l, nullptr));
  }
}

// Too short to reach vmax: the continuous triangle peaks at v* = sqrt(2·D·a·d/(a + d))
// (= sqrt(a·D) for a = d). The discrete profile covers a little more than the continuous one at
// the same speed (≈ v/2 per ramp), so its peak lies in [v* − max(a, d), v*].
TEST(TrajectoryGeneratorTest, ShortMoveIsTriangle) {
  const Limits cases[] = {{50 * kOne, kOne / 10, kOne / 10},
                          {50 * kOne, kOne / 4, kOne / 16},
                          {20 * kOne, 1234, 56789}};
  for (const Limits& l : cases) {
    for (std::int64_t distance : {3, 100, 2000}) {
      const double a = double(l.accel) / kOne, d = double(l.decel) / kOne;
      const double v_star = std::sqrt(2 * distance * a * d / (a + d));
      ASSERT_LT(v_star, double(l.vmax) / kOne);
      TrajectoryGenerator tg(0);
      tg.move_to(-distance, l.vmax, l.accel, l.decel);
      RunStats s;
      ASSERT_TRUE(run_move(tg, -distance, l, &s));
      EXPECT_EQ(s.cycles_at_vmax, 0);
      EXPECT_LE(double(s.peak_speed) / kOne, v_star) << "D = " << distance;
      EXPECT_GE(double(s.peak_speed) / kOne, v_star - std::max(a, d)) << "D = " << distance;
    }
  }
}

// A long move reaches vmax exactly, cruises, and takes the continuous trapezoid time within two
// cycles (one for the whole-cycle ramps, one for the final cycle that brings v to 0).
TEST(TrajectoryGeneratorTest, LongMoveCruisesAtVmaxAndMatchesClosedFormTime) {
  const PmdUnits u;
  const Limits cases[] = {
      {velocity_to_fixed(15.0, u), accel_to_fixed(200.0, u), accel_to_fixed(200.0, u)},
      {velocity_to_fixed(5.0, u), accel_to_fixed(50.0, u), accel_to_fixed(400.0, u)},
      {velocity_to_fixed(0.001, u), accel_to_fixed(0.05, u), accel_to_fixed(0.02, u)},
      {3 * kOne, kOne / 3, kOne / 5}};
  for (const Limits& l : cases) {
    const double ramps = double(l.vmax) / l.accel + double(l.vmax) / l.decel;
    const auto distance = static_cast<std::int64_t>(2.0 * ramps * l.vmax / kOne) + 17;
    TrajectoryGenerator tg(100);
    tg.move_to(100 + distance, l.vmax, l.accel, l.decel);
    RunStats s;
    ASSERT_TRUE(run_move(tg, 100 + distance, l, &s));
    EXPECT_EQ(s.peak_speed, l.vmax);
    EXPECT_GT(s.cycles_at_vmax, ramps);  // the cruise is longer than both ramps together
    EXPECT_NEAR(s.cycles, closed_form_cycles(distance, l), 2.0);
  }
}

// Retargeting mid-move starts from the current position and velocity (the command itself changes
// neither) and ends exactly at the new target; a target behind makes the profile slow at decel,
// reverse and come back.
TEST(TrajectoryGeneratorTest, RetargetMidMoveAheadAndBehind) {
  const Limits l{10 * kOne, kOne / 5, kOne / 3};
  for (std::int64_t new_target : {30000, 12000, 2500, 1500, -4000}) {
    TrajectoryGenerator tg(0);
    tg.move_to(20000, l.vmax, l.accel, l.decel);
    for (int i = 0; i < 200; ++i) tg.step();  // 50 ramp cycles, then cruise: p ≈ 1755
    const Fixed16 p = tg.position_fixed(), v = tg.velocity();
    ASSERT_EQ(v, l.vmax);
    tg.move_to(new_target, l.vmax, l.accel, l.decel);
    EXPECT_EQ(tg.position_fixed(), p);
    EXPECT_EQ(tg.velocity(), v);
    tg.step();
    ASSERT_TRUE(check_step(tg, p, v, l.accel, l.decel));
    RunStats s;
    const bool behind = new_target * kOne < p + 150 * kOne;  // too close to stop short of it
    ASSERT_TRUE(run_move(tg, new_target, l, &s, behind)) << "new target " << new_target;
    EXPECT_EQ(s.reversed, behind) << "new target " << new_target;
  }
}

// Seeded random chains of commands, each interrupting the previous move after a random number of
// cycles, with new limits and a target anywhere (ahead, behind, too close to stop): every step
// keeps the rate limits and |v| ≤ max(new vmax, |v| at the command), and the last move lands
// exactly.
TEST(TrajectoryGeneratorTest, RandomRetargetsKeepLimitsAndLandExactly) {
  std::mt19937_64 rng(4096);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::log(lo) + unit(rng) * std::log(hi / lo));
  };
  TrajectoryGenerator tg(0);
  for (int command = 0; command < 300; ++command) {
    const Limits l{std::llround(log_uniform(0.05, 50) * kOne),
                   std::llround(log_uniform(0.01, 3) * kOne),
                   std::llround(log_uniform(0.01, 3) * kOne)};
    const auto target = std::llround((unit(rng) - 0.5) * 40000);
    const Fixed16 entry_speed = std::abs(tg.velocity());
    tg.move_to(target, l.vmax, l.accel, l.decel);
    const int cycles = static_cast<int>(log_uniform(1, 3000));
    for (int i = 0; i < cycles; ++i) {
      const Fixed16 p0 = tg.position_fixed(), v0 = tg.velocity();
      tg.step();
      ASSERT_TRUE(check_step(tg, p0, v0, l.accel, l.decel)) << "command " << command;
      ASSERT_LE(std::abs(tg.velocity()), std::max(l.vmax, entry_speed)) << "command " << command;
    }
    if (command == 299) {
      ASSERT_TRUE(run_move(tg, target, Limits{std::max(l.vmax, entry_speed), l.accel, l.decel},
                           nullptr, true));
    }
  }
}

// Reversal in a trapezoidal move: from +8 counts/cycle, exactly 32 cycles at −decel (1/4) to
// rest, then speeding up towards the target at accel (1 > decel).
TEST(TrajectoryGeneratorTest, TargetBehindReversesAtDecelThenAccel) {
  const Limits l{8 * kOne, kOne, kOne / 4};
  TrajectoryGenerator tg(0);
  tg.move_to(100000, l.vmax, l.accel, l.decel);
  for (int i = 0; i < 20; ++i) tg.step();
  ASSERT_EQ(tg.velocity(), l.vmax);
  tg.move_to(-5000, l.vmax, l.accel, l.decel);
  for (int i = 0; i < 32; ++i) {
    tg.step();
    ASSERT_EQ(tg.acceleration(), -l.decel) << "cycle " << i;
  }
  EXPECT_EQ(tg.velocity(), 0);
  tg.step();
  EXPECT_EQ(tg.velocity(), -l.accel);
  ASSERT_TRUE(run_move(tg, -5000, l, nullptr));
}

TEST(TrajectoryGeneratorTest, RetargetToLowerVelocitySlowsAtDecel) {
  const Limits fast{20 * kOne, kOne, kOne / 2}, slow{5 * kOne, kOne, kOne / 2};
  TrajectoryGenerator tg(0);
  tg.move_to(100000, fast.vmax, fast.accel, fast.decel);
  for (int i = 0; i < 100; ++i) tg.step();
  ASSERT_EQ(tg.velocity(), fast.vmax);
  tg.move_to(100000, slow.vmax, slow.accel, slow.decel);
  for (int i = 0; i < 30; ++i) {  // (20 − 5)/0.5 = 30 cycles down to the new limit
    tg.step();
    EXPECT_EQ(tg.acceleration(), -slow.decel);
  }
  EXPECT_EQ(tg.velocity(), slow.vmax);
  ASSERT_TRUE(run_move(tg, 100000, slow, nullptr));
}

// Contouring from rest to v: ⌈v/a⌉ ramp cycles, then v holds exactly and the position grows by
// exactly v per cycle.
TEST(TrajectoryGeneratorTest, ContouringReachesAndHoldsVelocity) {
  const PmdUnits u;
  const Fixed16 v = velocity_to_fixed(-7.3, u), a = accel_to_fixed(100.0, u);
  TrajectoryGenerator tg(10);
  tg.set_velocity(v, a, 3 * a);
  EXPECT_EQ(tg.mode(), ProfileMode::kVelocityContouring);
  const int ramp_cycles = static_cast<int>((-v + a - 1) / a);
  for (int i = 0; i < ramp_cycles; ++i) {
    EXPECT_FALSE(tg.motion_complete());
    const Fixed16 p0 = tg.position_fixed(), v0 = tg.velocity();
    tg.step();
    ASSERT_TRUE(check_step(tg, p0, v0, a, 3 * a));
  }
  EXPECT_EQ(tg.velocity(), v);
  EXPECT_TRUE(tg.motion_complete());
  const Fixed16 p = tg.position_fixed();
  for (int i = 1; i <= 1000; ++i) tg.step();
  EXPECT_EQ(tg.velocity(), v);
  EXPECT_EQ(tg.acceleration(), 0);
  EXPECT_EQ(tg.position_fixed(), p + 1000 * v);
}

// Reversal in contouring: slows at decel, crosses zero at decel, then speeds up at accel.
TEST(TrajectoryGeneratorTest, ContouringReversal) {
  const Fixed16 a = kOne / 4, d = kOne / 2;
  TrajectoryGenerator tg(0);
  tg.set_velocity(5 * kOne, a, d);
  for (int i = 0; i < 20; ++i) tg.step();
  ASSERT_EQ(tg.velocity(), 5 * kOne);
  tg.set_velocity(-3 * kOne, a, d);
  for (int i = 0; i < 10; ++i) {  // 5 → 0 at 0.5 per cycle
    tg.step();
    EXPECT_EQ(tg.acceleration(), -d);
  }
  EXPECT_EQ(tg.velocity(), 0);
  for (int i = 0; i < 12; ++i) {  // 0 → −3 at 0.25 per cycle
    tg.step();
    EXPECT_EQ(tg.acceleration(), -a);
  }
  EXPECT_EQ(tg.velocity(), -3 * kOne);
  EXPECT_TRUE(tg.motion_complete());

  tg.set_velocity(kOne / 3, a, d);  // crossing zero within one cycle uses decel
  tg.step();
  EXPECT_EQ(tg.velocity(), -3 * kOne + d);
}

TEST(TrajectoryGeneratorTest, StopEndsAtRest) {
  const Fixed16 d = kOne / 8;
  TrajectoryGenerator tg(0);
  tg.move_to(100000, 9 * kOne, kOne / 2, kOne / 2);
  for (int i = 0; i < 100; ++i) tg.step();
  ASSERT_EQ(tg.velocity(), 9 * kOne);
  tg.stop(d);
  int cycles = 0;
  while (!tg.motion_complete()) {
    const Fixed16 p0 = tg.position_fixed(), v0 = tg.velocity();
    tg.step();
    ASSERT_TRUE(check_step(tg, p0, v0, d, d));
    ASSERT_LT(++cycles, 1000);
  }
  EXPECT_EQ(cycles, 72);  // 9 / (1/8)
  EXPECT_EQ(tg.velocity(), 0);
  const Fixed16 p = tg.position_fixed();
  for (int i = 0; i < 10; ++i) tg.step();
  EXPECT_EQ(tg.position_fixed(), p);
}

TEST(TrajectoryGeneratorTest, AbruptStopHaltsImmediately) {
  TrajectoryGenerator tg(0);
  tg.set_velocity(-4 * kOne, kOne, kOne);
  for (int i = 0; i < 10; ++i) tg.step();
  const Fixed16 p = tg.position_fixed();
  tg.abrupt_stop();
  EXPECT_EQ(tg.velocity(), 0);
  EXPECT_TRUE(tg.motion_complete());
  for (int i = 0; i < 5; ++i) tg.step();
  EXPECT_EQ(tg.position_fixed(), p);
  EXPECT_EQ(tg.velocity(), 0);
}

// From contouring (fractional position, moving away from the target) to a trapezoidal move.
TEST(TrajectoryGeneratorTest, MoveFromContouringStartsFromCurrentState) {
  const Limits l{6 * kOne, kOne / 10, kOne / 10};
  TrajectoryGenerator tg(0);
  tg.set_velocity(6 * kOne + 12345, l.accel, l.decel);
  for (int i = 0; i < 100; ++i) tg.step();
  ASSERT_NE(tg.position_fixed() % kOne, 0);
  const Fixed16 p = tg.position_fixed(), v = tg.velocity();
  tg.move_to(-50, l.vmax, l.accel, l.decel);
  EXPECT_EQ(tg.mode(), ProfileMode::kTrapezoidal);
  tg.step();
  ASSERT_TRUE(check_step(tg, p, v, l.accel, l.decel));
  RunStats s;
  // The entry speed exceeds vmax, so bound |v| by it; the way back is long enough to cruise.
  ASSERT_TRUE(run_move(tg, -50, Limits{v, l.accel, l.decel}, &s, true));
  EXPECT_TRUE(s.reversed);
  EXPECT_EQ(s.peak_speed, l.vmax);
}

TEST(TrajectoryGeneratorTest, PositionCountsRoundsToNearest) {
  TrajectoryGenerator tg(0);
  tg.set_velocity(kOne / 2, kOne, kOne);  // +0.5 count per cycle
  tg.step();
  EXPECT_EQ(tg.position_counts(), 1);  // 0.5 rounds up
  tg.reset(0);
  tg.set_velocity(-kOne / 2, kOne, kOne);
  tg.step();
  EXPECT_EQ(tg.position_counts(), 0);  // −0.5 rounds up
  tg.set_velocity(-kOne / 4, kOne, kOne);
  tg.step();
  EXPECT_EQ(tg.position_fixed(), -3 * kOne / 4);
  EXPECT_EQ(tg.position_counts(), -1);
}

TEST(TrajectoryGeneratorTest, InvalidCommandsThrowAndKeepState) {
  TrajectoryGenerator tg(0);
  tg.set_velocity(kOne, kOne, kOne);
  tg.step();
  EXPECT_THROW(tg.move_to(100, 0, kOne, kOne), std::invalid_argument);
  EXPECT_THROW(tg.move_to(100, kOne, -1, kOne), std::invalid_argument);
  EXPECT_THROW(tg.move_to(100, kOne, kOne, 0), std::invalid_argument);
  EXPECT_THROW(tg.move_to(std::int64_t{1} << 40, kOne, kOne, kOne), std::invalid_argument);
  EXPECT_THROW(tg.set_velocity(kOne, 0, kOne), std::invalid_argument);
  EXPECT_THROW(tg.set_velocity(std::int64_t{1} << 40, kOne, kOne), std::invalid_argument);
  EXPECT_THROW(tg.stop(0), std::invalid_argument);
  EXPECT_THROW(tg.reset(-(std::int64_t{1} << 40)), std::invalid_argument);
  EXPECT_EQ(tg.mode(), ProfileMode::kVelocityContouring);
  EXPECT_EQ(tg.position_fixed(), kOne);
  tg.step();
  EXPECT_EQ(tg.velocity(), kOne);
  EXPECT_EQ(tg.position_fixed(), 2 * kOne);
}

}  // namespace
}  // namespace ipamacs::pmd
