// The whole simulated rig: sensor noise through the DAQ, the weight and wedge
// environments, back-action on the drives, camera timing, determinism.
#include "model/rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "core/force_calibration.h"
#include "model/rig_file.h"
#include "tests/core/same_calibration.h"

namespace ipamacs::model {
namespace {

const std::string kReference = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/reference.toml";

// Advances the rig by duration_s and returns the DAQ samples of that stretch.
std::vector<ForceSample> run_and_collect(Rig& rig, double duration_s) {
  std::vector<ForceSample> all, buf(8192);
  rig.read_samples(buf.data(), buf.size());  // drop what came before
  const double t0 = rig.time_s();
  for (double t = t0 + 0.05; t <= t0 + duration_s + 1e-9; t += 0.05) {
    rig.advance_to(t);
    const std::size_t n = rig.read_samples(buf.data(), buf.size());
    all.insert(all.end(), buf.begin(), buf.begin() + static_cast<long>(n));
  }
  return all;
}

double stddev(const std::vector<double>& v) {
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double s = 0;
  for (double x : v) s += (x - mean) * (x - mean);
  return std::sqrt(s / (v.size() - 1));
}

// The reference numbers are written in code once (core::reference_calibration_x/z, which the
// built-in sensor defaults use); data/rig/reference.toml must carry exactly those values.
TEST(Rig, ReferenceFileSensorAgreesWithTheOneReferenceInCode) {
  const RigParams p = load_rig_params(kReference);
  core::expect_same_calibration(p.sensor.x.calibration, core::reference_calibration_x());
  core::expect_same_calibration(p.sensor.z.calibration, core::reference_calibration_z());
}

TEST(Rig, ReferenceFileDescribesTheWholeRig) {
  const RigParams p = load_rig_params(kReference);
  EXPECT_DOUBLE_EQ(p.sensor.z.calibration.a2, 0.0013044);
  EXPECT_DOUBLE_EQ(p.sensor.z.calibration.l_ofs_mm, 27.0);
  EXPECT_DOUBLE_EQ(p.sensor.x.calibration.slope_v_per_mn_mm, 0.0027836);
  EXPECT_DOUBLE_EQ(p.sensor.sample_rate_hz, 1000.0);
  EXPECT_EQ(p.sensor.adc.bits, 16);
  EXPECT_FALSE(p.sensor.x.drift.enabled);  // drift off by default
  EXPECT_FALSE(p.sensor.z.drift.enabled);
  EXPECT_DOUBLE_EQ(p.camera.motion_lag_s, 0.032);
  EXPECT_TRUE(p.stages[2].drive.vertical);
}

// Raw σ and the σ of 10-sample means of the sampled voltages, in mN at the reference
// lever arm, against the configured model: within 10 % over 10⁵ samples.
TEST(Rig, SampledNoiseMatchesTheConfiguredModel) {
  RigParams p = default_rig_params();
  Rig rig(p);
  const std::vector<ForceSample> s = run_and_collect(rig, 100.0);
  ASSERT_GE(s.size(), 100000u);
  struct Channel {
    const SensorChannelParams& params;
    bool z;
  };
  for (const Channel& c : {Channel{p.sensor.x, false}, Channel{p.sensor.z, true}}) {
    const double per_mn = c.params.calibration.volts_per_mn(c.params.calibration.lever_arm_mm(0));
    std::vector<double> raw, means;
    for (const ForceSample& x : s) raw.push_back((c.z ? x.volts_z : x.volts_x) / per_mn);
    for (size_t k = 0; k + 10 <= raw.size(); k += 10) {
      means.push_back(std::accumulate(raw.begin() + k, raw.begin() + k + 10, 0.0) / 10);
    }
    const double sigma = stddev(raw), sigma10 = stddev(means);
    SCOPED_TRACE(c.z ? "Z" : "X");
    EXPECT_NEAR(sigma, c.params.noise.sigma_mn, 0.1 * c.params.noise.sigma_mn);
    EXPECT_NEAR(sigma / sigma10, c.params.noise.mean10_reduction,
                0.1 * c.params.noise.mean10_reduction);
  }
}

TEST(Rig, SameSeedSameRunOtherSeedOtherNoise) {
  RigParams p = default_rig_params();
  p.environment.kind = EnvironmentKind::kPlane;
  p.environment.surface_z0_mm = -0.1;
  auto run = [](const RigParams& params) {
    Rig rig(params);
    rig.move_to(Axis::kZ, -0.3, 0.5, 100, 100);
    rig.set_velocity(Axis::kX, 0.2, 100, 100);
    std::vector<ForceSample> s = run_and_collect(rig, 2.0);
    return std::make_pair(s, rig.stage(Axis::kZ).drive().motor_angle_rad());
  };
  const auto a = run(p), b = run(p);
  ASSERT_EQ(a.first.size(), b.first.size());
  for (size_t k = 0; k < a.first.size(); ++k) {
    ASSERT_EQ(a.first[k].volts_z, b.first[k].volts_z) << k;
    ASSERT_EQ(a.first[k].volts_x, b.first[k].volts_x) << k;
  }
  EXPECT_EQ(a.second, b.second);  // bit-identical drive state
  p.seed = 2;
  const auto c = run(p);
  int differ = 0;
  for (size_t k = 0; k < a.first.size(); ++k) differ += a.first[k].volts_z != c.first[k].volts_z;
  EXPECT_GT(differ, static_cast<int>(a.first.size()) / 2);
}

TEST(Rig, PickedUpWeightReadsItsForceAtTheLeverArm) {
  for (double y : {0.0, -4.0}) {
    RigParams p = default_rig_params();
    p.environment.kind = EnvironmentKind::kWeight;
    p.environment.weight_mass_mg = 100.0;
    p.environment.weight_pickup_z_mm = 0.2;
    Rig rig(p);
    rig.move_to(Axis::kY, y, 2.0, 100, 100);
    rig.advance_to(3.0);
    rig.move_to(Axis::kZ, 1.0, 0.5, 100, 100);  // rises into the weight, lifts it
    run_and_collect(rig, 8.0);                  // pick-up and ringing die out
    const std::vector<ForceSample> s = run_and_collect(rig, 8.0);  // 8 s window
    double mean = 0;
    for (const ForceSample& x : s) mean += x.volts_z;
    mean /= s.size();
    const ChannelCalibration& c = p.sensor.z.calibration;
    const double weight_mn = 100e-6 * 9.81 * 1e3;
    const double expected = weight_mn * c.volts_per_mn(c.lever_arm_mm(y));  // carried: +m·g
    EXPECT_NEAR(mean, expected, 0.01 * std::fabs(expected)) << "Y " << y;
  }
}

TEST(Rig, LiftedWeightSwingsAtThePendulumFrequencyAndSettles) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.environment.kind = EnvironmentKind::kWeight;
  p.environment.weight_pickup_z_mm = 0.2;
  Rig rig(p);
  rig.move_to(Axis::kZ, 1.0, 0.5, 100, 100);
  double lift = -1;
  std::vector<double> t, fx;
  while (rig.time_s() < 8.0) {
    rig.advance_to(rig.time_s() + 1e-3);
    if (lift < 0 && rig.true_force_z_mn() > 0.97) lift = rig.time_s();
    if (lift >= 0) {
      t.push_back(rig.time_s() - lift);
      fx.push_back(rig.true_force_x_mn());
    }
  }
  ASSERT_GT(lift, 0);
  // The lateral force follows m·g·sin θ(t) once the beam's own 30 Hz ringing from the
  // sudden start (τ = 1/(ζ·ω_n) ≈ 35 ms) has gone: skip the first 0.2 s.
  std::vector<double> crossings;
  for (size_t k = 1; k < t.size() && t[k] < 2.5; ++k) {
    if (t[k] > 0.2 && (fx[k - 1] < 0) != (fx[k] < 0)) crossings.push_back(t[k]);
  }
  ASSERT_GE(crossings.size(), 4u);
  const double f = 0.5 * (crossings.size() - 1) / (crossings.back() - crossings.front());
  const double f_pendulum = std::sqrt(9.81 / 0.060) / (2 * M_PI);
  EXPECT_NEAR(f, f_pendulum, 0.03 * f_pendulum);
  // Envelope m·g·θ₀·e^{−t/τ}: peaks one second apart shrink by e^{−1}.
  auto peak = [&](double from, double to) {
    double m = 0;
    for (size_t k = 0; k < t.size(); ++k) {
      if (t[k] >= from && t[k] < to) m = std::max(m, std::fabs(fx[k]));
    }
    return m;
  };
  const double p1 = peak(0.2, 0.7), p2 = peak(1.2, 1.7), p4 = peak(3.2, 3.7);
  EXPECT_LE(p1, 0.981 * 0.05);  // never above m·g·θ₀
  EXPECT_NEAR(p2 / p1, std::exp(-1.0), 0.1 * std::exp(-1.0));
  EXPECT_LT(p4, 0.06 * 0.981 * 0.05);  // settled after the protocol's 3 s wait
}

TEST(Rig, SlidingOnTheWedgeChangesTheNormalDeflectionAtVTanAlpha) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.environment.kind = EnvironmentKind::kPlane;
  p.environment.wedge_angle_deg = 5.0;
  p.environment.surface_z0_mm = -0.1;
  Rig rig(p);
  rig.move_to(Axis::kZ, -0.5, 0.5, 100, 100);
  rig.advance_to(2.0);
  const double v = 0.5;
  rig.set_velocity(Axis::kX, v, 100, 100);
  rig.advance_to(2.5);
  const double w0 = rig.sensor().deflection_z_mm(), t0 = rig.time_s();
  const double z0 = rig.stage(Axis::kZ).carriage_position_mm();
  rig.advance_to(3.5);
  const double rate = (rig.sensor().deflection_z_mm() - w0) / (rig.time_s() - t0);
  const double carriage = rig.stage(Axis::kZ).carriage_position_mm() - z0;
  EXPECT_LT(std::fabs(carriage), 2.0 / 8000);  // Z held (within 2 counts)
  const double expected = v * std::tan(5.0 * M_PI / 180.0);
  EXPECT_NEAR(rate, expected, 0.03 * expected);
  // The contact forces act back on the drives that push.
  // (set from the beam force at the start of the last servo cycle, so within 0.1 %)
  EXPECT_NEAR(rig.stage(Axis::kZ).drive().external_force_n(), -1e-3 * rig.true_force_z_mn(),
              1e-3 * 1e-3 * std::fabs(rig.true_force_z_mn()));
  EXPECT_NEAR(rig.stage(Axis::kX).drive().external_force_n(), -1e-3 * rig.true_force_x_mn(),
              1e-3 * 1e-3 * std::fabs(rig.true_force_z_mn()));
  EXPECT_LT(rig.true_force_z_mn(), -1.0);  // pressing reads negative
}

