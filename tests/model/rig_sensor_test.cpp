// The sensor channel's imperfections through the whole rig (issue 16): the bridge amplifier's
// low-pass (docs/model.md#amplifier) and the DAQ → host latency (docs/model.md#host-latency),
// and, with both off, the rig's results bit for bit as before they existed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "model/rig.h"
#include "model/rig_file.h"

namespace ipamacs::model {
namespace {

const std::string kReference = std::string(IPAMACS_SOURCE_DIR) + "/data/rig/reference.toml";

// FNV-1a over the bit patterns of what a run produces.
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
  }
  void add(double v) { add(&v, sizeof v); }
  void add(std::int64_t v) { add(&v, sizeof v); }
};

// The reference rig file on a 5° wedge, noise and X drift on, crosstalk and an amplifier offset
// set (so every term of the signal chain is exercised): Z presses into the wedge, X slides back
// and forth, read every 20 ms as a 50 Hz control program would. Hashes every sample, the true
// forces and the tip.
std::uint64_t golden_run(const RigParams& p) {
  Rig rig(p);
  std::vector<ForceSample> buf(4096);
  Hash hash;
  rig.move_to(Axis::kZ, -0.6, 0.5, 100.0, 100.0);
  double v = 1.0;
  for (int k = 1; k <= 150; ++k) {
    if (k >= 50 && k % 25 == 0) {
      rig.set_velocity(Axis::kX, v, 100.0, 100.0);
      v = -v;
    }
    rig.advance_to(0.02 * k);
    const std::size_t n = rig.read_samples(buf.data(), buf.size());
    for (std::size_t i = 0; i < n; ++i) {
      hash.add(buf[i].time_s);
      hash.add(buf[i].volts_x);
      hash.add(buf[i].volts_z);
      hash.add(static_cast<std::int64_t>(buf[i].code_x));
      hash.add(static_cast<std::int64_t>(buf[i].code_z));
    }
    hash.add(static_cast<std::int64_t>(n));
    hash.add(rig.true_force_x_mn());
    hash.add(rig.true_force_z_mn());
    const TipState tip = rig.tip();
    hash.add(tip.x_mm);
    hash.add(tip.z_mm);
    hash.add(tip.vz_mm_s);
  }
  return hash.h;
}

RigParams golden_params() {
  RigParams p = load_rig_params(kReference);
  p.environment.kind = EnvironmentKind::kPlane;
  p.environment.wedge_angle_deg = 5.0;
  p.environment.surface_z0_mm = -0.1;
  p.sensor.x.calibration.crosstalk = 0.02;
  p.sensor.z.calibration.crosstalk = -0.01;
  p.sensor.x.amplifier_offset_v = 0.003;
  p.sensor.x.drift = reference_drift_x();
  p.sensor.x.drift.enabled = true;
  return p;
}

// Both imperfections off (amplifier_cutoff_hz = 0, host_latency_s = 0, as in reference.toml):
// the run is bit for bit the one of commit 171e9c2, before they existed (the hash was taken
// there, with this toolchain; a different libm may change it, an intended change of the rig's
// physics must update it and say so).
TEST(RigSensor, BothOffIsBitForBitTheRigWithoutThem) {
  RigParams p = golden_params();
  ASSERT_EQ(p.sensor.x.amplifier_cutoff_hz, 0.0);
  ASSERT_EQ(p.sensor.z.amplifier_cutoff_hz, 0.0);
  ASSERT_EQ(p.sensor.host_latency_s, 0.0);
  EXPECT_EQ(golden_run(p), 0x5815abc11e3ad223ull);
}

// A sinusoidal drive of the Z carriage against a flat surface, read through the ADC: the
// complex amplitude at the drive frequency of the filtered run over that of a run without the
// filter is the amplifier's H(j·2πf). The ratio divides out everything else (the stage's
// response to the drive, the beam's 30 Hz resonance, the contact): the filter does not act back
// on the mechanics, so both runs move identically (checked). Noise off, a 24-bit ADC.
struct SineResponse {
  std::complex<double> amplitude;  // of volts_z at the drive frequency, V
  std::uint64_t mechanics_hash;
};

