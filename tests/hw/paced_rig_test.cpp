#include "hw/paced_rig.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/rig/rig_factory.h"

namespace ipamacs::hw {
namespace {

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

struct CountRows final : controller::LogSink {
  long rows = 0;
  void write(const controller::LogRow&) noexcept override { ++rows; }
};

// `run --realtime`: the simulated rig on the wall clock. Each period sleeps to its absolute
// deadline, so the run cannot take less wall time than it simulates; the clock is the real
// one (one wake-up per period in the latency histogram); lifecycle calls reach the sim.
TEST(PacedRig, ASimulatedRunTakesAtLeastItsOwnDurationOnTheWallClock) {
  auto rig = std::make_unique<PacedRig>(make_rig_backend(kData + "/rig/reference.toml", 1));
  EXPECT_TRUE(rig->real_time());
  EXPECT_NE(std::string(rig->name()).find("paced at wall-clock speed"), std::string::npos);
  EXPECT_FALSE(rig->inner().real_time());
  rig->activate(false);
  EXPECT_EQ(rig->inner().state(), RigState::kActive);
  controller::ControlOptions o;
  o.frequency_hz = 200;
  o.tare_s = 0.05;
  controller::ControlProgram program(
      controller::parse_pattern_file("dt=300: fx(t)=0.1*t, fy(t)=0, fz(t)=0, videoRate=0;", "p"),
      controller::load_calibration_file(kData + "/calibration/reference.calib"), o, rig->handles());
  CountRows log;
  const auto start = std::chrono::steady_clock::now();
  const controller::RunSummary s = program.run(log);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  EXPECT_EQ(log.rows, 60);
  // The last period's deadline is tare + 59·T after the start: the sleeps cannot end sooner.
  EXPECT_GE(wall, o.tare_s + 59 / o.frequency_hz);
  EXPECT_GE(s.latency.samples, 60);  // real wake-ups (a simulated clock records none)
  rig->deactivate();
  EXPECT_EQ(rig->inner().state(), RigState::kInactive);
}

}  // namespace
}  // namespace ipamacs::hw