TEST(Rig, TriggerEdgesAndTheMotionLag) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  Rig rig(p);
  rig.advance_to(0.5);
  const double t0 = rig.time_s();
  rig.start_trigger(50.0, 1.0);
  rig.set_velocity(Axis::kX, 1.0, 1000, 1000);  // issued with the trigger start
  double first_motion = -1;
  while (rig.time_s() < t0 + 1.5) {
    rig.advance_to(rig.time_s() + 1e-4);
    if (first_motion < 0 && rig.stage(Axis::kX).commanded_velocity_mm_s() != 0.0) {
      first_motion = rig.time_s();
    }
  }
  std::vector<double> edges(200);
  edges.resize(rig.read_trigger_edges(edges.data(), edges.size()));
  ASSERT_EQ(edges.size(), 50u);
  for (size_t k = 0; k < edges.size(); ++k) EXPECT_NEAR(edges[k], t0 + k / 50.0, 1e-9);
  EXPECT_NEAR(first_motion - t0, 0.032, 2 * rig.servo_cycle_s());
  // Without the lag the stage acts at once.
  p.camera.motion_lag_s = 0.0;
  Rig prompt(p);
  prompt.advance_to(0.5);
  prompt.start_trigger(50.0, 1.0);
  prompt.set_velocity(Axis::kX, 1.0, 1000, 1000);
  prompt.advance_to(prompt.time_s() + 1e-4);
  EXPECT_NE(prompt.stage(Axis::kX).commanded_velocity_mm_s(), 0.0);
}

