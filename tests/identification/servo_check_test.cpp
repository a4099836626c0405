// The servo replica against a simulated motion-card trace (the same arithmetic), and
// gain estimation from it.
#include "identification/servo_check.h"

#include <gtest/gtest.h>

#include "model/stage.h"

namespace ipamacs::identification {
namespace {

ServoTrace simulated_trace(const model::StageParams& p) {
  model::Stage stage(p);
  ServoTrace t;
  auto record = [&]() {
    t.error_counts.push_back(stage.following_error_counts());
    t.velocity_raw.push_back(stage.trajectory().velocity());
    t.accel_raw.push_back(stage.trajectory().acceleration());
    t.command.push_back(stage.motor_command());
  };
  for (double target : {1.0, -0.5, 0.2}) {
    stage.move_to(target, 5.0, 200.0, 200.0);
    for (int k = 0; k < 1500; ++k) {
      stage.step();
      record();
    }
  }
  return t;
}

TEST(ServoCheck, ReplicaReproducesTheTraceExactly) {
  const model::StageParams p = model::default_stage_params(false);
  const ServoTrace t = simulated_trace(p);
  const ServoReplay r = replay_servo(t, p.servo);
  EXPECT_GT(r.r2, 0.99);  // the criterion; it is the same arithmetic, so:
  EXPECT_EQ(r.identical, r.samples);
  // Other gains do not reproduce it.
  pmd::ServoGains other = p.servo;
  other.kp += 20;
  EXPECT_LT(replay_servo(t, other).identical, r.samples);
}

TEST(ServoCheck, GainsEstimatedFromTheTrace) {
  const model::StageParams p = model::default_stage_params(false);
  const ServoGainEstimate g = estimate_servo_gains(simulated_trace(p));
  // Integer truncation inside the chip adds at most ±5 command units per term: the
  // linear fit recovers the registers to within a few percent.
  EXPECT_NEAR(g.kp, p.servo.kp, 0.05 * p.servo.kp);
  EXPECT_NEAR(g.kd, p.servo.kd, 0.05 * p.servo.kd);
  EXPECT_NEAR(g.ki, p.servo.ki, 0.05 * p.servo.ki);
  EXPECT_NEAR(g.kvff, p.servo.kvff, 0.05 * p.servo.kvff);
  EXPECT_NEAR(g.kaff, p.servo.kaff, 0.05 * p.servo.kaff);
  EXPECT_GT(g.r2, 0.999);
}

TEST(ServoCheck, TraceColumnsByName) {
  const LogTable log = parse_log_table(
      "# cycle\terror_counts\tvelocity_raw\taccel_raw\tmotor_command\n1\t2\t3\t4\t5\n", "t.tsv");
  const ServoTrace t = servo_trace_from_log(log);
  EXPECT_EQ(t.error_counts[0], 2);
  EXPECT_EQ(t.accel_raw[0], 4);
  EXPECT_THROW(servo_trace_from_log(parse_log_table("# a b\n1 2\n", "x.tsv")), LogError);
}

}  // namespace
}  // namespace ipamacs::identification
