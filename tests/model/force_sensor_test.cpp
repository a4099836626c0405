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

// The bridge amplifier (docs/model.md#amplifier) on a force step: a stiff, critically damped
// probe (K = 1e5 mN/mm) pushes the tip to a new deflection at t = 0, so the bridge voltage rises
// as w∞·(1 − (1 + ω₀t)·e^{−ω₀t}), ω₀ = √((k_F + K)/m) ≈ 3.3e4 rad/s: a step delayed by its mean
// 2/ω₀ ≈ 61 µs. The ADC output must be the filter's closed-form step response e(t − 2/ω₀) once
// the rise is over (t ≥ 1 ms = 33/ω₀; before, the shift is no description of it). Error budget: the
// rise's spread (second moment) ½·|ë|·2/ω₀² ≤ ω_c²/ω₀² ≈ 1.5e-5; the trapezoid-held input over h =
// 10 µs, a time shift ≈ h²·ω₀/12 ≈ 3e-7 s, ×|ė| ≤ 60/s: 2e-5; the 24-bit LSB, 3e-6 of the
// step: 3.8e-5 in all (1.4e-5 seen), so 5e-5. The 50 % crossing (the step's delay: ln 2/ω_c = 5.5
// ms at first order, 11.4 ms at second, 20 Hz) from samples every 0.1 ms within 5 µs.
TEST(ForceSensor, AmplifierDelaysAForceStepByTheButterworthStepResponse) {
  constexpr double kPi = 3.14159265358979323846;
  const double fc = 20.0, wc = 2 * kPi * fc;
  for (int n : {1, 2}) {
    ForceSensorParams p = quiet();
    p.adc.bits = 24;
    p.z.amplifier_cutoff_hz = fc;
    p.z.amplifier_order = n;
    ForceSensor s(p, 1);
    const ChannelCalibration& c = s.params().z.calibration;
    const double arm = c.lever_arm_mm(0.0), k_f = c.stiffness_mn_per_mm(arm);
    const double m = s.effective_mass_z_kg(), big_k = 1e5;
    const double w0 = std::sqrt((k_f + big_k) / m);
    const double c_beam = 2 * p.z.beam.damping_ratio * std::sqrt(k_f * m);
    ContactLaw law = probe_at(0.5, big_k);
    law.z.damping_mn_s_per_mm = 2 * std::sqrt((k_f + big_k) * m) - c_beam;  // critical
    const double u_inf = -c.volts_per_mm(arm) * 0.5 * big_k / (big_k + k_f);
    auto e = [&](double t) {  // the closed-form Butterworth step response
      if (t <= 0) return 0.0;
      if (n == 1) return 1 - std::exp(-wc * t);
      const double z = std::sqrt(0.5), wd = wc * std::sqrt(1 - z * z);
      return 1 - std::exp(-z * wc * t) *
                     (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t));
    };
    auto crossing = [](const std::vector<double>& t, const std::vector<double>& y) {
      for (std::size_t k = 1; k < y.size(); ++k) {
        if (y[k - 1] < 0.5 && y[k] >= 0.5) {
          return t[k - 1] + (0.5 - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]);
        }
      }
      return -1.0;
    };
    const double h = 1e-5, lag = 2 / w0;
    std::vector<double> ts, measured, truth;
    for (int k = 1; k <= 10000; ++k) {  // 0.1 s
      s.advance(h, CarriageMotion{}, law);
      if (k % 10 != 0) continue;
      const double t = k * h;
      const double y = s.sample(t, 0.0).volts_z / u_inf;
      if (t >= 1e-3) {
        EXPECT_NEAR(y, e(t - lag), 5e-5) << "order " << n << " t " << t;
      }
      ts.push_back(t);
      measured.push_back(y);
      truth.push_back(e(t - lag));
    }
    const double t50 = crossing(ts, measured), t50_truth = crossing(ts, truth);
    EXPECT_NEAR(t50, t50_truth, 5e-6) << n;
    if (n == 1) {
      EXPECT_NEAR(t50_truth - lag, std::log(2.0) / wc, 5e-6);
    }
    EXPECT_GT(t50, 5e-3) << n;  // the filter's delay, not the probe's 61 µs
  }
}

// The measured noise is at the ADC output, amplifier included, so it is added after the filter
// (force_sensor.h): with no force on the beams the samples are bit for bit those without a
// filter, noise and all. (Added before the filter, a 20 Hz cutoff would remove most of it.)
TEST(ForceSensor, AmplifierLeavesTheMeasuredNoiseAsConfigured) {
  ForceSensorParams plain = reference_force_sensor(), filtered = plain;
  filtered.x.amplifier_cutoff_hz = 20.0;
  filtered.z.amplifier_cutoff_hz = 20.0;
  filtered.z.amplifier_order = 4;
  ForceSensor a(plain, 7), b(filtered, 7);
  double spread = 0.0;
  for (int k = 1; k <= 2000; ++k) {
    a.advance(1e-3, CarriageMotion{}, ContactLaw{});
    b.advance(1e-3, CarriageMotion{}, ContactLaw{});
    const ForceSample sa = a.sample(k * 1e-3, 0.0), sb = b.sample(k * 1e-3, 0.0);
    ASSERT_EQ(sa.volts_x, sb.volts_x) << k;
    ASSERT_EQ(sa.volts_z, sb.volts_z) << k;
    spread += std::fabs(sa.volts_z);
  }
  EXPECT_GT(spread, 0.0);  // there was noise to compare
}

// Initial state: steady at the starting bridge voltage (0 V, beams undeflected); reset makes
// the filter steady at the present one, after which a held deflection reads unchanged.
TEST(ForceSensor, AmplifierStartsAndResetsSteady) {
  ForceSensorParams p = quiet();
  p.z.amplifier_cutoff_hz = 5.0;
  p.z.amplifier_order = 3;
  ForceSensor s(p, 1);
  EXPECT_EQ(s.amplifier_z_v(0.0), 0.0);
  // A stiff probe, critically damped so that the beam sits still on it within 1 ms.
  ContactLaw law = probe_at(0.2, 1e5);
  law.z.damping_mn_s_per_mm = 2 * std::sqrt(1e5 * s.effective_mass_z_kg());
  s.advance(1e-3, CarriageMotion{}, law);  // the beam jumps to the probe, the filter lags
  EXPECT_LT(std::fabs(s.amplifier_z_v(0.0)), 0.05 * std::fabs(s.bridge_z_v(0.0)));
  s.reset_amplifiers(0.0);
  EXPECT_NEAR(s.amplifier_z_v(0.0), s.bridge_z_v(0.0), 1e-12);
  for (int k = 0; k < 100; ++k) s.advance(1e-3, CarriageMotion{}, law);
  EXPECT_NEAR(s.amplifier_z_v(0.0), s.bridge_z_v(0.0), 1e-9);
  // Without a filter the accessor is the bridge voltage itself.
  ForceSensor plain(quiet(), 1);
  plain.advance(1e-3, CarriageMotion{}, law);
  EXPECT_EQ(plain.amplifier_z_v(0.0), plain.bridge_z_v(0.0));
}

}  // namespace
}  // namespace ipamacs::model
