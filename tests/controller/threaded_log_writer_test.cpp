// The real-time log writer: the same file as the direct writer, rows never block the
// producer, and every row is either on disk or counted as dropped.
#include "controller/threaded_log_writer.h"

#include <gtest/gtest.h>

#include <fstream>
#include <optional>
#include <sstream>

#include "controller/calibration_file.h"
#include "controller/pattern_file.h"
#include "hw/loopback_rig.h"
#include "hw/testing/scripted_rig.h"

namespace ipamacs::controller {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

LogRow row(int k) {
  LogRow r;
  r.time_s = 0.02 * k;
  r.camera = k % 2;
  r.position_mm = {0.001 * k, -0.5, 2.0};
  r.force_mn = {0.1, -1.0 + 1e-3 * k};
  r.volts = {0.01, -0.24};
  return r;
}

TEST(ThreadedLogWriter, WritesTheSameFileAsTheDirectWriter) {
  const std::string a = testing::TempDir() + "direct.tsv", b = testing::TempDir() + "threaded.tsv";
  {
    LogWriter direct(a, true);
    ThreadedLogWriter threaded(b, true);
    for (int k = 0; k < 5000; ++k) {
      direct.write(row(k));
      threaded.write(row(k));
    }
    threaded.finish();
    EXPECT_EQ(threaded.rows(), 5000);
    EXPECT_EQ(threaded.dropped(), 0);
    EXPECT_TRUE(threaded.ok());
  }
  EXPECT_EQ(slurp(a), slurp(b));
}

TEST(ThreadedLogWriter, AFullRingDropsAndCountsInsteadOfBlocking) {
  const std::string p = testing::TempDir() + "small.tsv";
  ThreadedLogWriter log(p, false, 2);
  for (int k = 0; k < 20000; ++k) log.write(row(k));  // far faster than 1 ms drains
  log.finish();
  EXPECT_GT(log.dropped(), 0);
  EXPECT_EQ(log.rows() + log.dropped(), 20000);
  EXPECT_FALSE(log.ok());
}

// A run on the loopback rig (wall-clock periods) with the threaded writer: every
// period's row on disk, wake-ups recorded.
TEST(ThreadedLogWriter, RealTimeRunOnTheLoopbackRig) {
  const PatternFile patterns =
      parse_pattern_file("dt=300: fx(t)=0.5*t, fy(t)=0, fz(t)=0, videoRate=0;\n", "rt");
  const CalibrationFile calib =
      load_calibration_file(IPAMACS_SOURCE_DIR "/data/calibration/reference.calib");
  ControlOptions o;
  o.frequency_hz = 200;
  o.tare_s = 0.0;
  o.max_missed_deadlines = 0;  // as before the default became 10: every period, however late
  hw::LoopbackRig rig;
  ControlProgram program(patterns, calib, o, rig.handles());
  const std::string p = testing::TempDir() + "rt.tsv";
  ThreadedLogWriter log(p, true);
  const RunSummary s = program.run(log);
  log.finish();
  EXPECT_FALSE(s.aborted) << s.stop_reason;
  EXPECT_EQ(s.periods, 60);
  EXPECT_EQ(log.rows(), 60);
  EXPECT_GE(s.latency.samples, 60);
  EXPECT_TRUE(std::isfinite(s.latency.p99_s));
}

// N deadlines missed in a row stop the run (a clock that reports them).
TEST(ControlProgramSafety, ConsecutiveMissedDeadlinesStopTheRun) {
  struct LateClock final : hw::Clock {
    hw::Clock* inner;
    long periods = 0;
    double now_s() override { return inner->now_s(); }
    void wait_until(double t) override {
      inner->wait_until(t);
      ++periods;
    }
    long missed_streak() const override { return periods > 30 ? periods - 30 : 0; }
  };
  hw::testing::ScriptedRig rig;
  LateClock clock;
  clock.inner = &rig.clock;
  hw::RigHandles h = rig.handles();
  h.clock = &clock;
  const PatternFile patterns =
      parse_pattern_file("dt=2000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n", "late");
  ControlOptions o;
  o.max_missed_deadlines = 5;
  o.tare_s = 0.0;
  ControlProgram program(
      patterns, load_calibration_file(IPAMACS_SOURCE_DIR "/data/calibration/reference.calib"), o,
      h);
  struct Null final : LogSink {
    void write(const LogRow&) noexcept override {}
  } null;
  const RunSummary s = program.run(null);
  EXPECT_TRUE(s.aborted);
  EXPECT_NE(s.stop_reason.find("missed deadlines"), std::string::npos);
  EXPECT_LT(s.periods, 100);
}

}  // namespace
}  // namespace ipamacs::controller
