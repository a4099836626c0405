// Faults never pass silently: a log that loses a row stops the run like any other fault,
// the log never ends mid-row, and check_program() refuses what the run could not do
// (patterns shorter than a period, force references beyond the force limit or not finite
// between the sample points).
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/log_writer.h"
#include "controller/pattern_file.h"
#include "controller/threaded_log_writer.h"
#include "hw/rig/rig_factory.h"
#include "hw/testing/scripted_rig.h"

namespace ipamacs::controller {
namespace {

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

CalibrationFile reference_calibration() {
  return load_calibration_file(kData + "/calibration/reference.calib");
}

LogRow row(int k) {
  LogRow r;
  r.time_s = 0.02 * k;
  r.position_mm = {0.001 * k, -0.5, 2.0};
  r.force_mn = {0.1, -1.0};
  r.volts = {0.01, -0.24};
  return r;
}

// Keeps the first `capacity` rows, then reports that it lost one.
struct FailingLog final : LogSink {
  explicit FailingLog(std::size_t capacity) : capacity(capacity) {}
  std::size_t capacity;
  std::vector<LogRow> rows;
  bool lost = false;
  void write(const LogRow& r) noexcept override {
    if (rows.size() < capacity) {
      rows.push_back(r);
    } else {
      lost = true;
    }
  }
  const char* failure() const noexcept override {
    return lost ? "log write failed: test" : nullptr;
  }
};

TEST(RunFaults, ALogThatLosesARowStopsTheRunAndEveryAxis) {
  hw::testing::ScriptedRig rig;
  ControlOptions o;
  o.tare_s = 0.0;
  ControlProgram program(
      parse_pattern_file("dt=2000: fx(t)=t, fy(t)=-t, fz(t)=0.5*t, videoRate=0;", "sweep.txt"),
      reference_calibration(), o, rig.handles());
  FailingLog log(40);
  const RunSummary s = program.run(log);
  EXPECT_TRUE(s.aborted);
  EXPECT_TRUE(s.log_failed);
  EXPECT_EQ(s.stop_reason, "log write failed: test");
  // Row 40 is written (and lost) one period later, in period 41: the run ends there, every
  // axis stopped.
  EXPECT_EQ(log.rows.size(), 40u);
  EXPECT_EQ(s.periods, 42);  // periods 0 … 41
  EXPECT_EQ(s.patterns_run, 0);
  EXPECT_TRUE(s.stop_failures.empty());
  for (int a = 0; a < 3; ++a) EXPECT_EQ(rig.axes[a].v, 0.0) << "axis " << a;
  EXPECT_NEAR(rig.axes[0].x, 41 * 0.02, 1e-9);  // x = t until the stop in period 41
}

TEST(LogWriter, DevFullIsAFailureNamingTheError) {
  LogWriter log("/dev/full", false);
  EXPECT_EQ(log.failure(), nullptr);
  log.write(row(0));
  ASSERT_NE(log.failure(), nullptr);
  EXPECT_STREQ(log.failure(), "log write failed: No space left on device");
  EXPECT_EQ(log.rows(), 0);
  EXPECT_FALSE(log.ok());
}

TEST(LogWriter, AHeaderThatCannotBeWrittenIsRefusedAtOnce) {
  EXPECT_THROW(LogWriter("/dev/full", true), std::runtime_error);
}

// RLIMIT_FSIZE cuts writes at a byte count that is not a row boundary: the file is cut back
// to the last complete row and nothing after the failure is written. In a child process, so
// the limit does not outlive the test.
TEST(LogWriter, AFileSizeLimitLeavesOnlyCompleteRows) {
  const std::string path = testing::TempDir() + "fsize_limit.tsv";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{1000, 1000};
    setrlimit(RLIMIT_FSIZE, &limit);
    LogWriter log(path, true);
    for (int k = 0; k < 100; ++k) log.write(row(k));
    const bool named =
        log.failure() && std::string(log.failure()) == "log write failed: File too large";
    _exit(named ? static_cast<int>(log.rows()) : 255);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const int rows = WEXITSTATUS(status);
  ASSERT_NE(rows, 255) << "no failure, or not the EFBIG one";
  std::ifstream f(path);
  std::string line, text;
  int lines = 0;
  std::getline(f, line);
  EXPECT_EQ(line[0], '#');
  while (std::getline(f, line)) {
    ++lines;
    EXPECT_EQ(std::count(line.begin(), line.end(), '\t'), 8) << line;
  }
  EXPECT_EQ(lines, rows);
  EXPECT_GT(rows, 5);
  std::ifstream raw(path, std::ios::binary);
  std::ostringstream all;
  all << raw.rdbuf();
  EXPECT_LE(all.str().size(), 1000u);
  EXPECT_EQ(all.str().back(), '\n');  // never ends mid-row
}

TEST(ThreadedLogWriter, AFailedWriteReachesTheProducer) {
  ThreadedLogWriter log("/dev/full", false);
  log.write(row(0));
  log.finish();
  ASSERT_NE(log.failure(), nullptr);
  EXPECT_STREQ(log.failure(), "log write failed: No space left on device");
}

TEST(ThreadedLogWriter, DroppedRowsAreAFailure) {
  ThreadedLogWriter log(testing::TempDir() + "dropped.tsv", false, 2);
  for (int k = 0; k < 20000; ++k) log.write(row(k));
  log.finish();
  ASSERT_GT(log.dropped(), 0);
  ASSERT_NE(log.failure(), nullptr);
  EXPECT_NE(std::string(log.failure()).find("rows dropped"), std::string::npos);
}

std::vector<CheckIssue> check(const std::string& text, const std::string& rig_file,
                              const ControlOptions& o = {}) {
  auto rig = hw::make_rig_backend(kData + "/rig/" + rig_file, 1);
  return check_program(parse_pattern_file(text, "p.txt"), reference_calibration(), o,
                       rig->handles());
}

TEST(CheckProgram, APatternShorterThanHalfAPeriodIsAnError) {
  const std::string p =
      "dt=1000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n"
      "dt=9: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n"
      "dt=10: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n";  // rounds to one 20 ms period
  const auto issues = check(p, "reference.toml");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].where, "p.txt:2:1");
  EXPECT_NE(
      issues[0].message.find("dt=9 ms is shorter than half a control period (20 ms at 50 Hz)"),
      std::string::npos)
      << issues[0].message;
  ControlOptions fast;
  fast.frequency_hz = 1000;
  EXPECT_TRUE(check(p, "reference.toml", fast).empty());
}

