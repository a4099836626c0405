// AnalogAxis against ServoIo doubles: hand-computed filter outputs and the voltage clip, the
// following-error trip, device errors, command validation and the threaded servo loop.
#include "hw/analog/analog_axis.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hw/sim/model_servo_io.h"
#include "identification/servo_check.h"  // ServoGainEstimate only (header, no link)
#include "pmd/trajectory_generator.h"
#include "pmd/units.h"

namespace ipamacs::hw {
namespace {

// Records every output; the encoder reads whatever the test sets. Optionally fails.
class RecordingIo final : public ServoIo {
 public:
  std::int64_t read_encoder_counts() override {
    ++reads;
    if (fail_read_after >= 0 && reads > fail_read_after) throw std::runtime_error(message);
    return counts;
  }
  void write_command_v(double volts) override {
    if (fail_write) throw std::runtime_error(message);
    written.push_back(volts);
    ++writes;
  }
  double command_limit_v() const override { return limit_v; }
  void safe_off() noexcept override { ++safe_offs; }

  std::int64_t counts = 0;
  double limit_v = 10.0;
  std::vector<double> written;
  std::atomic<int> safe_offs{0};
  std::atomic<long> writes{0};  // for a test thread watching the servo thread
  long reads = 0;
  long fail_read_after = -1;  // < 0: never
  bool fail_write = false;
  std::string message = "counter read: EIO";
};

AnalogAxisOptions kp_only(std::int32_t kp) {
  AnalogAxisOptions o;
  o.gains = pmd::ServoGains{};
  o.gains.kp = kp;
  o.full_scale_v = 10.0;
  o.output_limit_v = 4.0;
  o.following_error_limit_mm = 5.0;  // 40000 counts: never in these tests
  o.realtime_priority = 0;
  return o;
}

// (a) M = kp·E with kout = 65536 and no other term; U = M/32767 · full_scale_v, clipped.
TEST(AnalogAxis, KpOnlyCommandVoltageIsHandComputedAndClipped) {
  RecordingIo io;
  AnalogAxis axis(io, kp_only(10));
  io.counts = -100;  // the profile rests at 0: E = +100 counts, M = 1000
  axis.step();
  ASSERT_EQ(io.written.size(), 1u);
  EXPECT_EQ(axis.motor_command(), 1000);
  EXPECT_EQ(io.written[0], 1000.0 / 32767.0 * 10.0);  // 0.305185 V, exactly
  EXPECT_DOUBLE_EQ(axis.following_error_mm(), 100.0 / 8000.0);

  io.counts = 37;  // E = −37, M = −370
  axis.step();
  EXPECT_EQ(axis.motor_command(), -370);
  EXPECT_EQ(io.written[1], -370.0 / 32767.0 * 10.0);

  io.counts = -1300;  // M = 13000 → 3.967 V, just inside the 4 V clip
  axis.step();
  EXPECT_EQ(io.written[2], 13000.0 / 32767.0 * 10.0);
  io.counts = -1320;  // M = 13200 → 4.028 V → clipped to 4 V
  axis.step();
  EXPECT_EQ(axis.motor_command(), 13200);
  EXPECT_EQ(io.written[3], 4.0);
  io.counts = 5000;  // M = −50000 → the filter's own limit −32767 → −10 V → −4 V
  axis.step();
  EXPECT_EQ(axis.motor_command(), -32767);
  EXPECT_EQ(io.written[4], -4.0);
  EXPECT_EQ(axis.command_v(), -4.0);
  EXPECT_FALSE(axis.faulted());
}

TEST(AnalogAxis, FullScaleWithoutClipIsTheFullScaleVoltage) {
  RecordingIo io;
  AnalogAxisOptions o = kp_only(100);
  o.output_limit_v = 10.0;
  AnalogAxis axis(io, o);
  io.counts = -1000;  // M = 100000 → 32767 → exactly +10 V
  axis.step();
  EXPECT_EQ(io.written.back(), 10.0);
}

TEST(AnalogAxis, RejectsBadOptionsAndCommands) {
  RecordingIo io;
  AnalogAxisOptions o = kp_only(1);
  o.output_limit_v = 12.0;  // the output gives at most 10 V
  EXPECT_THROW(AnalogAxis(io, o), std::invalid_argument);
  o = kp_only(1);
  o.servo_rate_hz = 0.0;
  EXPECT_THROW(AnalogAxis(io, o), std::invalid_argument);
  o = kp_only(1);
  o.gains.kout = 70000;
  EXPECT_THROW(AnalogAxis(io, o), std::invalid_argument);

  AnalogAxis axis(io, kp_only(1));
  EXPECT_THROW(axis.move_to(13.0, 1.0, 100.0, 100.0), std::invalid_argument);  // travel ±12.5
  EXPECT_THROW(axis.move_to(1.0, 16.0, 100.0, 100.0), std::invalid_argument);  // v_max 15
  EXPECT_THROW(axis.move_to(1.0, 0.0, 100.0, 100.0), std::invalid_argument);
  EXPECT_THROW(axis.set_velocity(1.0, 0.0, 100.0), std::invalid_argument);
  EXPECT_THROW(axis.stop(-1.0), std::invalid_argument);
  // 1e-9 mm/s² is far below one 1/65536 count/tick² at 2441 Hz (≈ 1.9e-3 mm/s²).
  EXPECT_THROW(axis.set_velocity(1.0, 1e-9, 100.0), std::invalid_argument);
}

// (d) A stuck stage: the encoder never moves, so E grows with the profile. The trip happens in
// the first tick whose commanded position is more than 0.5 mm = 4000 counts away.
TEST(AnalogAxis, FollowingErrorTripLatchesUntilCleared) {
  RecordingIo io;
  AnalogAxisOptions o;  // reference gains, 10 V full scale
  o.realtime_priority = 0;
  AnalogAxis axis(io, o);
  axis.move_to(5.0, 2.0, 200.0, 200.0);

  pmd::TrajectoryGenerator ref(0);
  ref.move_to(40000, pmd::velocity_to_fixed(2.0, axis.units()),
              pmd::accel_to_fixed(200.0, axis.units()), pmd::accel_to_fixed(200.0, axis.units()));
  long trip_tick = 0;
  do {
    ref.step();
    ++trip_tick;
  } while (ref.position_counts() <= 4000);
  ASSERT_GT(trip_tick, 100);  // ≈ 0.26 s at 2 mm/s

  for (long k = 1; k < trip_tick; ++k) {
    axis.step();
    ASSERT_FALSE(axis.faulted()) << "tick " << k;
  }
  EXPECT_EQ(io.safe_offs.load(), 0);
  axis.step();
  ASSERT_TRUE(axis.faulted());
  EXPECT_EQ(io.written.size(), static_cast<std::size_t>(trip_tick - 1));  // trip tick: no write
  EXPECT_EQ(io.safe_offs.load(), 1);
  EXPECT_EQ(axis.command_v(), 0.0);
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);  // profile halted
  const std::string msg = axis.fault_message();
  EXPECT_NE(msg.find("following error 0.500"), std::string::npos) << msg;
  EXPECT_NE(msg.find("limit of 0.5000 mm"), std::string::npos) << msg;

