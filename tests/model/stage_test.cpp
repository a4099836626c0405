// The composed stage: closed-loop settling, contouring, open-loop register, holding.
#include "model/stage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace ipamacs::model {
namespace {

struct MoveOutcome {
  std::int64_t final_error_counts;
  std::int64_t max_late_error_counts;  // over the last 0.5 s
  int late_count_changes;              // encoder changes over the last 0.5 s
  double complete_s;
};

MoveOutcome move_and_hold(bool vertical, double to_mm, double v, double a) {
  Stage stage(default_stage_params(vertical));
  stage.move_to(to_mm, v, a, a);
  while (!stage.motion_complete()) stage.step();
  const double complete = stage.time_s();
  stage.run_until(complete + 0.3);  // settling allowance
  const std::int64_t target = std::llround(to_mm * stage.params().counts_per_mm());
  MoveOutcome out{0, 0, 0, complete};
  std::int64_t previous = stage.encoder_counts();
  while (stage.time_s() < complete + 0.8) {
    stage.step();
    out.max_late_error_counts = std::max<std::int64_t>(out.max_late_error_counts,
                                                       std::llabs(stage.encoder_counts() - target));
    if (stage.encoder_counts() != previous) ++out.late_count_changes;
    previous = stage.encoder_counts();
  }
  out.final_error_counts = stage.encoder_counts() - target;
  return out;
}

TEST(Stage, OneMillimetreMoveSettlesWithinOneCountWithoutOscillation) {
  for (bool vertical : {false, true}) {
    for (double to : {1.0, -1.0}) {
      for (double v : {1.0, 5.0, 15.0}) {
        const MoveOutcome m = move_and_hold(vertical, to, v, 200.0);
        SCOPED_TRACE(testing::Message() << (vertical ? "Z" : "X") << " to " << to << " at " << v);
        EXPECT_LE(std::llabs(m.final_error_counts), 1LL);
        EXPECT_LE(m.max_late_error_counts, 1LL);
        // Sustained oscillation would keep the encoder toggling; a settled stage may
        // cross one count edge a few times at most while the integrator rests.
        EXPECT_LE(m.late_count_changes, 4);
        // Trapezoid duration: 1 mm / v + v / a (symmetric ramps), to within 2 cycles.
        EXPECT_NEAR(m.complete_s, 1.0 / v + v / 200.0, 2 * 409.6e-6);
      }
    }
  }
}

TEST(Stage, ContouringReachesAndHoldsTheCommandedVelocity) {
  Stage stage(default_stage_params(false));
  stage.set_velocity(3.0, 100.0, 100.0);
  stage.run_until(0.3);
  EXPECT_TRUE(stage.motion_complete());
  EXPECT_NEAR(stage.commanded_velocity_mm_s(), 3.0, 1e-4);
  const double x0 = stage.actual_position_mm(), t0 = stage.time_s();
  stage.run_until(1.3);
  const double v = (stage.actual_position_mm() - x0) / (stage.time_s() - t0);
  EXPECT_NEAR(v, 3.0, 0.003);  // 0.1 % over 1 s (± 1 count of the 3 mm travelled)
  EXPECT_LE(std::llabs(stage.following_error_counts()), 1LL);
  // Reversal in contouring mode.
  stage.set_velocity(-2.0, 100.0, 100.0);
  stage.run_until(stage.time_s() + 0.3);
  EXPECT_NEAR(stage.actual_velocity_mm_s(), -2.0, 0.35);  // one count per cycle ≈ 0.3 mm/s
  EXPECT_NEAR(stage.commanded_velocity_mm_s(), -2.0, 1e-4);
}

TEST(Stage, OpenLoopRegisterDrivesTheArmature) {
  Stage stage(default_stage_params(false));
  stage.set_motor_command(16384);
  EXPECT_TRUE(stage.open_loop());
  stage.step();
  EXPECT_DOUBLE_EQ(stage.armature_voltage_v(), 16384.0 / 32767.0 * 24.0);
  stage.run_until(0.5);
  // Steady state under the dead zone and Coulomb friction.
  const DriveParams& p = stage.params().drive;
  const double u = stage.armature_voltage_v() - p.dead_zone.upper_v;
  const double Km = p.torque_constant_nm_per_a, R = p.resistance_ohm;
  const double w = (Km * u / R - p.friction.coulomb_nm) /
                   (p.friction.viscous_nm_s_per_rad + Km * p.back_emf_v_s_per_rad / R);
  EXPECT_NEAR(stage.drive().omega_rad_s(), w, 1e-3 * w);
  // Closing the loop holds wherever the stage is.
  stage.set_motor_command(0);
  stage.run_until(0.8);
  stage.close_loop();
  const std::int64_t here = stage.encoder_counts();
  stage.run_until(1.3);
  EXPECT_LE(std::llabs(stage.encoder_counts() - here), 1LL);
}

TEST(Stage, ZHoldsAgainstGravityAndStartsExactlyAtItsPosition) {
  Stage stage(default_stage_params(true), 2.5);
  EXPECT_EQ(stage.encoder_counts(), 20000);
  stage.run_until(1.0);
  EXPECT_LE(std::llabs(stage.encoder_counts() - 20000), 1LL);
}

TEST(Stage, RejectsImpossibleCommands) {
  Stage stage(default_stage_params(false));
  EXPECT_THROW(stage.move_to(1.0, 16.0, 100.0, 100.0), std::invalid_argument);  // > v_max
  EXPECT_THROW(stage.move_to(1.0, 0.0, 100.0, 100.0), std::invalid_argument);
  EXPECT_THROW(stage.set_velocity(1.0, 0.0, 100.0), std::invalid_argument);
  EXPECT_THROW(stage.stop(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
