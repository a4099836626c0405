// The closed-form linear pieces against CVODE at tight tolerance and against the
// ODE they solve.
#include "model/linear_drive_solution.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/stage.h"
#include "tests/model/drive_fixtures.h"

namespace ipamacs::model {
namespace {

DriveParams viscous_only() { return testing_fixtures::linear_drive_params(); }

TEST(LinearDriveSolution, EigenvaluesAreTheElectricalAndMechanicalPoles) {
  const DriveParams p = viscous_only();
  const auto exact = LinearDriveSolution::make(p);
  ASSERT_TRUE(exact.has_value());
  const double slow = std::max(exact->eigenvalue(0), exact->eigenvalue(1));
  const double fast = std::min(exact->eigenvalue(0), exact->eigenvalue(1));
  const double J = p.total_inertia_kg_m2();
  EXPECT_NEAR(-1.0 / slow, p.resistance_ohm * J / std::pow(p.torque_constant_nm_per_a, 2),
              0.02 * 0.01);
  EXPECT_NEAR(-1.0 / fast, p.inductance_h / p.resistance_ohm, 0.02 * 1e-4);
}

TEST(LinearDriveSolution, NoneForAnUnderdampedArmature) {
  DriveParams p = viscous_only();
  p.inductance_h = 0.1;  // L/R = 25 ms > mechanical time constant: complex poles
  EXPECT_FALSE(LinearDriveSolution::make(p).has_value());
}

TEST(LinearDriveSolution, MatchesTightCvodeFromRandomStates) {
  const DriveParams p = viscous_only();
  const auto exact = LinearDriveSolution::make(p);
  ASSERT_TRUE(exact.has_value());
  const DriveIntegratorOptions tight = testing_fixtures::tight_cvode(1e-11);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> volts(-20, 20), h(1e-5, 5e-3);
  for (int trial = 0; trial < 20; ++trial) {
    LeadscrewDrive drive(p, tight);
    // Spin up to some state, then compare one held interval.
    drive.set_voltage(volts(rng));
    drive.advance_to(0.02);
    const LinearDriveSolution::State x0{drive.current_a(), drive.omega_rad_s(),
                                        drive.motor_angle_rad()};
    const double u = volts(rng), dt = h(rng);
    drive.set_voltage(u);
    drive.advance_to(0.02 + dt);
    const LinearDriveSolution::State x1 = exact->slipping(x0, u, 0.0, dt);
    EXPECT_NEAR(x1.current_a, drive.current_a(), 1e-8) << trial;
    EXPECT_NEAR(x1.omega_rad_s, drive.omega_rad_s(), 1e-7) << trial;
    EXPECT_NEAR(x1.angle_rad, drive.motor_angle_rad(), 1e-9) << trial;
  }
}

TEST(LinearDriveSolution, MinimumDirectedSpeedFindsTheInteriorExtremum) {
  const DriveParams p = viscous_only();
  const auto exact = LinearDriveSolution::make(p);
  ASSERT_TRUE(exact.has_value());
  // Moving forwards with a strong reverse voltage: ω falls through zero inside the
  // interval when it is long enough; and with a current spike ω first rises.
  const LinearDriveSolution::State x0{2.0, 50.0, 0.0};
  for (double h : {1e-4, 1e-3, 5e-3, 2e-2}) {
    for (double u : {-24.0, -2.0, 0.0, 3.0}) {
      double reported = 0.0;
      exact->slipping(x0, u, 0.0, h, 1, &reported);
      double sampled = 1e300;
      for (int k = 0; k <= 20000; ++k) {
        sampled = std::min(sampled, exact->slipping(x0, u, 0.0, h * k / 20000).omega_rad_s);
      }
      EXPECT_NEAR(reported, sampled, 1e-6 * 50.0) << "h " << h << " u " << u;
    }
  }
}

TEST(LinearDriveSolution, StopTimeIsWhereOmegaReachesZero) {
  const DriveParams p = viscous_only();
  const auto exact = LinearDriveSolution::make(p);
  ASSERT_TRUE(exact.has_value());
  int found = 0;
  for (double u : {-24.0, -6.0, -1.0, 0.0}) {
    for (double w0 : {5.0, 50.0, 200.0}) {
      const LinearDriveSolution::State x0{0.5, w0, 0.0};
      const double h = 0.05;
      const double t = exact->stop_time(x0, u, 0.0, h, 1);
      // Dense sampling: the first sample where ω ≤ 0.
      double t_dense = h + 1.0;
      for (int k = 1; k <= 500000; ++k) {
        if (exact->slipping(x0, u, 0.0, h * k / 500000).omega_rad_s <= 0.0) {
          t_dense = h * k / 500000;
          break;
        }
      }
      if (t_dense > h) {
        EXPECT_GT(t, h) << "u " << u << " w0 " << w0;
        continue;
      }
      ++found;
      EXPECT_NEAR(t, t_dense, h / 500000 + 1e-12) << "u " << u << " w0 " << w0;
      EXPECT_NEAR(exact->slipping(x0, u, 0.0, t).omega_rad_s, 0.0, 1e-9 * w0);
    }
  }
  EXPECT_GE(found, 6);
  // From rest, breaking away forwards and pushed back inside the interval.
  const LinearDriveSolution::State rest{0.2, 0.0, 0.0};
  const double t = exact->stop_time(rest, -24.0, 0.0, 0.05, 1);
  EXPECT_GT(t, 0.0);
  EXPECT_LT(t, 0.05);
  EXPECT_NEAR(exact->slipping(rest, -24.0, 0.0, t).omega_rad_s, 0.0, 1e-9);
}

TEST(LinearDriveSolution, StuckCurrentIsTheRlStep) {
  const DriveParams p = viscous_only();
  const auto exact = LinearDriveSolution::make(p);
  const double tau = p.inductance_h / p.resistance_ohm;
  EXPECT_NEAR(exact->stuck_current(0.0, 2.0, tau), 0.5 * (1 - std::exp(-1.0)), 1e-15);
}

// With and without the closed-form pieces, a closed-loop stage takes the same path.
TEST(LinearDriveSolution, ExactSegmentsAndCvodeGiveTheSameClosedLoopRun) {
  for (bool vertical : {false, true}) {
    StageParams on = default_stage_params(vertical);
    StageParams off = on;
    off.integrator.exact_linear_segments = false;
    off.integrator.relative_tolerance = 1e-9;
    off.integrator.atol_current_a = 1e-10;
    off.integrator.atol_omega_rad_s = 1e-8;
    off.integrator.atol_angle_rad = 1e-10;
    Stage a(on), b(off);
    double max_err = 0.0, sum_sq = 0.0;
    long n = 0;
    for (double target : {1.0, -0.5, 0.01}) {
      a.move_to(target, 5.0, 200.0, 200.0);
      b.move_to(target, 5.0, 200.0, 200.0);
      for (int k = 0; k < 2000; ++k) {
        a.step();
        b.step();
        const double e = static_cast<double>(a.encoder_counts() - b.encoder_counts());
        max_err = std::max(max_err, std::fabs(e));
        sum_sq += e * e;
        ++n;
      }
      EXPECT_EQ(a.encoder_counts(), b.encoder_counts()) << "both settle on the same count";
    }
    EXPECT_GT(a.drive().exact_segments(), 4000);
    // In closed loop a sub-nanometre difference can flip one encoder edge a cycle
    // earlier and the servo then takes a slightly different, equally valid path, so
    // the runs are compared in counts: RMS well below one count, never more than two
    // apart. The open-loop comparison with a common voltage sequence
    // (LeadscrewDrive/DefaultTolerances) is the sharp test of the closed form.
    EXPECT_LT(std::sqrt(sum_sq / n), 0.25) << (vertical ? "Z" : "X");
    EXPECT_LE(max_err, 2.0) << (vertical ? "Z" : "X");
  }
}

}  // namespace
}  // namespace ipamacs::model
