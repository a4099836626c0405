#include "pmd/servo_filter.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace ipamacs::pmd {
namespace {

struct Expected {
  std::int64_t error, integral;
  std::int16_t output;
};

void expect_sequence(ServoFilter& f, const std::vector<Expected>& rows) {
  for (std::size_t n = 0; n < rows.size(); ++n) {
    EXPECT_EQ(f.update(rows[n].error, 0, 0), rows[n].output) << "n = " << n;
    EXPECT_EQ(f.integral(), rows[n].integral) << "n = " << n;
  }
}

// kp = 10, kd = 50, ki = 300, integration limit 25. By hand, M = 10·E + 50·ΔE + (300·Σ)/256:
//   n  E    Σ (clamped)  10·E   50·ΔE        300·Σ/256 (truncated)   M
//   0   5    5            50    50·5  =  250   1500/256 =  5.86 →  5    305
//   1  12   17           120    50·7  =  350   5100/256 = 19.92 → 19    489
//   2  15   32 → 25      150    50·3  =  150   7500/256 = 29.30 → 29    329
//   3  −3   22           −30    50·−18 = −900  6600/256 = 25.78 → 25   −905
//   4 −40  −18          −400    50·−37 = −1850 −5400/256 = −21.09 → −21 (towards 0)  −2271
//   5 −40  −58 → −25    −400    0              −7500/256 = −29.30 → −29  −429
TEST(ServoFilterTest, PidWithIntegrationLimitMatchesHandCalculation) {
  ServoGains g;
  g.kp = 10;
  g.kd = 50;
  g.ki = 300;
  g.integration_limit = 25;
  ServoFilter f(g);
  expect_sequence(f, {{5, 5, 305},
                      {12, 17, 489},
                      {15, 25, 329},
                      {-3, 22, -905},
                      {-40, -18, -2271},
                      {-40, -25, -429}});
}

// kp = 1000, bias = −200. kout = 16384 (¼): 7000·16384/65536 = 1750 → 1550; −7000 → −1750 − 200 =
// −1950. kout = 30000: 7000·30000/65536 = 3204.35 → 3204 → 3004; −3204.35 → −3204 → −3404.
TEST(ServoFilterTest, KoutScalesTowardsZeroThenBiasAdds) {
  ServoGains g;
  g.kp = 1000;
  g.bias = -200;
  g.kout = 16384;
  ServoFilter quarter(g);
  EXPECT_EQ(quarter.update(7, 0, 0), 1550);
  EXPECT_EQ(quarter.update(-7, 0, 0), -1950);
  g.kout = 30000;
  ServoFilter odd(g);
  EXPECT_EQ(odd.update(7, 0, 0), 3004);
  EXPECT_EQ(odd.update(-7, 0, 0), -3404);
  g.kout = 0;  // only the bias remains
  ServoFilter off(g);
  EXPECT_EQ(off.update(123, 0, 0), -200);
}

// kp = 1000, output limit 20000: 25·1000 = 25000 → 20000, −30000 → −20000, 15000 unchanged. A
// huge error saturates at the limit (the sum is 128-bit, so 10^9·10^4 = 10^13 does not wrap).
TEST(ServoFilterTest, OutputLimitBothSigns) {
  ServoGains g;
  g.kp = 1000;
  g.output_limit = 20000;
  ServoFilter f(g);
  EXPECT_EQ(f.update(25, 0, 0), 20000);
  EXPECT_EQ(f.last_output_raw(), 25000);
  EXPECT_EQ(f.update(-30, 0, 0), -20000);
  EXPECT_EQ(f.last_output_raw(), -30000);
  EXPECT_EQ(f.update(15, 0, 0), 15000);
  g.kp = 10000;
  g.output_limit = kMaxMotorCommand;
  f.set_gains(g);
  EXPECT_EQ(f.update(1'000'000'000, 0, 0), 32767);
  EXPECT_EQ(f.last_output_raw(), 10'000'000'000'000);
  EXPECT_EQ(f.update(-1'000'000'000, 0, 0), -32767);
}

// kvff = 100 on V = 15 mm/s = 49.152 counts/cycle (raw 3221225): 100·3221225/(4·65536) =
// 1228.80 → 1228, i.e. (kvff/4)·49.152 with the fraction of the count kept.
// kaff = 400 on A = 1000 mm/s² = 1.342 counts/cycle² (raw 87961): 400·87961/(8·65536) = 67.11 → 67.
// With kp = 10 and E = 2: 20 + 1228 + 67 = 1315; all negated: −20 − 1228 − 67 = −1315.
TEST(ServoFilterTest, FeedForwardKeepsFractionalVelocity) {
  ServoGains g;
  g.kp = 10;
  g.kvff = 100;
  g.kaff = 400;
  ServoFilter f(g);
  EXPECT_EQ(f.update(0, 3221225, 0), 1228);
  EXPECT_EQ(f.update(0, 0, 87961), 67);
  EXPECT_EQ(f.update(2, 3221225, 87961), 1315);
  EXPECT_EQ(f.update(-2, -3221225, -87961), -1315);
  EXPECT_EQ(f.update(0, 2621, 0), 0);  // 100·2621/262144 = 0.9998 → 0
  EXPECT_EQ(f.update(0, 2622, 0), 1);  // 100·2622/262144 = 1.0002 → 1
}

TEST(ServoFilterTest, ZeroIntegrationLimitHoldsSumAtZero) {
  ServoGains g;
  g.ki = 1000;
  ServoFilter f(g);
  for (int n = 0; n < 5; ++n) {
    EXPECT_EQ(f.update(100, 0, 0), 0);
    EXPECT_EQ(f.integral(), 0);
  }
}

// After reset the previous error is 0 again: the first derivative term is kd·E = 7·4 = 28.
TEST(ServoFilterTest, ResetClearsState) {
  ServoGains g;
  g.kd = 7;
  g.ki = 256;
  g.integration_limit = 1000;
  ServoFilter f(g);
  f.update(10, 0, 0);
  f.update(20, 0, 0);
  EXPECT_EQ(f.integral(), 30);
  f.reset();
  EXPECT_EQ(f.integral(), 0);
  EXPECT_EQ(f.last_output_raw(), 0);
  EXPECT_EQ(f.update(4, 0, 0), 28 + 4);  // kd·4 + (256·4)/256
}

TEST(ServoFilterTest, SetGainsKeepsStateAndClampsIntegral) {
  ServoGains g;
  g.ki = 256;
  g.integration_limit = 100;
  ServoFilter f(g);
  f.update(60, 0, 0);
  f.update(30, 0, 0);
  ASSERT_EQ(f.integral(), 90);
  g.integration_limit = 50;
  f.set_gains(g);
  EXPECT_EQ(f.integral(), 50);
  EXPECT_EQ(f.gains().integration_limit, 50);
  EXPECT_EQ(f.update(-10, 0, 0), 40);  // Σ = 40, (256·40)/256
}

TEST(ServoFilterTest, InvalidGainsThrow) {
  const auto with = [](auto mutate) {
    ServoGains g;
    mutate(g);
    return g;
  };
  const ServoGains bad[] = {with([](ServoGains& g) { g.kp = -1; }),
                            with([](ServoGains& g) { g.ki = -1; }),
                            with([](ServoGains& g) { g.kd = -1; }),
                            with([](ServoGains& g) { g.kvff = -1; }),
                            with([](ServoGains& g) { g.kaff = -1; }),
                            with([](ServoGains& g) { g.kout = -1; }),
                            with([](ServoGains& g) { g.kout = 65537; }),
                            with([](ServoGains& g) { g.bias = 32768; }),
                            with([](ServoGains& g) { g.integration_limit = -1; }),
                            with([](ServoGains& g) { g.output_limit = -1; }),
                            with([](ServoGains& g) { g.output_limit = 32768; })};
  for (const ServoGains& g : bad) {
    EXPECT_THROW(g.validate(), std::invalid_argument);
    EXPECT_THROW(ServoFilter{g}, std::invalid_argument);
  }
  ServoGains good;
  good.kp = 3;
  ServoFilter f(good);
  EXPECT_THROW(f.set_gains(bad[0]), std::invalid_argument);
  EXPECT_EQ(f.gains().kp, 3);
  EXPECT_NO_THROW(ServoGains{}.validate());
}

TEST(ServoFilterTest, CommandToDuty) {
  EXPECT_DOUBLE_EQ(command_to_duty(32767), 1.0);
  EXPECT_DOUBLE_EQ(command_to_duty(-32767), -1.0);
  EXPECT_DOUBLE_EQ(command_to_duty(-32768), -1.0);  // clamped
  EXPECT_DOUBLE_EQ(command_to_duty(0), 0.0);
  EXPECT_NEAR(command_to_duty(16384) * 24.0, 12.0, 1e-3);  // half duty on the 24 V supply
}

}  // namespace
}  // namespace ipamacs::pmd
