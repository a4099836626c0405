// The force transducer alone: statics against the calibration, the contact law, the
// beam's ring-down against its parameters, and the damped oscillator step.
#include "model/force_sensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model/damped_oscillator.h"

namespace ipamacs::model {
namespace {

ForceSensorParams quiet() {
  ForceSensorParams p = reference_force_sensor();
  p.noise_enabled = false;
  return p;
}

// A rigid probe that holds the normal tip coordinate at `rest` (stiffness ≫ k_F).
ContactLaw probe_at(double rest_mm, double stiffness = 1e7) {
  ContactLaw law;
  law.z.stiffness_mn_per_mm = stiffness;
  law.z.rest_mm = rest_mm;
  return law;
}

void settle(ForceSensor& s, const CarriageMotion& m, const ContactLaw& law, double seconds) {
  for (double t = 0; t < seconds; t += 1e-3) s.advance(1e-3, m, law);
}

TEST(ForceSensor, ImposedDeflectionGivesCalibratedForceAndVoltage) {
  for (double y : {0.0, -2.0, -4.0, -6.0}) {
    ForceSensor s(quiet(), 1);
    CarriageMotion m;
    m.y_mm = y;
    m.z_mm = 0.0;
    const double d = 0.2;  // probe pushes the tip up by 0.2 mm
    settle(s, m, probe_at(d), 2.0);
    const ChannelCalibration& c = s.params().z.calibration;
    const double arm = c.lever_arm_mm(y);
    // Quasi-static deflection: d·K/(K + k_F), K = 1e7 mN/mm. The sensor pushes down
    // on the probe: force −k_F·d, voltage −k_U·d (sign convention of force_sensor.h).
    EXPECT_NEAR(s.deflection_z_mm(), d, 1e-6 * d) << "Y " << y;
    EXPECT_NEAR(s.true_force_z_mn(y), -c.stiffness_mn_per_mm(arm) * d, 1e-5) << "Y " << y;
    EXPECT_NEAR(s.bridge_z_v(y), -c.volts_per_mm(arm) * d, 1e-6) << "Y " << y;
    const ForceSample sample = s.sample(2.0, y);
    EXPECT_NEAR(sample.volts_z, -c.volts_per_mm(arm) * d, s.params().adc.lsb_v());
  }
}

TEST(ForceSensor, ReferenceStiffnessesMatchSpec) {
  const ChannelCalibration x = reference_calibration_x(), z = reference_calibration_z();
  // docs/model.md#reference-values
  EXPECT_NEAR(x.stiffness_mn_per_mm(x.lever_arm_mm(0.0)), 9.0, 0.05);
  EXPECT_NEAR(z.stiffness_mn_per_mm(z.lever_arm_mm(0.0)), 3.3, 0.02);
  // Lever arm follows Y: shorter arm, stiffer beam (k ∝ L⁻³ in the ideal case).
  EXPECT_GT(z.stiffness_mn_per_mm(z.lever_arm_mm(-6.0)),
            z.stiffness_mn_per_mm(z.lever_arm_mm(0.0)));
}

TEST(ForceSensor, DeadZoneContactLawBranches) {
  const double k = 3.3;
  EXPECT_DOUBLE_EQ(dead_zone_contact_force_mn(0.5, 0.2, -0.3, k), k * 0.3);    // d ≥ dist₊
  EXPECT_DOUBLE_EQ(dead_zone_contact_force_mn(0.0, 0.2, -0.3, k), 0.0);        // in the gap
  EXPECT_DOUBLE_EQ(dead_zone_contact_force_mn(-0.5, 0.2, -0.3, k), -k * 0.2);  // d ≤ dist₋
  EXPECT_DOUBLE_EQ(dead_zone_contact_force_mn(0.2, 0.2, -0.3, k), 0.0);        // continuous
}

TEST(ForceSensor, StiffContactReachesTheDeadZoneLaw) {
  // Carriage at z, surface below at z_s = −0.5 mm: the sensor displacement into the
  // surface d = −z, gap dist₊ = 0.5. The rig's stiff contact gives k_F·(d − dist₊).
  const double surface = -0.5;
  for (double z : {0.0, -0.4, -0.6, -0.9}) {
    ForceSensor s(quiet(), 1);
    CarriageMotion m;
    m.z_mm = z;
    ContactLaw law;
    if (z + 0.0 <= surface) law = probe_at(surface);  // in contact at the start
    settle(s, m, law, 2.0);
    const ChannelCalibration& c = s.params().z.calibration;
    const double k_f = c.stiffness_mn_per_mm(c.lever_arm_mm(0.0));
    EXPECT_NEAR(-s.true_force_z_mn(0.0), dead_zone_contact_force_mn(-z, -surface, -1e9, k_f), 1e-5)
        << "z " << z;
  }
}

TEST(ForceSensor, RingDownHasTheConfiguredResonanceAndDamping) {
  for (double zeta : {0.02, 0.1, 0.3}) {
    ForceSensorParams p = quiet();
    p.z.beam.resonance_hz = 30.0;
    p.z.beam.damping_ratio = zeta;
    ForceSensor s(p, 1);
    CarriageMotion m;
    settle(s, m, probe_at(0.1), 1.0);  // deflected by a probe…
    std::vector<double> w;
    const double h = 1e-5;
    for (int k = 0; k < 20000; ++k) {  // …released at t = 0: free ring-down for 0.2 s
      s.advance(h, m, ContactLaw{});
      w.push_back(s.deflection_z_mm());
    }
    // Successive positive peaks: period and logarithmic decrement.
    std::vector<double> t_peak, a_peak;
    for (size_t k = 1; k + 1 < w.size(); ++k) {
      if (w[k] > w[k - 1] && w[k] >= w[k + 1] && w[k] > 0) {
        t_peak.push_back(k * h);
        a_peak.push_back(w[k]);
      }
    }
    ASSERT_GE(t_peak.size(), 2u) << zeta;
    const double period = t_peak[1] - t_peak[0];
    const double fd = 30.0 * std::sqrt(1 - zeta * zeta);
    EXPECT_NEAR(1.0 / period, fd, 0.01 * fd) << zeta;
    const double delta = std::log(a_peak[0] / a_peak[1]);
    const double zeta_measured = delta / std::sqrt(4 * M_PI * M_PI + delta * delta);
    EXPECT_NEAR(zeta_measured, zeta, 0.02 * zeta) << zeta;
  }
}

TEST(DampedOscillatorStep, MatchesClosedFormInAllThreeRegimes) {
  // m ẍ + c ẋ + k x = f from x0 = 1, v0 = 0.
  const double m = 1.0, k = 4.0, f = 2.0;  // ω₀ = 2, x_eq = 0.5
  for (double c : {0.8, 4.0, 10.0}) {      // ζ = 0.2, 1, 2.5
    DampedOscillatorStep step;
    double x = 1.0, v = 0.0;
    for (int n = 0; n < 100; ++n) step.advance(x, v, m, c, k, f, 0.01);
    const double t = 1.0, alpha = c / 2, e0 = 0.5;
    double expected;
    if (c < 4.0) {
      const double wd = std::sqrt(4.0 - alpha * alpha);
      expected =
          0.5 + std::exp(-alpha * t) * (e0 * std::cos(wd * t) + alpha * e0 / wd * std::sin(wd * t));
    } else if (c == 4.0) {
      expected = 0.5 + (e0 + alpha * e0 * t) * std::exp(-alpha * t);
    } else {
      const double r = std::sqrt(alpha * alpha - 4.0), l1 = -alpha + r, l2 = -alpha - r;
      expected = 0.5 + ((-l2 * e0) * std::exp(l1 * t) + (l1 * e0) * std::exp(l2 * t)) / (l1 - l2);
    }
    EXPECT_NEAR(x, expected, 1e-12) << "c " << c;
  }
}

TEST(ForceSensor, RejectsBadParameters) {
  ForceSensorParams p = quiet();
  p.z.beam.resonance_hz = 0.0;
  EXPECT_THROW(ForceSensor(p, 1), std::invalid_argument);
  p = quiet();
  p.sample_rate_hz = -1;
  EXPECT_THROW(ForceSensor(p, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::model