// The command path (model/command_path.h) inside the rig: a command issued at a cycle start
// with latency L acts n = ⌈L/T_c⌉ cycles later, so the whole motion is the prompt rig's shifted
// by exactly n cycles (the drive, sensor and environment are time-invariant and at rest before
// it: bit-identical samples of the trajectory, shifted).
TEST(Rig, ACommandLatencyShiftsTheMotionByWholeServoCycles) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  const double cycle = p.stages[0].units.cycle_s;
  for (const double latency : {0.5 * cycle, 3.0 * cycle, 0.0123}) {
    SCOPED_TRACE(latency);
    const long n = static_cast<long>(std::ceil(latency / cycle - 1e-9));
    RigParams late_p = p;
    late_p.command_path.latency_s = latency;
    Rig prompt(p), late(late_p);
    prompt.advance_to(0.1);
    late.advance_to(0.1);
    prompt.move_to(Axis::kX, 0.2, 2.0, 100, 100);
    late.move_to(Axis::kX, 0.2, 2.0, 100, 100);
    std::vector<double> xp, xl;
    for (int k = 0; k < 600 + n; ++k) {
      prompt.advance_to(prompt.time_s() + cycle);
      late.advance_to(late.time_s() + cycle);
      xp.push_back(prompt.stage(Axis::kX).carriage_position_mm());
      xl.push_back(late.stage(Axis::kX).carriage_position_mm());
    }
    for (long k = 0; k < n; ++k) EXPECT_EQ(xl[k], xl[0]) << "moved before the latency, cycle " << k;
    for (std::size_t k = 0; k + n < xl.size(); ++k) {
      ASSERT_NEAR(xl[k + n], xp[k], 1e-12) << "cycle " << k;  // rounding of the time only
    }
    EXPECT_GT(xp.back(), 0.1);  // it did move
  }
}

