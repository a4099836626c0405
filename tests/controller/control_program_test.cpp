// The control program end to end: on the simulated rig (hw/sim, fixed seed) and on a
// minimal scripted test double, through the same hardware boundary.
#include "controller/control_program.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/log_writer.h"
#include "controller/pattern_file.h"
#include "hw/forwarding_axis.h"
#include "hw/rig/rig_factory.h"
#include "hw/sim/sim_rig.h"
#include "hw/testing/scripted_rig.h"
#include "model/rig_file.h"

namespace ipamacs::controller {
namespace {

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

struct MemoryLog final : LogSink {
  std::vector<LogRow> rows;
  void write(const LogRow& r) noexcept override { rows.push_back(r); }
};

CalibrationFile reference_calibration() {
  return load_calibration_file(kData + "/calibration/reference.calib");
}

double r_squared(const std::vector<double>& y, const std::vector<double>& y_hat) {
  double mean = 0, e2 = 0, y2 = 0;
  for (double v : y) mean += v;
  mean /= y.size();
  for (size_t k = 0; k < y.size(); ++k) {
    e2 += (y[k] - y_hat[k]) * (y[k] - y_hat[k]);
    y2 += y[k] * y[k];
  }
  const double n = static_cast<double>(y.size());
  return 1.0 - (e2 / n) / (y2 / n - mean * mean);  // docs/protocols.md#r2
}

TEST(ControlProgram, SawtoothAt50HzTracksTheIdeal) {
  auto rig = hw::make_rig_backend(kData + "/rig/reference.toml", 1);
  ControlProgram program(load_pattern_file(kData + "/patterns/sawtooth.txt"),
                         reference_calibration(), ControlOptions{}, rig->handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  ASSERT_EQ(log.rows.size(), 450u);  // one row per period
  std::vector<double> x, ideal;
  for (const LogRow& r : log.rows) {
    const double t = r.time_s;
    const int leg = static_cast<int>(t);
    const double u = t - leg;
    x.push_back(r.position_mm[0]);
    ideal.push_back(leg % 2 == 0 ? 0.5 * u : 0.5 - 0.5 * u);
  }
  const double r2 = r_squared(x, ideal);
  EXPECT_GE(r2, 0.99);
  RecordProperty("r_squared", std::to_string(r2));
  for (size_t k = 1; k < log.rows.size(); ++k) {
    EXPECT_NEAR(log.rows[k].time_s - log.rows[k - 1].time_s, 0.02, 1e-12);
  }
}

TEST(ControlProgram, AbsoluteMovesReachTheirTargetsWithinOneMicrometre) {
  auto rig = hw::make_rig_backend(kData + "/rig/reference.toml", 1);
  ControlProgram program(load_pattern_file(kData + "/patterns/sawtooth_absolute.txt"),
                         reference_calibration(), ControlOptions{}, rig->handles());
  MemoryLog log;
  program.run(log);
  // The first row of each pattern shows where the previous one ended.
  for (int leg = 1; leg < 9; ++leg) {
    const LogRow& r = log.rows[static_cast<size_t>(leg) * 50];
    const double target = leg % 2 == 1 ? 0.5 : 0.0;
    EXPECT_NEAR(r.position_mm[0], target, 0.001) << "end of leg " << leg;
  }
}

TEST(ControlProgram, ForceFeedbackOnTheWedgeHoldsMinusOneMilliNewton) {
  auto rig = hw::make_rig_backend(kData + "/rig/wedge.toml", 1);
  ControlProgram program(load_pattern_file(kData + "/patterns/wedge_force_feedback.txt"),
                         reference_calibration(), ControlOptions{}, rig->handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  double worst = 0;
  for (const LogRow& r : log.rows) {
    if (r.time_s >= 6.0 && r.time_s < 7.0) worst = std::max(worst, std::fabs(r.force_mn[1] + 1.0));
  }
  // After the approach transient (contact at ≈ 1.1 s, the integral of the approach
  // pulls the force back from −1.5 mN with the published Ti), standing 6–7 s:
  EXPECT_LT(worst, 0.1) << "while standing on the wedge (6–7 s)";
  // Camera frames while sliding (2 × 2 s at 50 Hz), flagged in column 2.
  EXPECT_EQ(s.trigger_edges, 200);
  int flagged = 0;
  for (const LogRow& r : log.rows) flagged += r.camera;
  EXPECT_EQ(flagged, 200);
}

TEST(ControlProgram, ForceLimitStopsTheRunAndLeavesACompleteLog) {
  auto rig = hw::make_rig_backend(kData + "/rig/wedge.toml", 1);
  const PatternFile p =
      parse_pattern_file("dt=5000: fx(t)=0, fy(t)=0, fz(t)=-2*t, videoRate=0;", "press.txt");
  ControlOptions o;
  o.force_limit_mn = 2.0;
  ControlProgram program(p, reference_calibration(), o, rig->handles());
  const std::string path = ::testing::TempDir() + "/limit.tsv";
  RunSummary s;
  {
    LogWriter log(path, true);
    s = program.run(log);
  }
  EXPECT_TRUE(s.aborted);
  EXPECT_EQ(s.stop_reason, "normal force above the force limit");
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line + "\n", LogWriter::header_line());
  long rows = 0;
  double last_force = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::vector<double> v;
    double x;
    while (fields >> x) v.push_back(x);
    ASSERT_EQ(v.size(), 9u) << line;
    EXPECT_NEAR(v[0], rows * 0.02, 1e-6);
    last_force = v[6];
    ++rows;
  }
  EXPECT_EQ(rows, s.periods);
  EXPECT_LT(last_force, -2.0);  // the row that tripped the limit is there
}

TEST(ControlProgram, AGivenZeroPositionIsTheOriginOfTargetsAndLog) {
  auto rig = hw::make_rig_backend(kData + "/rig/reference.toml", 1);
  const PatternFile p = parse_pattern_file(
      "dt=1000: fx(t)=abs(0.5), fy(t)=0, fz(t)=abs(-1), videoRate=0;\n"
      "dt=200: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;",
      "zero.txt");
  ControlOptions o;
  o.zero_mm = std::array<double, 3>{2.0, 0.0, 1.0};
  ControlProgram program(p, reference_calibration(), o, rig->handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  EXPECT_NEAR(log.rows.front().position_mm[0], 0.0, 0.001);  // starts at the new origin
  EXPECT_NEAR(log.rows.back().position_mm[0], 0.5, 0.001);
  EXPECT_NEAR(log.rows.back().position_mm[2], -1.0, 0.001);
  EXPECT_NEAR(rig->handles().axes[0]->position_mm(), 2.5, 0.001);  // in the axis frame
  EXPECT_NEAR(rig->handles().axes[2]->position_mm(), 0.0, 0.001);
  // Travel limits follow the zero: abs(12) is outside when zero is at +2.
  const PatternFile far =
      parse_pattern_file("dt=1000: fx(t)=abs(12), fy(t)=0, fz(t)=0, videoRate=0;", "far.txt");
  EXPECT_FALSE(check_program(far, reference_calibration(), o, rig->handles()).empty());
}

TEST(ControlProgram, SoftTravelLimitIsNeverCrossed) {
  // Force feedback in free space drives Z down at the force-velocity limit until the
  // travel ends; the command is clipped so the stage brakes and stops inside.
  for (double freq : {50.0, 1000.0}) {
    auto rig = hw::make_rig_backend(kData + "/rig/reference.toml", 1);
    const PatternFile p =
        parse_pattern_file("dt=3000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;", "free_fall.txt");
    ControlOptions o;
    o.frequency_hz = freq;
    ControlProgram program(p, reference_calibration(), o, rig->handles());
    MemoryLog log;
    const RunSummary s = program.run(log);
    double lowest = 0;
    for (const LogRow& r : log.rows) lowest = std::min(lowest, r.position_mm[2]);
    EXPECT_GE(lowest, -12.5) << freq << " Hz";
    EXPECT_LT(lowest, -12.45) << freq << " Hz";  // it did get there
    EXPECT_GT(s.limit_events, 0);
    EXPECT_EQ(s.first_limit_axis, 2);
    EXPECT_EQ(s.first_limit_what, "travel limit");
  }
}

// The profile acceleration the host sets per mode ([stage] formula_acceleration_mm_s2,
// force_acceleration_mm_s2; 0: acceleration_mm_s2): every command of a formula pattern goes with
// the formula acceleration, of a force pattern with the force acceleration, and an absolute move
// with the default. Recorded at the boundary, so exact.
class AccelerationTap final : public hw::ForwardingAxis {
 public:
  using ForwardingAxis::ForwardingAxis;
  void move_to(double x, double v, double a, double d) override {
    seen.push_back(a);
    seen_d.push_back(d);
    inner().move_to(x, v, a, d);
  }
  void set_velocity(double v, double a, double d) override {
    seen.push_back(a);
    seen_d.push_back(d);
    inner().set_velocity(v, a, d);
  }
  std::vector<double> seen, seen_d;
};

TEST(ControlProgram, EachModeCommandsWithItsOwnProfileAcceleration) {
  model::RigParams p = model::load_rig_params(kData + "/rig/reference.toml");
  for (auto& st : p.stages) {
    st.formula_acceleration_mm_s2 = 40.0;
    st.force_acceleration_mm_s2 = 90.0;
  }
  hw::SimRig sim(p);
  hw::RigHandles h = sim.handles();
  std::array<std::unique_ptr<AccelerationTap>, 3> taps;
  for (int a = 0; a < 3; ++a) {
    taps[a] = std::make_unique<AccelerationTap>(*h.axes[a]);
    h.axes[a] = taps[a].get();
  }
  const char* text =
      "dt=200: fx(t)=0.05*sin(20*t), fy(t)=abs(0.02), fz(t)=F(0), videoRate=0;\n"
      "dt=200: fx(t)=abs(0.01), fy(t)=0.01*t, fz(t)=F(0), videoRate=0;\n";
  ControlProgram program(parse_pattern_file(text, "modes"), reference_calibration(),
                         ControlOptions{}, h);
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  // X: formula, then one absolute move; Y: one absolute move, then formula; Z: force.
  for (int a = 0; a < 3; ++a) {
    ASSERT_FALSE(taps[a]->seen.empty()) << "axis " << a;
    EXPECT_EQ(taps[a]->seen, taps[a]->seen_d) << "deceleration = acceleration, axis " << a;
  }
  const std::vector<double>& x = taps[0]->seen;
  const std::vector<double>& y = taps[1]->seen;
  EXPECT_EQ(x.front(), 40.0);
  EXPECT_EQ(x.back(), 200.0);  // the absolute move of the second pattern
  EXPECT_EQ(y.front(), 200.0);
  EXPECT_EQ(y.back(), 40.0);
  for (double a : taps[2]->seen) EXPECT_EQ(a, 90.0);
  EXPECT_EQ(std::count(x.begin(), x.end(), 200.0), 1);
  EXPECT_EQ(std::count(y.begin(), y.end(), 200.0), 1);
}

TEST(RigBackend, TheRigFileChoosesTheBackend) {
  const std::string path = ::testing::TempDir() + "/gcs_rig.toml";
  {
    std::ofstream f(path);
    f << "[rig]\nbase = \"" << kData << "/rig/reference.toml\"\nbackend = \"gcs\"\n";
  }
  try {
    hw::make_rig_backend(path);
    FAIL() << "a [rig] backend other than sim/loopback must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("[rig] backend = \"gcs\" is not known"), std::string::npos)
        << e.what();
  }
  EXPECT_STREQ(hw::make_rig_backend(kData + "/rig/wedge.toml")->name(), "simulated rig");
}

TEST(ControlProgram, CheckFindsProblemsBeforeAnythingMoves) {
  auto rig = hw::make_rig_backend(kData + "/rig/reference.toml", 1);
  const PatternFile p = parse_pattern_file(
      "dt=1000: fx(t)=abs(20), fy(t)=F(1), fz(t)=0, videoRate=0;\n"
      "dt=1000: fx(t)=30*t, fy(t)=0, fz(t)=0, videoRate=0;\n"
      "dt=20000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=100;\n",
      "bad.txt");
  const auto issues = check_program(p, reference_calibration(), ControlOptions{}, rig->handles());
  std::string all;
  for (const auto& i : issues) all += i.text() + "\n";
  EXPECT_NE(all.find("bad.txt:1:"), std::string::npos) << all;
  EXPECT_NE(all.find("outside the travel"), std::string::npos) << all;
  EXPECT_NE(all.find("no force channel along y"), std::string::npos) << all;
  EXPECT_NE(all.find("above the axis limit"), std::string::npos) << all;
  EXPECT_NE(all.find("trigger buffer"), std::string::npos) << all;
  EXPECT_THROW(ControlProgram(p, reference_calibration(), ControlOptions{}, rig->handles()),
               std::invalid_argument);
  const double x_before = rig->handles().axes[0]->position_mm();
  EXPECT_EQ(x_before, 0.0);
}

// A period that starts more than one period after its deadline (a busy machine) can already
// read the camera edges of the periods after it; each edge must still flag the row its time
// falls in, not the late one (which would merge two frames into one row and leave the next
// rows unflagged: 50 edges in 46 rows, seen on the software board under load).
TEST(ControlProgram, EachTriggerEdgeFlagsTheRowItsTimeFallsInAlsoAfterALatePeriod) {
  struct LateRig {
    hw::testing::ScriptedRig scripted;
    struct Clock final : hw::Clock {
      hw::Clock* inner = nullptr;
      int calls = 0, late_call = 0;
      double late_at_s = -1;
      double now_s() override { return inner->now_s(); }
      void wait_until(double t_s) override {
        if (++calls == late_call) {
          inner->wait_until(t_s + 0.05);  // 2.5 periods late; the next two run at once
          late_at_s = inner->now_s();
        } else {
          inner->wait_until(t_s);
        }
      }
    } clock;
    // A pulse train on the run's clock: edge k at start + 5 ms + k/rate, readable once the
    // clock has passed it (a hardware counter's edges, as hw/comedi's trigger gives them).
    struct Camera final : hw::CameraTrigger {
      hw::Clock* clock = nullptr;
      double t0 = 0, period = 0, end = -1;
      long next = 0;
      void start(double rate_hz, double duration_s) override {
        if (rate_hz <= 0) return;
        t0 = clock->now_s() + 0.005;
        period = 1.0 / rate_hz;
        end = clock->now_s() + duration_s;
        next = 0;
      }
      void stop() override { end = -1; }
      std::size_t read_edges(double* out, std::size_t max) override {
        std::size_t n = 0;
        for (double e = t0 + next * period; n < max && e < end && e <= clock->now_s();
             e = t0 + next * period) {
          out[n++] = e;
          ++next;
        }
        return n;
      }
    } camera;
    explicit LateRig(int late_call) {
      clock.inner = &scripted.clock;
      clock.late_call = late_call;
      camera.clock = &clock;
    }
    hw::RigHandles handles() {
      hw::RigHandles h = scripted.handles();
      h.clock = &clock;
      h.camera = &camera;
      return h;
    }
  };
  const PatternFile p =
      parse_pattern_file("dt=1000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=50;", "late.txt");
  ControlOptions o;
  o.tare_s = 0.0;
  LateRig rig(20);
  ControlProgram program(p, reference_calibration(), o, rig.handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  ASSERT_EQ(log.rows.size(), 50u);
  ASSERT_GT(rig.clock.late_at_s, rig.camera.t0 + 0.1);  // the late period was in the pattern
  EXPECT_EQ(s.trigger_edges, 50);
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    EXPECT_EQ(log.rows[k].camera, 1) << "row " << k << " (" << log.rows[k].time_s << " s)";
  }
}

TEST(ControlProgram, SameCodeRunsOnAScriptedTestDouble) {
  hw::testing::ScriptedRig rig;
  const PatternFile p =
      parse_pattern_file("dt=1000: fx(t)=2*t, fy(t)=abs(0.3), fz(t)=0, videoRate=0;", "double.txt");
  ControlOptions o;
  o.tare_s = 0.0;  // the double's voltage is a constant force, not an offset
  ControlProgram program(p, reference_calibration(), o, rig.handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_EQ(log.rows.size(), 50u);
  // Ideal axis with instant velocity: x follows 2·t exactly, one period behind.
  for (size_t k = 0; k < log.rows.size(); ++k) {
    EXPECT_NEAR(log.rows[k].position_mm[0], 2.0 * 0.02 * k, 1e-8) << k;  // rounding only
  }
  EXPECT_NEAR(rig.axes[1].x, 0.3, 1e-9);
  // −0.2431 V reads −1 mN at the Z lever arm of 27 mm (U/F = 0.2431 V/mN); as Y moves
  // the lever arm, and with it U/F = slope·(27 + y) + offset, follows.
  for (size_t k : {size_t{1}, size_t{10}, size_t{49}}) {  // row 0: no samples yet
    const double y = log.rows[k].position_mm[1];
    EXPECT_NEAR(log.rows[k].force_mn[1], -0.2431006 / (0.0052878 * (27.0 + y) + 0.10033), 1e-9)
        << k;
  }
  EXPECT_NEAR(log.rows[1].force_mn[1], -1.0, 1e-3);
  EXPECT_FALSE(s.aborted);
}

// ---- Safety: every stop path halts every axis, stops the trigger, keeps the log ----------

// Counts stop() calls; throws from position_mm() after `fail_after` readings (a device that
// goes away), from stop() too if `stop_fails`.
class FailingAxis final : public hw::ForwardingAxis {
 public:
  using ForwardingAxis::ForwardingAxis;
  void stop(double d) override {
    ++stops;
    if (stop_fails) throw std::runtime_error("link lost (stop)");
    inner().stop(d);
  }
  double position_mm() const override {
    if (fail_after >= 0 && readings++ >= fail_after) throw std::runtime_error("link lost");
    return ForwardingAxis::position_mm();
  }
  double following_error_mm() const override { return following_error; }
  int stops = 0;
  long fail_after = -1;
  mutable long readings = 0;
  bool stop_fails = false;
  double following_error = 0.0;
};

struct SafetyRig {
  hw::testing::ScriptedRig scripted;
  std::array<std::unique_ptr<FailingAxis>, 3> axes;
  struct Camera final : hw::CameraTrigger {
    void start(double, double) override { ++starts; }
    void stop() override { ++stops; }
    std::size_t read_edges(double*, std::size_t) override { return 0; }
    int starts = 0, stops = 0;
  } camera;
  SafetyRig() {
    for (int a = 0; a < 3; ++a) axes[a] = std::make_unique<FailingAxis>(scripted.axes[a]);
  }
  hw::RigHandles handles() {
    hw::RigHandles h = scripted.handles();
    for (int a = 0; a < 3; ++a) h.axes[a] = axes[a].get();
    h.camera = &camera;
    return h;
  }
  void expect_all_stopped() const {
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(axes[a]->stops, 1) << "axis " << a;
      EXPECT_EQ(scripted.axes[a].v, 0.0) << "axis " << a;
    }
    EXPECT_GE(camera.stops, 1);
  }
};

const PatternFile& sweep_pattern() {
  static const PatternFile p =
      parse_pattern_file("dt=2000: fx(t)=t, fy(t)=-t, fz(t)=0.5*t, videoRate=25;", "sweep.txt");
  return p;
}

TEST(ControlProgramSafety, AStopRequestHaltsEveryAxisAtTheNextPeriod) {
  SafetyRig rig;
  std::atomic<int> request{0};
  ControlOptions o;
  o.tare_s = 0.0;
  o.stop_request = &request;
  ControlProgram program(sweep_pattern(), reference_calibration(), o, rig.handles());
  MemoryLog log;
  const RunSummary s = program.run(log, [&](int, int, double t) {
    if (t >= 0.5 - 1e-9) request.store(SIGINT);  // after the row of 0.48 s
  });
  EXPECT_TRUE(s.aborted);
  EXPECT_EQ(s.stop_reason, "interrupted (SIGINT)");
  EXPECT_EQ(s.stop_signal, SIGINT);
  rig.expect_all_stopped();
  // Rows 0 … 0.48 s ran, plus the period that saw the request: 26 rows, the last at 0.50 s.
  ASSERT_EQ(log.rows.size(), 26u);
  EXPECT_NEAR(log.rows.back().time_s, 0.50, 1e-12);
  EXPECT_EQ(s.periods, 26);
  EXPECT_TRUE(s.stop_failures.empty());
}

TEST(ControlProgramSafety, AFollowingErrorBeyondTheLimitStopsTheRun) {
  SafetyRig rig;
  ControlOptions o;
  o.tare_s = 0.0;
  o.following_error_limit_mm = 0.1;
  ControlProgram program(sweep_pattern(), reference_calibration(), o, rig.handles());
  MemoryLog log;
  const RunSummary s = program.run(log, [&](int, int, double t) {
    rig.axes[1]->following_error = t >= 0.2 - 1e-9 ? 0.1000001 : 0.1;  // exactly at: fine
  });
  EXPECT_TRUE(s.aborted);
  EXPECT_EQ(s.stop_reason, "Y axis: following error above its limit");
  rig.expect_all_stopped();
  EXPECT_EQ(log.rows.size(), 11u);  // 0 … 0.18 s, then 0.20 s trips
}

TEST(ControlProgramSafety, ADeviceErrorStopsTheOtherAxesAndKeepsTheLog) {
  SafetyRig rig;
  rig.axes[2]->fail_after = 30;  // Z's link goes on its 31st reading
  rig.axes[2]->stop_fails = true;
  ControlOptions o;
  o.tare_s = 0.0;
  ControlProgram program(sweep_pattern(), reference_calibration(), o, rig.handles());
  rig.axes[2]->readings = 0;  // the check before the run read the start position
  MemoryLog log;
  const RunSummary s = program.run(log);
  EXPECT_TRUE(s.aborted);
  EXPECT_EQ(s.stop_reason, "device error: link lost");
  // X and Y were stopped although Z's stop failed; the failure is reported, not hidden.
  for (int a : {0, 1}) {
    EXPECT_GE(rig.axes[a]->stops, 1);
    EXPECT_EQ(rig.scripted.axes[a].v, 0.0);
  }
  EXPECT_EQ(rig.axes[2]->stops, 1);
  EXPECT_EQ(s.stop_failures, "Z axis: link lost (stop)");
  EXPECT_EQ(rig.camera.stops, 1);
  // Periods 0 … 29 are complete rows; period 30 failed before it had a row.
  ASSERT_EQ(log.rows.size(), 30u);
  EXPECT_NEAR(log.rows.back().time_s, 29 * 0.02, 1e-12);
  EXPECT_NEAR(log.rows.back().position_mm[0], 29 * 0.02, 1e-8);  // x = f(t) on the ideal axis
}

}  // namespace
}  // namespace ipamacs::controller
