// Leadscrew drive against closed forms (linear case), the nonlinear elements'
// defining properties, and a tight-tolerance reference run.
#include "model/leadscrew_drive.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "model/backlash.h"
#include "tests/model/drive_fixtures.h"

namespace ipamacs::model {
namespace {

using testing_fixtures::linear_drive_params;
DriveParams linear_params() { return linear_drive_params(); }
DriveIntegratorOptions tight() { return testing_fixtures::tight_cvode(); }

double steady_speed(const DriveParams& p, double u) {
  const double Km = p.torque_constant_nm_per_a, Ke = p.back_emf_v_s_per_rad;
  return Km * u / (p.resistance_ohm * p.friction.viscous_nm_s_per_rad + Km * Ke);
}

TEST(LeadscrewDrive, SteadyStateSpeedMatchesClosedForm) {
  const DriveParams p = linear_params();
  for (double u : {1.0, 6.0, -12.0, 24.0}) {
    LeadscrewDrive drive(p);
    drive.set_voltage(u);
    drive.advance_to(0.3);  // 30 mechanical time constants
    const double expected = steady_speed(p, u);
    EXPECT_NEAR(drive.omega_rad_s(), expected, 0.005 * std::fabs(expected)) << "U = " << u;
    // The tolerance the issue asks is 0.5 %; the integrator does far better:
    EXPECT_NEAR(drive.omega_rad_s(), expected, 1e-4 * std::fabs(expected)) << "U = " << u;
  }
}

TEST(LeadscrewDrive, CurrentStepHasElectricalTimeConstant) {
  // A blocked rotor (static friction far above the stall torque) leaves the armature
  // alone: i(t) = U/R·(1 − exp(−t·R/L)).
  DriveParams p = linear_params();
  p.friction = {0.0, 0.0, 10.0};
  const double u = 2.0, tau = p.inductance_h / p.resistance_ohm;
  LeadscrewDrive drive(p);
  drive.set_voltage(u);
  for (double t : {0.25 * tau, tau, 2 * tau, 5 * tau}) {
    drive.advance_to(t);
    const double expected = u / p.resistance_ohm * (1.0 - std::exp(-t / tau));
    EXPECT_NEAR(drive.current_a(), expected, 1e-4 * u / p.resistance_ohm) << "t = " << t;
    EXPECT_TRUE(drive.stuck());
  }
}

TEST(LeadscrewDrive, SpeedStepMatchesSecondOrderClosedFormAndMechanicalTimeConstant) {
  const DriveParams p = linear_params();
  const double R = p.resistance_ohm, L = p.inductance_h, J = p.total_inertia_kg_m2();
  const double Km = p.torque_constant_nm_per_a, Ke = p.back_emf_v_s_per_rad;
  const double mu = p.friction.viscous_nm_s_per_rad;
  // Poles of Km / ((L s + R)(J s + µ) + Km Ke).
  const double b = R / L + mu / J, c = (R * mu + Km * Ke) / (L * J);
  const double disc = std::sqrt(b * b - 4 * c);
  const double l1 = (-b + disc) / 2, l2 = (-b - disc) / 2;  // slow, fast
  const double u = 12.0, w_ss = steady_speed(p, u);
  LeadscrewDrive drive(p);
  drive.set_voltage(u);
  for (int k = 1; k <= 60; ++k) {
    const double t = k * 0.5e-3;
    drive.advance_to(t);
    const double exact = w_ss * (1.0 - (l2 * std::exp(l1 * t) - l1 * std::exp(l2 * t)) / (l2 - l1));
    EXPECT_NEAR(drive.omega_rad_s(), exact, 2e-4 * w_ss) << "t = " << t;
  }
  // The dominant time constant is the mechanical one, R·Jt/Km², within 2 % (the
  // electrical pole and the viscous term shift it by about 1 %).
  EXPECT_NEAR(-1.0 / l1, R * J / (Km * Km), 0.02 * R * J / (Km * Km));
  // And the simulated response crosses 63.2 % at the slow time constant plus the
  // electrical lag, to within 1 %.
  LeadscrewDrive again(p);
  again.set_voltage(u);
  double t = 0.0;
  while (again.omega_rad_s() < (1.0 - std::exp(-1.0)) * w_ss) again.advance_to(t += 1e-6);
  EXPECT_NEAR(t, -1.0 / l1 - 1.0 / l2, 0.01 * (-1.0 / l1));
}

TEST(LeadscrewDrive, DeadZoneBlocksSmallVoltagesAndShiftsLargeOnes) {
  DriveParams p = linear_params();
  p.dead_zone = {0.4, -0.6};
  for (double u : {0.39, -0.59, 0.0}) {
    LeadscrewDrive drive(p, {}, 1.0);
    drive.set_voltage(u);
    drive.advance_to(0.2);
    EXPECT_EQ(drive.omega_rad_s(), 0.0) << "U = " << u;
    EXPECT_EQ(drive.motor_angle_rad(), 1.0 / p.mm_per_rad()) << "U = " << u;
    EXPECT_EQ(drive.current_a(), 0.0);
  }
  for (double u : {0.5, 3.0, -0.7, -3.0}) {
    LeadscrewDrive drive(p);
    drive.set_voltage(u);
    drive.advance_to(0.3);
    const double u_eff = u > 0 ? u - 0.4 : u + 0.6;
    EXPECT_NEAR(drive.omega_rad_s(), steady_speed(p, u_eff), 1e-4 * std::fabs(steady_speed(p, u)))
        << "U = " << u;
  }
}

TEST(LeadscrewDrive, StictionHoldsBelowBreakawayWithoutChattering) {
  DriveParams p = linear_params();
  p.friction = {1e-6, 0.8e-3, 1.0e-3};
  const double stall_v = p.friction.static_nm / p.torque_constant_nm_per_a * p.resistance_ohm;
  {
    LeadscrewDrive drive(p);
    drive.set_voltage(0.95 * stall_v);  // torque 0.95·Ms at steady current
    drive.advance_to(1.0);
    EXPECT_TRUE(drive.stuck());
    EXPECT_EQ(drive.motor_angle_rad(), 0.0);
    EXPECT_EQ(drive.mode_switches(), 0) << "no mode switch may happen below breakaway";
  }
  {
    LeadscrewDrive drive(p);
    drive.set_voltage(1.2 * stall_v);
    drive.advance_to(0.5);
    EXPECT_FALSE(drive.stuck());
    EXPECT_GT(drive.motor_angle_rad(), 0.0);
    // Steady state with Coulomb friction: ω = (Km·U/R − Mc) / (µ + Km·Ke/R).
    const double Km = p.torque_constant_nm_per_a, R = p.resistance_ohm;
    const double expected = (Km * 1.2 * stall_v / R - p.friction.coulomb_nm) /
                            (p.friction.viscous_nm_s_per_rad + Km * p.back_emf_v_s_per_rad / R);
    EXPECT_NEAR(drive.omega_rad_s(), expected, 1e-3 * expected);
    EXPECT_EQ(drive.mode_switches(), 1) << "exactly one breakaway";
  }
  {
    // A slow sine through the stiction band: each half period has one stop and one
    // breakaway, nothing more (no chattering at ω = 0).
    LeadscrewDrive drive(p);
    drive.set_voltage_function([](double t) { return 3.0 * std::sin(2 * M_PI * t); });
    drive.advance_to(3.0);
    const long roots = drive.mode_switches();
    EXPECT_LE(roots, 3 * 2 * 2 + 2);
    EXPECT_GE(roots, 3 * 2);
  }
}

TEST(LeadscrewDrive, VerticalLoadTorqueThroughTheScrew) {
  DriveParams p = linear_params();
  p.vertical = true;
  p.carried_mass_kg = 2.0;
  const double r = p.mm_per_rad() * 1e-3;
  const double load = p.carried_mass_kg * p.gravity_m_s2 * r;  // N·m, ≈ 0.8 mN·m per kg
  EXPECT_NEAR(load / p.carried_mass_kg, 0.78e-3, 0.01e-3);
  const double Km = p.torque_constant_nm_per_a, R = p.resistance_ohm;
  const double k = p.friction.viscous_nm_s_per_rad + Km * p.back_emf_v_s_per_rad / R;
  for (double u : {6.0, -6.0}) {
    LeadscrewDrive drive(p);
    drive.set_voltage(u);
    drive.advance_to(0.3);
    EXPECT_NEAR(drive.omega_rad_s(), (Km * u / R - load) / k, 1e-4 * std::fabs(Km * u / R / k));
  }
  // An external upward force equal to the weight cancels it.
  LeadscrewDrive drive(p);
  drive.set_external_force_n(p.carried_mass_kg * p.gravity_m_s2);
  drive.set_voltage(6.0);
  drive.advance_to(0.3);
  EXPECT_NEAR(drive.omega_rad_s(), steady_speed(p, 6.0), 1e-4 * steady_speed(p, 6.0));
  // Inertia: rotor + screw + reflected load.
  EXPECT_NEAR(p.total_inertia_kg_m2(),
              p.rotor_inertia_kg_m2 + 0.5 * p.screw_mass_kg * p.screw_radius_m * p.screw_radius_m +
                  p.carried_mass_kg * r * r,
              1e-15);
}

// Samples a 1 Hz sine response at 0.1 ms.
struct Trace {
  std::vector<double> omega, encoder_omega, angle, encoder_angle, nut, carriage;
};
Trace sine_trace(const DriveParams& p, double amplitude_v, double duration_s) {
  LeadscrewDrive drive(p, tight());
  drive.set_voltage_function([=](double t) { return amplitude_v * std::sin(2 * M_PI * t); });
  Trace tr;
  for (double t = 0; t <= duration_s; t += 1e-4) {
    drive.advance_to(t, true);
    tr.omega.push_back(drive.omega_rad_s());
    tr.encoder_omega.push_back(drive.encoder_omega_rad_s());
    tr.angle.push_back(drive.motor_angle_rad());
    tr.encoder_angle.push_back(drive.encoder_angle_rad());
    tr.nut.push_back(drive.nut_position_mm());
    tr.carriage.push_back(drive.carriage_position_mm());
  }
  return tr;
}

TEST(LeadscrewDrive, VelocityBacklashFlatSpotHasWidthD) {
  DriveParams p = linear_params();
  p.velocity_backlash_rad_s = 20.0;
  const Trace tr = sine_trace(p, 3.0, 1.5);
  // The element is a play operator on ω: replay it on the samples.
  PlayOperator play(p.velocity_backlash_rad_s);
  for (size_t k = 0; k < tr.omega.size(); ++k) {
    EXPECT_NEAR(tr.encoder_omega[k], play.update(tr.omega[k]), 1e-6) << k;
  }
  // Around the speed maximum the output is flat while ω falls by D.
  const size_t peak = std::max_element(tr.omega.begin(), tr.omega.end()) - tr.omega.begin();
  size_t k = peak;
  while (tr.encoder_omega[k + 1] == tr.encoder_omega[peak]) ++k;
  EXPECT_NEAR(tr.omega[peak] - tr.omega[k], p.velocity_backlash_rad_s, 0.05);
  // And θm is the integral of that output.
  double integral = tr.encoder_angle[0];
  double max_err = 0.0;
  for (size_t j = 1; j < tr.omega.size(); ++j) {
    integral += 0.5 * (tr.encoder_omega[j] + tr.encoder_omega[j - 1]) * 1e-4;
    max_err = std::max(max_err, std::fabs(integral - tr.encoder_angle[j]));
  }
  EXPECT_LT(max_err, 2e-4);  // trapezoid rule on 0.1 ms samples
}

TEST(LeadscrewDrive, LostMotionFlatSpotHasWidthB) {
  DriveParams p = linear_params();
  p.lost_motion_mm = 0.001;
  p.carriage_hold_force_n = 0.5;
  const Trace tr = sine_trace(p, 3.0, 1.5);
  // At the position maximum (ω reversal) the carriage stays put while the nut
  // travels back through the lost motion b.
  const size_t top = std::max_element(tr.nut.begin(), tr.nut.end()) - tr.nut.begin();
  size_t k = top;
  while (k + 1 < tr.carriage.size() && tr.carriage[k + 1] == tr.carriage[top]) ++k;
  // Sampled at 0.1 ms: the last flat sample is within b of the top, the next beyond.
  EXPECT_LE(tr.nut[top] - tr.nut[k], p.lost_motion_mm);
  EXPECT_GT(tr.nut[top] - tr.nut[k + 1], p.lost_motion_mm);
  EXPECT_GT(tr.nut[top] - tr.nut[k], 0.95 * p.lost_motion_mm);
  for (size_t j = 0; j < tr.nut.size(); ++j) {
    EXPECT_LE(std::fabs(tr.carriage[j] - tr.nut[j]), 0.5 * p.lost_motion_mm + 1e-12);
  }
}

TEST(LeadscrewDrive, LoadedVerticalCarriageRestsOnOneFlank) {
  DriveParams p = linear_params();
  p.vertical = true;
  p.lost_motion_mm = 0.001;
  const Trace tr = sine_trace(p, 4.0, 1.2);
  for (size_t j = 0; j < tr.nut.size(); ++j) {
    EXPECT_NEAR(tr.carriage[j], tr.nut[j] - 0.5 * p.lost_motion_mm, 1e-12);
  }
}

TEST(LeadscrewDrive, BacklashOffMeansNoEffect) {
  DriveParams p = linear_params();
  const Trace tr = sine_trace(p, 3.0, 1.2);
  for (size_t j = 0; j < tr.nut.size(); ++j) {
    EXPECT_EQ(tr.encoder_angle[j], tr.angle[j]);
    EXPECT_EQ(tr.carriage[j], tr.nut[j]);
  }
}

// Default tolerances against a tight-tolerance reference, on the full nonlinear
// model (dead zone, Coulomb friction, stiction, lost motion, vertical load) under a
// voltage that is held per servo cycle and crosses the dead zone repeatedly.
class DefaultTolerances : public testing::TestWithParam<bool> {};

TEST_P(DefaultTolerances, AgreeWithTightReference) {
  DriveParams p;  // reference values
  p.vertical = true;
  p.carried_mass_kg = 0.35;
  DriveIntegratorOptions defaults;
  defaults.exact_linear_segments = GetParam();
  LeadscrewDrive fast(p, defaults);
  LeadscrewDrive ref(p, tight());
  const double cycle = 409.6e-6;
  double max_angle = 0, max_omega = 0, max_current = 0, peak_omega = 0;
  for (int k = 0; k < 2 * 2441; ++k) {
    const double t = k * cycle;
    const double u = 4.0 * std::sin(2 * M_PI * 1.0 * t) + 2.0 * std::sin(2 * M_PI * 7.0 * t);
    fast.set_voltage(u);
    ref.set_voltage(u);
    fast.advance_to(t + cycle);
    ref.advance_to(t + cycle);
    max_angle = std::max(max_angle, std::fabs(fast.motor_angle_rad() - ref.motor_angle_rad()));
    max_omega = std::max(max_omega, std::fabs(fast.omega_rad_s() - ref.omega_rad_s()));
    max_current = std::max(max_current, std::fabs(fast.current_a() - ref.current_a()));
    peak_omega = std::max(peak_omega, std::fabs(ref.omega_rad_s()));
  }
  const double count_rad = 2 * M_PI / 4000;
  // Stated bounds: position within 0.1 encoder counts, speed within 0.1 % of its
  // peak, current within 1 mA, over 2 s with ~40 mode switches.
  EXPECT_LT(max_angle, 0.1 * count_rad);
  EXPECT_LT(max_omega, 1e-3 * peak_omega);
  EXPECT_LT(max_current, 1e-3);
  RecordProperty("max_angle_error_counts", std::to_string(max_angle / count_rad));
  if (GetParam()) {
    EXPECT_GT(fast.exact_segments(), 4000);
  }
  std::printf(
      "default (exact segments %s) vs tight: angle %.2e counts, omega %.2e rad/s (peak %.1f), "
      "current %.2e A\n",
      GetParam() ? "on" : "off", max_angle / count_rad, max_omega, peak_omega, max_current);
}

INSTANTIATE_TEST_SUITE_P(LeadscrewDrive, DefaultTolerances, testing::Bool(),
                         [](const testing::TestParamInfo<bool>& i) {
                           return i.param ? "ExactSegments" : "CvodeOnly";
                         });

// The velocity backlash in closed form (LinearDriveSolution::played_angle) against
// the tight CVODE run, which integrates θm = ∫ play(ω) with a root at every extremum.
TEST(LeadscrewDrive, VelocityBacklashInClosedFormAgreesWithTightReference) {
  DriveParams p;
  p.velocity_backlash_rad_s = 3.0;
  LeadscrewDrive fast(p);
  LeadscrewDrive ref(p, tight());
  const double cycle = 409.6e-6;
  double max_encoder = 0, max_play = 0, travel = 0;
  for (int k = 0; k < 2 * 2441; ++k) {
    const double t = k * cycle;
    const double u = 3.0 * std::sin(2 * M_PI * 1.0 * t) + 1.5 * std::sin(2 * M_PI * 7.0 * t);
    fast.set_voltage(u);
    ref.set_voltage(u);
    fast.advance_to(t + cycle);
    ref.advance_to(t + cycle);
    max_encoder =
        std::max(max_encoder, std::fabs(fast.encoder_angle_rad() - ref.encoder_angle_rad()));
    max_play =
        std::max(max_play, std::fabs(fast.encoder_omega_rad_s() - ref.encoder_omega_rad_s()));
    travel = std::max(travel, std::fabs(ref.encoder_angle_rad() - ref.motor_angle_rad()));
  }
  const double count_rad = 2 * M_PI / 4000;
  EXPECT_GT(travel, 30 * count_rad);  // the element matters: θm and θ part by > 30 counts
  EXPECT_LT(max_encoder, 0.1 * count_rad);
  EXPECT_LT(max_play, 0.05);  // rad/s, of a 3 rad/s band
  EXPECT_GT(fast.exact_segments(), 4000);
  std::printf(
      "velocity backlash, closed form vs tight CVODE: encoder %.2e counts, play %.2e rad/s\n",
      max_encoder / count_rad, max_play);
}

TEST(LeadscrewDrive, RejectsInvalidParameters) {
  DriveParams p;
  p.resistance_ohm = -1;
  EXPECT_THROW(LeadscrewDrive{p}, std::invalid_argument);
  p = DriveParams{};
  p.dead_zone = {-0.1, 0.1};
  EXPECT_THROW(LeadscrewDrive{p}, std::invalid_argument);
  p = DriveParams{};
  p.friction = {1e-6, 2e-3, 1e-3};  // static below Coulomb
  EXPECT_THROW(LeadscrewDrive{p}, std::invalid_argument);
  LeadscrewDrive d{DriveParams{}};
  d.advance_to(0.1);
  EXPECT_THROW(d.advance_to(0.05), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