SineResponse drive_sine(const RigParams& p, double f_hz) {
  Rig rig(p);
  const double w = 2 * M_PI * f_hz, amp_mm = 0.1, settle_s = 1.0;
  const int periods = std::max(4, static_cast<int>(std::lround(f_hz)));  // ≥ 1 s of fit
  const double fit_s = periods / f_hz;
  rig.move_to(Axis::kZ, -0.4, 1.0, 100.0, 100.0);  // 0.3 mm into the surface at −0.1 mm, ±0.1 mm
  rig.advance_to(1.0);
  const double t0 = rig.time_s();
  std::vector<ForceSample> buf(4096);
  rig.read_samples(buf.data(), buf.size());
  // Velocity commands once a servo cycle, v = A·ω·cos ω(t − t0) at the cycle's midpoint.
  std::complex<double> sum = 0.0;
  double count = 0;
  Hash mech;
  const double t_fit0 = t0 + settle_s, t_end = t_fit0 + fit_s;
  while (rig.time_s() < t_end + 0.1) {
    const double tm = rig.time_s() + 0.5 * rig.servo_cycle_s() - t0;
    rig.set_velocity(Axis::kZ, amp_mm * w * std::cos(w * tm), 5000.0, 5000.0);
    rig.advance_to(rig.time_s() + rig.servo_cycle_s());
    mech.add(rig.true_force_z_mn());
    const std::size_t n = rig.read_samples(buf.data(), buf.size());
    for (std::size_t k = 0; k < n; ++k) {
      const double t = buf[k].time_s;
      if (t <= t_fit0 + 1e-9 || t > t_end + 1e-9) continue;  // whole periods (1 kHz divides)
      sum += buf[k].volts_z * std::exp(std::complex<double>(0.0, -w * (t - t0)));
      count += 1;
    }
  }
  return {2.0 * sum / count, mech.h};
}

RigParams sine_params() {
  RigParams p = load_rig_params(kReference);
  p.environment.kind = EnvironmentKind::kPlane;
  p.environment.wedge_angle_deg = 0.0;
  p.environment.surface_z0_mm = -0.1;
  p.sensor.noise_enabled = false;
  p.sensor.adc.bits = 24;
  return p;
}

// Tolerance (docs/model.md#amplifier): the trapezoid-held input's gain error (ωh)²/6 ≤ 1.1e-4 at
// 10 Hz (h ≤ 409.6 µs); the beam's path within a sub-interval, an effective time shift of the
// filtered samples against the unfiltered ones of ≈ 2 µs (measured: 1.0e-4 rad at 10 Hz,
// 5e-5 at 5 Hz): bounded here by 5 µs, ω·5 µs; the 24-bit LSB (1.2 µV against the ≈ 80 mV
// amplitude) and what settles or leaks into four periods at 1 Hz, 2e-5. So the gain within 3e-4
// relative, the phase within ω·5 µs + 2e-5 rad (0.018° at 10 Hz; the lag itself is 43°).
TEST(RigSensor, AmplifierGainAndPhaseThroughTheRigAreTheButterworths) {
  const RigParams plain = sine_params();
  for (double f : {1.0, 5.0, 10.0}) {
    const SineResponse ref = drive_sine(plain, f);
    ASSERT_GT(std::abs(ref.amplitude), 0.02) << f;  // the contact held: a real sine to compare
    for (int n : {1, 2, 4}) {
      RigParams p = plain;
      p.sensor.z.amplifier_cutoff_hz = 20.0;
      p.sensor.z.amplifier_order = n;
      const SineResponse got = drive_sine(p, f);
      EXPECT_EQ(got.mechanics_hash, ref.mechanics_hash) << f << " Hz, order " << n;
      const std::complex<double> h = got.amplitude / ref.amplitude;
      const double r = f / 20.0;
      const double gain = 1 / std::sqrt(1 + std::pow(r, 2 * n));
      double phase = 0;  // Butterworth sections, closed form
      for (int k = 1; k <= n / 2; ++k) {
        phase -= std::atan2(2 * std::sin((2 * k - 1) * M_PI / (2 * n)) * r, 1 - r * r);
      }
      if (n % 2 == 1) phase -= std::atan(r);
      EXPECT_NEAR(std::abs(h) / gain, 1.0, 3e-4) << f << " Hz, order " << n;
      EXPECT_NEAR(std::arg(h), phase, 2 * M_PI * f * 5e-6 + 2e-5) << f << " Hz, order " << n;
      if (n == 2) {
        std::printf(
            "order 2, 20 Hz amplifier at %4.1f Hz: phase %.4f deg (closed form %.4f), "
            "gain %.6f (closed form %.6f)\n",
            f, std::arg(h) * 180 / M_PI, phase * 180 / M_PI, std::abs(h), gain);
      }
    }
  }
}