TEST(CheckProgram, AForceReferenceMustStayInsideTheForceLimit) {
  const std::string p = "dt=3000: fx(t)=0, fy(t)=0, fz(t)=F(-2*t), videoRate=0;";
  ControlOptions o;
  o.force_limit_mn = 4.0;
  auto issues = check(p, "wedge.toml", o);
  ASSERT_EQ(issues.size(), 1u);
  // −2t reaches −4 mN at t = 2 s, on the 1 ms grid exactly.
  EXPECT_NE(issues[0].message.find("is -4 mN at t = 2 s, not inside the force limit ±4 mN"),
            std::string::npos)
      << issues[0].message;
  o.force_limit_mn = 6.01;  // −6 mN at the end of the pattern stays inside
  EXPECT_TRUE(check(p, "wedge.toml", o).empty());
}

TEST(CheckProgram, ANotFiniteReferenceBetweenThePeriodsIsFound) {
  // NaN only for |t − 0.55| < 0.009: between the parser's 11 points and the 20 ms periods
  // (0.54 and 0.56 are finite), but on the 1 ms grid.
  const std::string p =
      "dt=1000: fx(t)=0, fy(t)=0, fz(t)=F(-1+sqrt(abs(t-0.55)-0.009)), videoRate=0;";
  const auto issues = check(p, "wedge.toml");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].message.find("is not finite at t = 0.542 s"), std::string::npos)
      << issues[0].message;
}

TEST(CheckProgram, UnknownStartPositionsSkipOnlyTheRelativeTravelCheck) {
  auto rig = hw::make_rig_backend(kData + "/rig/reference.toml", 1);
  // 20 mm of X in 5 s from wherever X stands: outside the ±12.5 mm travel from the middle.
  const PatternFile far = parse_pattern_file(
      "dt=5000: fx(t)=4*t, fy(t)=0, fz(t)=0, videoRate=0;\n"
      "dt=1000: fx(t)=abs(20), fy(t)=0, fz(t)=0, videoRate=0;",
      "p.txt");
  const auto known = check_program(far, reference_calibration(), {}, rig->handles(), true);
  const auto unknown = check_program(far, reference_calibration(), {}, rig->handles(), false);
  ASSERT_EQ(known.size(), 2u);    // formula travel (to +20 mm), abs() travel
  ASSERT_EQ(unknown.size(), 1u);  // abs() travel: absolute targets need no start position
  EXPECT_NE(unknown[0].message.find("abs(20) is outside the travel"), std::string::npos);
}

}  // namespace
}  // namespace ipamacs::controller