// Jitter: each command acts within [t + L, t + L + J + T_c) (the cycle after its arrival), in
// issue order; seeded, so the same rig file repeats it.
TEST(Rig, CommandJitterStaysInsideItsWindowAndRepeats) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.command_path.latency_s = 0.002;
  p.command_path.jitter_s = 0.003;
  const double cycle = p.stages[0].units.cycle_s;
  auto acting_delays = [&] {
    Rig rig(p);
    std::vector<double> delays;
    double v = 0.0;
    for (int k = 0; k < 40; ++k) {
      rig.advance_to(0.05 + 0.02 * k);
      v = v == 1.0 ? 2.0 : 1.0;
      const double issued = rig.time_s();
      const double before = rig.stage(Axis::kY).commanded_velocity_mm_s();
      rig.set_velocity(Axis::kY, v, 1e4, 1e4);  // 4 mm/s per cycle: the change shows at once
      while (rig.stage(Axis::kY).commanded_velocity_mm_s() == before) {
        rig.advance_to(rig.time_s() + cycle);
      }
      delays.push_back(rig.time_s() - issued);
    }
    return delays;
  };
  const std::vector<double> a = acting_delays(), b = acting_delays();
  EXPECT_EQ(a, b);
  double lo = 1e9, hi = -1e9;
  for (double d : a) {
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  // The stage reports a command one cycle after it acts (it steps, then we look).
  EXPECT_GE(lo, 0.002);
  EXPECT_LE(hi, 0.002 + 0.003 + 2 * cycle + 1e-9);
  EXPECT_GT(hi - lo, 0.001);  // the jitter spreads them (40 draws of U[0, 3 ms))
}

// Two commands to one axis in one cycle: only the later acts (the card's registers).
TEST(Rig, TheLaterOfTwoCommandsActingInOneCycleWins) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.command_path.latency_s = 0.001;
  Rig rig(p);
  rig.advance_to(0.1);
  rig.set_velocity(Axis::kX, 3.0, 1e4, 1e4);
  rig.set_velocity(Axis::kX, -1.0, 1e4, 1e4);
  rig.advance_to(0.2);
  EXPECT_LT(rig.stage(Axis::kX).commanded_velocity_mm_s(), 0.0);
  EXPECT_LT(rig.stage(Axis::kX).carriage_position_mm(), 0.0);  // never went +
}

// The first servo-cycle end at which X has a commanded velocity, stepping cycle by cycle until
// `until_s` (-1: none by then).
double first_x_motion_s(Rig& rig, double until_s) {
  while (rig.time_s() < until_s) {
    rig.advance_to(rig.time_s() + rig.servo_cycle_s());
    if (rig.stage(Axis::kX).commanded_velocity_mm_s() != 0.0) return rig.time_s();
  }
  return -1.0;
}

// The camera hold and a latency together: a command issued with the trigger start acts at the
// first cycle after both the lag and its own latency.
TEST(Rig, TheCameraHoldAndTheLatencyCombine) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.command_path.latency_s = 0.040;  // longer than the 32 ms lag: the latency decides
  Rig rig(p);
  rig.advance_to(0.5);
  const double t0 = rig.time_s();
  rig.start_trigger(50.0, 1.0);
  rig.set_velocity(Axis::kX, 1.0, 1000, 1000);
  const double first = first_x_motion_s(rig, t0 + 0.2);
  EXPECT_NEAR(first - t0, 0.040, 2 * rig.servo_cycle_s());
}

// --trigger-with-motion issues the first command just before the trigger start: with a latency
// that command is still in flight then, and the axis counts as under way (exempt from the hold):
// it acts after its latency, not after the 32 ms lag.
TEST(Rig, ACommandInFlightAtTheTriggerStartIsNotHeld) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.command_path.latency_s = 0.005;
  Rig rig(p);
  rig.advance_to(0.5);
  const double t0 = rig.time_s();
  rig.set_velocity(Axis::kX, 1.0, 1000, 1000);  // issued first, then the trigger
  rig.start_trigger(50.0, 1.0);
  const double first = first_x_motion_s(rig, t0 + 0.2);
  EXPECT_NEAR(first - t0, 0.005, 2 * rig.servo_cycle_s());
}

}  // namespace
}  // namespace ipamacs::model