// Host latency (docs/model.md#host-latency): after every read at host time T the host has
// exactly the samples taken at t ≤ T − L (sample n at n/rate), read at irregular instants as a
// control program's reads fall; 3.7 ms is no multiple of the 1 ms sample or 409.6 µs cycle.
TEST(RigSensor, HostLatencyMakesASampleReadableOnlyFromItsTimePlusTheLatency) {
  RigParams p = golden_params();
  p.sensor.host_latency_s = 3.7e-3;
  Rig rig(p);
  const double rate = p.sensor.sample_rate_hz;
  std::vector<ForceSample> buf(4096);
  std::size_t total = 0;
  double last = 0.0;
  for (int k = 1; k <= 200; ++k) {
    rig.advance_to(0.0137 * k);
    const double now = rig.time_s();
    const std::size_t n = rig.read_samples(buf.data(), buf.size());
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_LE(buf[i].time_s + 3.7e-3, now + 1e-12) << "read too early, at " << now;
      ASSERT_GT(buf[i].time_s, last);  // oldest first, each once
      last = buf[i].time_s;
    }
    total += n;
    // …and every sample that is due has been read: the next one is not yet readable.
    EXPECT_EQ(total, static_cast<std::size_t>(std::floor((now - 3.7e-3) * rate + 1e-9))) << now;
    EXPECT_GT(static_cast<double>(total + 1) / rate + 3.7e-3, now + 1e-12) << now;
  }
  EXPECT_EQ(rig.dropped_samples(), 0u);
}

// The latency only delays: the same samples (true time stamps, same values, bit for bit) reach
// the host as without it, each L later; the rig's physics do not see it.
TEST(RigSensor, HostLatencyDeliversTheSameSamplesLater) {
  RigParams p = golden_params();
  auto collect = [](const RigParams& params, double until_s) {
    Rig rig(params);
    std::vector<ForceSample> all, buf(4096);
    rig.move_to(Axis::kZ, -0.6, 0.5, 100.0, 100.0);
    for (int k = 1; 0.02 * k <= until_s + 1e-9; ++k) {
      rig.advance_to(0.02 * k);
      const std::size_t n = rig.read_samples(buf.data(), buf.size());
      all.insert(all.end(), buf.begin(), buf.begin() + static_cast<long>(n));
    }
    return all;
  };
  const std::vector<ForceSample> now = collect(p, 1.5);
  p.sensor.host_latency_s = 0.05;
  const std::vector<ForceSample> late = collect(p, 1.5 + 0.06);  // 1.56 − 0.05 s ≥ 1.5 s
  ASSERT_GE(late.size(), now.size());
  for (std::size_t i = 0; i < now.size(); ++i) {
    ASSERT_EQ(late[i].time_s, now[i].time_s) << i;
    ASSERT_EQ(late[i].volts_x, now[i].volts_x) << i;
    ASSERT_EQ(late[i].volts_z, now[i].volts_z) << i;
  }
}

// The buffer holds read and not-yet-readable samples alike: a FIFO of 32 that the host leaves
// for 40 ms overruns (the oldest 8 dropped); of the 32 kept (9…40 ms) those up to 40 − 10 ms
// are readable, the rest stay buffered and come on later reads.
TEST(RigSensor, HostLatencyKeepsTheBufferAndItsDroppedCount) {
  RigParams p = golden_params();
  p.sensor.host_latency_s = 0.010;
  p.sample_buffer = 32;
  Rig rig(p);
  std::vector<ForceSample> buf(64);
  rig.advance_to(0.040);  // 98 cycles: 40.14 ms, samples at 1…40 ms
  ASSERT_NEAR(rig.time_s(), 0.0401408, 1e-9);
  EXPECT_EQ(rig.dropped_samples(), 8u);
  std::size_t n = rig.read_samples(buf.data(), buf.size());
  ASSERT_EQ(n, 22u);  // 9…30 ms
  EXPECT_NEAR(buf[0].time_s, 0.009, 1e-12);
  EXPECT_NEAR(buf[n - 1].time_s, 0.030, 1e-12);
  EXPECT_EQ(rig.read_samples(buf.data(), buf.size()), 0u);  // 31 ms is not yet readable
  rig.advance_to(0.045);                                    // 45.06 ms: 41…45 ms taken
  n = rig.read_samples(buf.data(), 3);                      // `max` still limits
  ASSERT_EQ(n, 3u);
  EXPECT_NEAR(buf[0].time_s, 0.031, 1e-12);
  n = rig.read_samples(buf.data(), buf.size());
  ASSERT_EQ(n, 2u);  // 34, 35 ms
  EXPECT_NEAR(buf[1].time_s, 0.035, 1e-12);
  EXPECT_EQ(rig.dropped_samples(), 8u);
}

}  // namespace
}  // namespace ipamacs::model
