// The per-period step allocates nothing: count global allocations between the
// progress callback of the first period and that of the last one.
#include <gtest/gtest.h>

#include <string>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/rig/rig_factory.h"

long allocation_count();  // tests/controller/counting_allocator.cpp

namespace ipamacs::controller {
namespace {

struct NullLog final : LogSink {
  void write(const LogRow&) noexcept override {}
};

TEST(ControlProgramStep, AllocatesNothingPerPeriod) {
  const std::string data = std::string(IPAMACS_SOURCE_DIR) + "/data";
  for (double freq : {50.0, 1000.0}) {
    auto rig = hw::make_rig_backend(data + "/rig/wedge.toml", 1);
    ControlOptions o;
    o.frequency_hz = freq;
    ControlProgram program(load_pattern_file(data + "/patterns/wedge_force_feedback.txt"),
                           load_calibration_file(data + "/calibration/reference.calib"), o,
                           rig->handles());
    NullLog log;
    long first = -1, last = -1, calls = 0;
    program.run(log, [&](int, int, double) {
      const long now = allocation_count();
      if (first < 0) first = now;
      last = now;
      ++calls;
    });
    ASSERT_GT(calls, 100);
    EXPECT_EQ(last - first, 0) << "allocations during " << calls << " periods at " << freq << " Hz";
  }
}

}  // namespace
}  // namespace ipamacs::controller