  try {
    axis.move_to(1.0, 1.0, 100.0, 100.0);
    FAIL() << "move_to did not throw while faulted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("limit of 0.5000 mm"), std::string::npos) << e.what();
  }
  EXPECT_THROW(axis.set_velocity(1.0, 100.0, 100.0), std::runtime_error);
  EXPECT_THROW(axis.stop(100.0), std::runtime_error);

  // Faulted ticks keep the output off and write nothing; the commanded position stays put.
  const double held = axis.commanded_position_mm();
  axis.step();
  axis.step();
  EXPECT_EQ(io.written.size(), static_cast<std::size_t>(trip_tick - 1));
  EXPECT_EQ(io.safe_offs.load(), 3);
  EXPECT_EQ(axis.commanded_position_mm(), held);

  // Cleared: the profile restarts at rest at the encoder, E = 0, all terms 0 → 0 V written.
  axis.clear_fault();
  EXPECT_FALSE(axis.faulted());
  EXPECT_TRUE(axis.fault_message().empty());
  axis.step();
  EXPECT_FALSE(axis.faulted());
  ASSERT_EQ(io.written.size(), static_cast<std::size_t>(trip_tick));
  EXPECT_EQ(io.written.back(), 0.0);
  EXPECT_EQ(axis.commanded_position_mm(), 0.0);
  EXPECT_NO_THROW(axis.move_to(0.01, 1.0, 100.0, 100.0));
}

// (e) Device errors latch a fault with the device's message and switch the output off.
TEST(AnalogAxis, DeviceErrorOnWriteLatchesFaultWithItsMessage) {
  RecordingIo io;
  io.fail_write = true;
  io.message = "AO write: EIO (test)";
  AnalogAxis axis(io, kp_only(10));
  axis.step();
  ASSERT_TRUE(axis.faulted());
  EXPECT_NE(axis.fault_message().find("AO write: EIO (test)"), std::string::npos);
  EXPECT_EQ(io.safe_offs.load(), 1);
  try {
    axis.move_to(1.0, 1.0, 100.0, 100.0);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("AO write: EIO (test)"), std::string::npos);
  }
  io.fail_write = false;
  axis.clear_fault();
  axis.step();
  EXPECT_FALSE(axis.faulted());
  EXPECT_EQ(io.written.size(), 1u);
}

