// ModelServoIo, and AnalogAxis in closed loop on it: the same trajectory generator, servo
// filter and drive code as model::Stage (hw/sim's stage), so the traces agree with it.
#include "hw/sim/model_servo_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "hw/analog/analog_axis.h"
#include "model/stage.h"
#include "pmd/trajectory_generator.h"

namespace ipamacs::hw {
namespace {

model::StageParams x_stage() { return model::default_stage_params(false); }

TEST(ModelServoIo, EncoderQuantisesTheStartPositionAndTheOutputClips) {
  ModelServoIoOptions o = ModelServoIoOptions::for_stage(x_stage());
  o.position_mm = 1.0;
  ModelServoIo io(o);
  EXPECT_EQ(io.counts_per_mm(), 8000.0);
  EXPECT_EQ(io.read_encoder_counts(), 8000);  // started mid-count
  EXPECT_DOUBLE_EQ(o.amplifier_gain_v_per_v, 2.4);
  io.write_command_v(50.0);
  EXPECT_EQ(io.last_command_v(), 10.0);
  EXPECT_EQ(io.drive().voltage_v(), 24.0);
  EXPECT_DOUBLE_EQ(io.time_s(), 409.6e-6);  // one tick per write
  io.safe_off();
  EXPECT_EQ(io.drive().voltage_v(), 0.0);
  EXPECT_DOUBLE_EQ(io.time_s(), 2 * 409.6e-6);
  EXPECT_THROW(io.write_command_v(std::nan("")), std::invalid_argument);
}

// 0.2 V at the armature is inside the 0.3 V dead zone: the motor never starts.
TEST(ModelServoIo, DeadZoneHoldsTheMotor) {
  ModelServoIo io(ModelServoIoOptions::for_stage(x_stage()));
  for (int k = 0; k < 500; ++k) io.write_command_v(0.2 / 2.4);
  EXPECT_EQ(io.read_encoder_counts(), 0);
  EXPECT_TRUE(io.drive().stuck());
}

struct Trace {
  std::vector<std::int64_t> counts;
  std::vector<double> commanded_mm;
};

// Runs the stage the in-process way (model::Stage) and the analog axis on ModelServoIo with
// the same parameters and gains, `ticks` cycles each, recording the encoder and the profile.
void run_both(const model::StageParams& p, double full_scale_v, long ticks, Trace& stage_trace,
              Trace& axis_trace) {
  model::Stage stage(p);
  stage.move_to(5.0, 2.0, 200.0, 200.0);
  ModelServoIo io(ModelServoIoOptions::for_stage(p, full_scale_v));
  AnalogAxis axis(io, AnalogAxisOptions::for_stage(p, p.counts_per_mm(), full_scale_v));
  axis.move_to(5.0, 2.0, 200.0, 200.0);
  for (long k = 0; k < ticks; ++k) {
    stage.step();
    axis.step();
    stage_trace.counts.push_back(stage.encoder_counts());
    stage_trace.commanded_mm.push_back(stage.commanded_position_mm());
    // The axis reads the encoder at the start of its next tick; the model has it now.
    axis_trace.counts.push_back(io.read_encoder_counts());
    axis_trace.commanded_mm.push_back(axis.commanded_position_mm());
  }
  ASSERT_FALSE(axis.faulted()) << axis.fault_message();
}

// 5 mm at 2 mm/s, 200 mm/s²: 10 ms ramps, 2.5 s + 10 ms of profile; 0.3 s more to settle.
constexpr long kTicks = static_cast<long>((2.51 + 0.3) / 409.6e-6);

// (b) With a unit-gain amplifier (full scale 24 V = the PWM supply) the armature voltage is
// duty · 24 V bit for bit, as in model::Stage: the same code runs, so the traces are identical.
TEST(AnalogAxisOnModel, UnitGainAmplifierReproducesTheStageExactly) {
  Trace s, a;
  run_both(x_stage(), 24.0, kTicks, s, a);
  ASSERT_EQ(s.counts.size(), a.counts.size());
  for (std::size_t k = 0; k < s.counts.size(); ++k) {
    ASSERT_EQ(a.commanded_mm[k], s.commanded_mm[k]) << "tick " << k;
    ASSERT_EQ(a.counts[k], s.counts[k]) << "tick " << k;
  }
}

// (b) A ±10 V output into a 2.4 V/V amplifier: the armature voltage differs from the stage's
// only by rounding (duty·10·2.4 vs duty·24, ≤ 1 ulp). That can at most shift an encoder edge
// by a cycle now and then, a one-count difference the loop then corrects; so the traces must
// agree within ±1 count (this run: identical).
TEST(AnalogAxisOnModel, TenVoltOutputFollowsTheTrapezoidAndSettles) {
  const model::StageParams p = x_stage();
  Trace s, a;
  run_both(p, 10.0, kTicks, s, a);

  // The profile is the trapezoid, exactly as the stage's generator computes it.
  pmd::TrajectoryGenerator ref(0);
  pmd::PmdUnits u = p.units;
  u.counts_per_mm = p.counts_per_mm();
  ref.move_to(40000, pmd::velocity_to_fixed(2.0, u), pmd::accel_to_fixed(200.0, u),
              pmd::accel_to_fixed(200.0, u));
  long end_tick = -1;
  std::int64_t max_dev = 0, max_err = 0;
  for (std::size_t k = 0; k < a.counts.size(); ++k) {
    ref.step();
    ASSERT_EQ(a.commanded_mm[k], static_cast<double>(ref.position_fixed()) / 65536.0 / 8000.0);
    if (end_tick < 0 && ref.motion_complete()) end_tick = static_cast<long>(k);
    max_dev = std::max(max_dev, std::abs(a.counts[k] - s.counts[k]));
    max_err = std::max(max_err, std::abs(ref.position_counts() - a.counts[k]));
  }
  std::printf(
      "max |axis − stage| = %lld counts, max following error %lld counts, profile ends at tick "
      "%ld\n",
      static_cast<long long>(max_dev), static_cast<long long>(max_err), end_tick);
  ASSERT_GT(end_tick, 0);
  EXPECT_LE(max_dev, 1);
  // Settled: from 0.2 s after the profile ends the encoder stays within ±1 count (the encoder
  // resolution, 0.125 µm) of the target.
  for (std::size_t k = static_cast<std::size_t>(end_tick + 0.2 / 409.6e-6); k < a.counts.size();
       ++k) {
    ASSERT_LE(std::abs(a.counts[k] - 40000), 1) << "tick " << k;
  }
}

AnalogAxisOptions axis_options(const model::StageParams& p) {
  AnalogAxisOptions o = AnalogAxisOptions::for_stage(p, p.counts_per_mm());
  o.realtime_priority = 0;
  return o;
}

void run_ticks(AnalogAxis& axis, double seconds, std::vector<std::int64_t>* errors = nullptr) {
  const long n = std::lround(seconds / 409.6e-6);
  for (long k = 0; k < n; ++k) {
    axis.step();
    if (errors != nullptr) errors->push_back(std::lround(axis.following_error_mm() * 8000.0));
  }
}

// (c) Velocity contouring holds the commanded speed; stop() brakes at d to rest.
TEST(AnalogAxisOnModel, SetVelocityHoldsTheSpeedAndStopBrakes) {
  const model::StageParams p = x_stage();
  ModelServoIo io(ModelServoIoOptions::for_stage(p));
  AnalogAxis axis(io, axis_options(p));
  const pmd::PmdUnits& u = axis.units();
  const double v = 1.5, d = 100.0;
  axis.set_velocity(v, 200.0, d);
  run_ticks(axis, 0.1);  // the ramp takes 7.5 ms
  ASSERT_TRUE(axis.motion_complete());
  EXPECT_EQ(axis.velocity_mm_s(), pmd::fixed_to_velocity(pmd::velocity_to_fixed(v, u), u));

  // Over 0.2 s of cruise the encoder travels what the profile does, up to the change of the
  // following error between the two instants (bounded by the band it stays in).
  const std::int64_t c0 = io.read_encoder_counts();
  const double p0 = axis.commanded_position_mm();
  std::vector<std::int64_t> errors;
  run_ticks(axis, 0.2, &errors);
  const std::int64_t c1 = io.read_encoder_counts();
  const double p1 = axis.commanded_position_mm();
  const auto [lo, hi] = std::minmax_element(errors.begin(), errors.end());
  std::printf("cruise following error %lld … %lld counts\n", static_cast<long long>(*lo),
              static_cast<long long>(*hi));
  // The profile moves exactly its 16.16 velocity per tick: 488 ticks (0.2 s rounded).
  const double v_profile = pmd::fixed_to_velocity(pmd::velocity_to_fixed(v, u), u);
  EXPECT_NEAR(p1 - p0, static_cast<double>(errors.size()) * 409.6e-6 * v_profile, 1e-9);
  EXPECT_NEAR(static_cast<double>(c1 - c0), (p1 - p0) * 8000.0,
              static_cast<double>(*hi - *lo) + 1.0);  // +1: the encoder's own quantisation
  // With the velocity feed-forward the reference gains hold the cruise error within ±1 count
  // (this deterministic run); a band wider than 2 counts means the feed-forward is broken.
  EXPECT_LE(*hi - *lo, 2);

  // Stop: v = 0 after v/d = 15 ms (plus a tick); the profile brakes v²/(2d) = 11.25 µm
  // (discrete: within one tick's travel, v·T = 0.61 µm).
  const double before = axis.commanded_position_mm();
  axis.stop(d);
  run_ticks(axis, 0.015 + 2 * 409.6e-6);
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  EXPECT_TRUE(axis.motion_complete());
  EXPECT_NEAR(axis.commanded_position_mm() - before, v * v / (2 * d), v * 409.6e-6);
  // …and the stage comes to rest on it (±1 count, as after a move).
  run_ticks(axis, 0.2);
  const std::int64_t rest = std::llround(axis.commanded_position_mm() * 8000.0);
  for (int k = 0; k < 100; ++k) {
    axis.step();
    ASSERT_LE(std::abs(axis.encoder_counts() - rest), 1);
  }
  EXPECT_FALSE(axis.faulted()) << axis.fault_message();
}

// Contouring into a soft travel limit turns into a trapezoidal stop exactly at it.
TEST(AnalogAxisOnModel, ContouringStopsAtTheTravelLimit) {
  const model::StageParams p = x_stage();
  ModelServoIo io(ModelServoIoOptions::for_stage(p));
  AnalogAxisOptions o = axis_options(p);
  o.travel = {-1.0, 1.0};
  AnalogAxis axis(io, o);
  axis.set_velocity(5.0, 200.0, 200.0);
  run_ticks(axis, 0.5);  // 1 mm at 5 mm/s: 0.2 s + ramps
  EXPECT_EQ(axis.limit_stops(), 1);
  EXPECT_EQ(axis.commanded_position_mm(), 1.0);
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  EXPECT_LE(std::abs(axis.encoder_counts() - 8000), 1);
  EXPECT_FALSE(axis.faulted()) << axis.fault_message();
  // Away from the limit contouring is free again.
  axis.set_velocity(-1.0, 200.0, 200.0);
  run_ticks(axis, 0.1);
  EXPECT_LT(axis.commanded_position_mm(), 0.91);
  EXPECT_EQ(axis.limit_stops(), 1);
}

}  // namespace
}  // namespace ipamacs::hw