TEST(AnalogAxis, DeviceErrorOnReadLatchesFault) {
  RecordingIo io;
  io.fail_read_after = 3;  // the constructor's read and two ticks succeed
  AnalogAxis axis(io, kp_only(10));
  axis.step();
  axis.step();
  EXPECT_FALSE(axis.faulted());
  axis.step();
  ASSERT_TRUE(axis.faulted());
  EXPECT_NE(axis.fault_message().find("counter read: EIO"), std::string::npos);
  EXPECT_EQ(io.written.size(), 2u);
  EXPECT_EQ(io.safe_offs.load(), 1);
}

TEST(AnalogAxis, StepIsRefusedWhileTheThreadRunsAndDestructorJoinsAndSwitchesOff) {
  RecordingIo io;
  {
    AnalogAxis axis(io, kp_only(10));
    axis.start();
    EXPECT_TRUE(axis.running());
    EXPECT_THROW(axis.step(), std::logic_error);
    EXPECT_THROW(axis.start(), std::logic_error);
    // Until the loop has ticked a few times (not a fixed sleep: a thread's start takes what
    // the machine gives it; 5 s is the bound of a broken loop, not a speed target).
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (io.writes.load() < 5 && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }                                  // joined here, then safe_off
  EXPECT_GT(io.written.size(), 0u);  // the loop ticked (E = 0: 0 V)
  for (double v : io.written) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(io.safe_offs.load(), 1);
}

TEST(AnalogAxis, DeviceErrorInTheServoThreadLatchesFault) {
  RecordingIo io;
  io.fail_read_after = 50;
  io.message = "counter read: device gone";
  AnalogAxis axis(io, kp_only(10));
  axis.start();
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (!axis.faulted() && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const ServoLoopSummary s = axis.stop_loop();
  ASSERT_TRUE(axis.faulted());
  EXPECT_NE(axis.fault_message().find("counter read: device gone"), std::string::npos);
  EXPECT_GE(io.safe_offs.load(), 1);
  EXPECT_EQ(io.written.size(), 49u);  // reads 2…50 were ticks that wrote
  EXPECT_GE(s.ticks, 50);
  EXPECT_FALSE(axis.running());
}

// (f) The threaded loop against the model's drive: a 0.5 mm move at 5 mm/s (0.1 s of profile
// plus settling), then a clean stop. The model advances one servo cycle per write, so the
// outcome does not depend on wall-clock jitter (only how long it takes).
TEST(AnalogAxis, ThreadedLoopMovesTheModelStageAndStopsCleanly) {
  const model::StageParams stage = model::default_stage_params(false);
  ModelServoIo io(ModelServoIoOptions::for_stage(stage));
  AnalogAxisOptions o = AnalogAxisOptions::for_stage(stage, stage.counts_per_mm());
  AnalogAxis axis(io, o);
  axis.start();
  for (const std::string& w : axis.realtime_warnings())
    std::printf("(servo thread) %s\n", w.c_str());
  axis.move_to(0.5, 5.0, 200.0, 200.0);
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(1200);
  // Settled: profile done and the encoder within ±1 count of the target (see the model test),
  // and still there 0.1 s later.
  while (std::chrono::steady_clock::now() < give_up &&
         !(axis.motion_complete() && axis.commanded_position_mm() == 0.5 &&
           std::abs(axis.encoder_counts() - 4000) <= 1)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const ServoLoopSummary s = axis.stop_loop();
  std::printf("%s\n", s.text().c_str());
  EXPECT_FALSE(axis.faulted()) << axis.fault_message();
  EXPECT_EQ(axis.commanded_position_mm(), 0.5);
  EXPECT_LE(std::abs(axis.encoder_counts() - 4000), 1);
  EXPECT_GT(s.ticks, 305);  // the profile alone: 0.1 s + 25 ms of ramps = 305 ticks
  EXPECT_EQ(s.ticks, axis.ticks());
  EXPECT_EQ(io.writes(), s.ticks);  // every tick wrote once, no fault
  EXPECT_FALSE(axis.running());
}

// A control thread commanding a new velocity every millisecond while the servo thread runs
// (the seqlock hand-over): every tick sees a whole command, the last one wins.
TEST(AnalogAxis, ThreadedLoopTakesCommandsFromAControlThread) {
  const model::StageParams stage = model::default_stage_params(false);
  ModelServoIo io(ModelServoIoOptions::for_stage(stage));
  AnalogAxis axis(io, AnalogAxisOptions::for_stage(stage, stage.counts_per_mm()));
  axis.start();
  for (int k = 0; k < 300; ++k) {
    axis.set_velocity(k % 2 == 0 ? 1.0 : 1.25, 200.0, 200.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  axis.set_velocity(0.75, 200.0, 200.0);
  const double v_profile =
      pmd::fixed_to_velocity(pmd::velocity_to_fixed(0.75, axis.units()), axis.units());
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (!(axis.motion_complete() && axis.velocity_mm_s() == v_profile) &&
         std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(axis.velocity_mm_s(), v_profile);
  axis.stop(200.0);
  while (axis.velocity_mm_s() != 0.0 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  axis.stop_loop();
  EXPECT_EQ(axis.velocity_mm_s(), 0.0);
  EXPECT_FALSE(axis.faulted()) << axis.fault_message();
  // ≈ 0.3 s at 1…1.25 mm/s (model time: the ticks that ran); the stage followed to within the
  // 8-count (1 µm) following error the 2 mm/s move shows.
  EXPECT_GT(axis.commanded_position_mm(), 0.1);
  EXPECT_NEAR(axis.position_mm(), axis.commanded_position_mm(), 0.001);
}

// A fitted estimate (identification's double-valued ServoGainEstimate) becomes the registers.
TEST(AnalogAxis, ServoGainsFromAFitAreRoundedAndClamped) {
  identification::ServoGainEstimate fit;
  fit.kp = 59.6;
  fit.ki = 400.4;
  fit.kd = 1499.5;  // halves round away from zero
  fit.kvff = -0.7;  // a slightly negative fit: the register is ≥ 0
  fit.kaff = 42000.2;
  fit.bias = -40000.0;
  pmd::ServoGains base;
  base.integration_limit = 3200;
  const pmd::ServoGains g = servo_gains_from_fit(fit, base);
  EXPECT_EQ(g.kp, 60);
  EXPECT_EQ(g.ki, 400);
  EXPECT_EQ(g.kd, 1500);
  EXPECT_EQ(g.kvff, 0);
  EXPECT_EQ(g.kaff, 42000);
  EXPECT_EQ(g.bias, -32767);
  EXPECT_EQ(g.kout, 65536);
  EXPECT_EQ(g.integration_limit, 3200);
  EXPECT_NO_THROW(g.validate());
}

}  // namespace
}  // namespace ipamacs::hw
