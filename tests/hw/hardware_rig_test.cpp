// The rig file's hardware sections and the hardware rig: GCS axes on the in-process
// emulator (loopback TCP, real time), the rest simulated. The same ControlProgram object code
// runs on the simulated rig and on the GCS rig.
#include "hw/rig/hardware_rig.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/force_pid.h"
#include "controller/pattern_file.h"
#include "hw/gcs/gcs_client.h"
#include "hw/gcs/gcs_emulator.h"
#include "hw/rig/hardware_config.h"
#include "hw/rig/rig_factory.h"
#include "model/rig_file.h"

namespace ipamacs::hw {
namespace {

using controller::ControlOptions;
using controller::ControlProgram;
using controller::LogRow;
using controller::RunSummary;

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

// These wall-clock runs were written when missed deadlines never stopped a run (the old
// ControlOptions default, 0); they keep it, so a slow shared host cannot end them early.
ControlOptions wall_clock_options() {
  ControlOptions o;
  o.max_missed_deadlines = 0;
  return o;
}

struct MemoryLog final : controller::LogSink {
  std::vector<LogRow> rows;
  MemoryLog() { rows.reserve(100000); }
  void write(const LogRow& r) noexcept override { rows.push_back(r); }
};

// In a directory of the test's own: ctest runs the tests of this file in parallel processes.
std::string write_file(const std::string& name, const std::string& text) {
  const std::string dir =
      ::testing::TempDir() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// A rig file: the reference rig with the given axes on the controller at `port`.
std::string gcs_rig_file(const std::string& name, int port, const std::string& axes = "xyz",
                         const std::string& extra = "") {
  std::string t = "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n";
  for (char a : axes) {
    const int id = a == 'x' ? 1 : a == 'y' ? 2 : 3;
    t += std::string("[axes.") + a + "]\nbackend = \"gcs\"\n[axes." + a + ".gcs]\n" +
         "address = \"127.0.0.1:" + std::to_string(port) + "\"\naxis = \"" + std::to_string(id) +
         "\"\nstage = \"IPAMACS-REF-" + char(a - 'a' + 'A') + "\"\n" + extra;
  }
  return write_file(name, t);
}

std::string load_error(const std::string& text) {
  const std::string path = write_file("bad_hw.toml", text);
  try {
    load_hardware_config(path, {15, 15, 15});
  } catch (const model::RigFileError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(HardwareConfig, ReadsTheGcsSections) {
  const std::string path = write_file(
      "hw_ok.toml", "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n" +
                        "[axes.z]\nbackend = \"gcs\"\n[axes.z.gcs]\naddress = \"/dev/ttyUSB0\"\n"
                        "baud = 38400\naxis = 2\nstage = \"M-111.1DG\"\nreference = \"fnl\"\n"
                        "origin_mm = 7.5\ndeadman_s = 0.1\n");
  const HardwareConfig c = load_hardware_config(path, {15, 14, 13});
  EXPECT_FALSE(c.gcs[0]);
  EXPECT_FALSE(c.gcs[1]);
  ASSERT_TRUE(c.gcs[2]);
  EXPECT_EQ(c.gcs[2]->address, "/dev/ttyUSB0");
  EXPECT_EQ(c.gcs[2]->baud, 38400);
  EXPECT_EQ(c.gcs[2]->axis.axis_id, "2");
  EXPECT_EQ(c.gcs[2]->axis.stage_name, "M-111.1DG");
  EXPECT_EQ(c.gcs[2]->axis.reference_method, ReferenceMethod::kNegativeLimit);
  EXPECT_DOUBLE_EQ(*c.gcs[2]->origin_mm, 7.5);
  EXPECT_DOUBLE_EQ(c.gcs[2]->axis.deadman_s, 0.1);
  EXPECT_DOUBLE_EQ(c.gcs[2]->axis.max_velocity_mm_s, 13);
  EXPECT_FALSE(load_hardware_config(kData + "/rig/wedge.toml", {15, 15, 15}).any());
  // The GCS axis is the one whose host reads its profile as the replica of the commands sent
  // (a twin of this rig gives its host that view: hw/gcs/sent_replica_axis.h).
  EXPECT_EQ(sent_replica_axes(c), (std::array<bool, 3>{false, false, true}));
  EXPECT_EQ(sent_replica_axes(load_hardware_config(kData + "/rig/wedge.toml", {15, 15, 15})),
            (std::array<bool, 3>{false, false, false}));
  EXPECT_EQ(
      sent_replica_axes(load_hardware_config(kData + "/rig/emulator_wedge.toml", {15, 15, 15})),
      (std::array<bool, 3>{true, true, true}));
}

TEST(HardwareConfig, TheShippedHardwareRigFilesAreValid) {
  const HardwareConfig published =
      load_hardware_config(kData + "/rig/published_hardware.toml", {15, 15, 15});
  for (int a = 0; a < 3; ++a) {
    ASSERT_TRUE(published.gcs[a]);
    EXPECT_EQ(published.gcs[a]->address, "/dev/ttyUSB0");
    EXPECT_EQ(published.gcs[a]->axis.axis_id, std::to_string(a + 1));
  }
  EXPECT_EQ(published.daq.backend, DaqBackend::kComedi);
  EXPECT_EQ(published.daq.force.device, "/dev/comedi0");
  EXPECT_EQ(published.daq.force.channels[1].channel, 1u);
  EXPECT_EQ(published.daq.force.channels[1].aref, Aref::kDiff);
  ASSERT_TRUE(published.daq.force.amp_reset);
  EXPECT_EQ(published.daq.camera.counter_subdevice, 11u);
  EXPECT_TRUE(load_hardware_config(kData + "/rig/gcs_emulator.toml", {15, 15, 15}).gcs[2]);
  EXPECT_EQ(load_hardware_config(kData + "/rig/daq_double.toml", {15, 15, 15}).daq.force.device,
            "double:ni-6035e");
}

TEST(HardwareConfig, ErrorsSayWhereAndWhatWasExpected) {
  // line 2, column 1: the table without its address
  EXPECT_NE(load_error("[axes.x]\nbackend = \"gcs\"\n").find("address"), std::string::npos);
  const std::string bad_ref =
      load_error("[axes.y]\nbackend = \"gcs\"\n[axes.y.gcs]\naddress = \"h\"\nreference = 3\n");
  EXPECT_NE(bad_ref.find("bad_hw.toml:5:13"), std::string::npos) << bad_ref;
  EXPECT_NE(bad_ref.find("expected a string"), std::string::npos) << bad_ref;
  const std::string bad_method = load_error(
      "[axes.y]\nbackend = \"gcs\"\n[axes.y.gcs]\naddress = \"h\"\nreference = \"home\"\n");
  EXPECT_NE(bad_method.find(":5:13"), std::string::npos) << bad_method;
  EXPECT_NE(bad_method.find("\"frf\", \"fnl\" or \"fpl\""), std::string::npos) << bad_method;
  const std::string unknown =
      load_error("[axes.x]\nbackend = \"gcs\"\n[axes.x.gcs]\naddress = \"h\"\nspeed = 3\n");
  EXPECT_NE(unknown.find(":5:9"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("speed"), std::string::npos) << unknown;
  const std::string backend = load_error("[axes.x]\nbackend = \"pmd\"\n");
  EXPECT_NE(backend.find(":2:11"), std::string::npos) << backend;
  EXPECT_NE(backend.find("\"gcs\""), std::string::npos) << backend;
  const std::string baud =
      load_error("[axes.x]\nbackend = \"gcs\"\n[axes.x.gcs]\naddress = \"h\"\nbaud = -9600\n");
  EXPECT_NE(baud.find(":5:8"), std::string::npos) << baud;
  EXPECT_NE(baud.find("positive integer"), std::string::npos) << baud;
}

// Misspelt tables and keys of the hardware sections, at any depth, and their values' ranges.
TEST(HardwareConfig, UnknownTablesAndValuesOutOfRangeAreLocated) {
  // The message from the file name on (the file lives in a temporary directory).
  auto located = [](const std::string& text) {
    const std::string e = load_error(text);
    const std::size_t at = e.find("bad_hw.toml:");
    return at == std::string::npos ? e : e.substr(at);
  };
  const std::string gcs = "[axes.x]\nbackend = \"gcs\"\n[axes.x.gcs]\naddress = \"h\"\n";
  EXPECT_EQ(located(gcs + "[axes.x.gcs.limits]\nmax = 1\n"),
            "bad_hw.toml:5:1: unknown table '[axes.x.gcs.limits]' (expected one of: address, "
            "baud, axis, stage, reference, origin_mm, acceleration_mm_s2, answer_timeout_s, "
            "deadman_s, reference_timeout_s)");
  EXPECT_EQ(located(gcs + "deadman_s = -0.1\n"),
            "bad_hw.toml:5:13: [axes.x.gcs] deadman_s = -0.1: expected a horizon >= 0 s (0: far "
            "target at the travel limit)");
  EXPECT_EQ(located(gcs + "origin_mm = nan\n"),
            "bad_hw.toml:5:13: [axes.x.gcs] origin_mm = nan: expected a finite number (a "
            "position) in mm");
  EXPECT_EQ(located(gcs + "acceleration_mm_s2 = -1\n"),
            "bad_hw.toml:5:22: [axes.x.gcs] acceleration_mm_s2 = -1: expected an acceleration >= "
            "0 mm/s² (0: the controller's ACC?)");
  EXPECT_EQ(located(gcs + "reference_timeout_s = 0\n"),
            "bad_hw.toml:5:23: [axes.x.gcs] reference_timeout_s = 0: expected a timeout > 0 s");
  const std::string analog = "[axes.y]\nbackend = \"analog\"\n[axes.y.analog]\nio = \"model\"\n";
  EXPECT_EQ(located(analog + "following_error_limit_mm = 0\n"),
            "bad_hw.toml:5:28: [axes.y.analog] following_error_limit_mm = 0: expected a "
            "following-error limit > 0 mm");
  EXPECT_EQ(located(analog + "servo_rate_hz = inf\n"),
            "bad_hw.toml:5:17: [axes.y.analog] servo_rate_hz = inf: expected a servo rate > 0 Hz");
  EXPECT_EQ(
      located(analog + "[axes.y.analog.io2]\nx = 1\n")
          .rfind("bad_hw.toml:5:1: unknown table '[axes.y.analog.io2]' (expected one of: io,", 0),
      0u);
}

TEST(HardwareConfig, OnePieceOfHardwareCannotServeTwoParts) {
  const std::string two_on_one = load_error(
      "[axes.x]\nbackend = \"gcs\"\n[axes.x.gcs]\naddress = \"h\"\naxis = \"1\"\n"
      "[axes.y]\nbackend = \"gcs\"\n[axes.y.gcs]\naddress = \"h\"\naxis = \"1\"\n");
  EXPECT_NE(two_on_one.find("bad_hw.toml:8:1: [axes.y.gcs] axis \"1\" of h is also "),
            std::string::npos)
      << two_on_one;
  EXPECT_NE(two_on_one.find("bad_hw.toml:3:1: [axes.x.gcs] axis \"1\" of h"), std::string::npos)
      << two_on_one;
  const std::string encoder = load_error(
      "[daq]\nbackend = \"comedi\"\ndevice = \"double:ni-6035e\"\n[daq.camera]\n"
      "counter_subdevice = 12\n"
      "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\nio = \"comedi\"\n");
  EXPECT_NE(encoder.find("[axes.x.analog] counter_subdevice 12 of double:ni-6035e is also"),
            std::string::npos)
      << encoder;
  EXPECT_NE(encoder.find("[daq.camera] counter_subdevice 12"), std::string::npos) << encoder;
  const std::string dac = load_error(
      "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\nio = \"comedi\"\ndevice = \"d\"\n"
      "counter_subdevice = 11\n"
      "[axes.y]\nbackend = \"analog\"\n[axes.y.analog]\nio = \"comedi\"\ndevice = \"d\"\n");
  EXPECT_NE(dac.find("[axes.y.analog] AO 1 channel 0 of d is also"), std::string::npos) << dac;
}

TEST(HardwareConfig, SettingsThatWouldNotBeUsedAreErrors) {
  // A [daq] that stays simulated while naming a card: the forces would silently be the model's.
  const std::string daq = load_error("[daq]\ndevice = \"/dev/comedi0\"\n");
  EXPECT_NE(daq.find("bad_hw.toml:2:10: [daq] device is given but [daq] backend is \"sim\""),
            std::string::npos)
      << daq;
  const std::string limit = load_error(
      "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\nio = \"comedi\"\ndevice = \"d\"\n"
      "output_limit_v = 12\n");
  EXPECT_NE(limit.find("exceeds the AO range"), std::string::npos) << limit;
}

class GcsRig : public ::testing::Test {
 protected:
  void SetUp() override { start(/*ready=*/false); }
  void start(bool ready) {
    GcsEmulatorOptions o = emulator_options_for_rig(model::default_rig_params());
    o.power_on_ready = ready;
    emulator_ = std::make_unique<GcsEmulator>(o);
    port_ = emulator_->listen_tcp("127.0.0.1", 0);
  }
  std::unique_ptr<GcsEmulator> emulator_;
  int port_ = 0;
};

TEST_F(GcsRig, ReadinessIsCheckedAndPrepareMakesTheRigReady) {
  auto rig = make_rig_backend(gcs_rig_file("ready.toml", port_));
  EXPECT_TRUE(rig->real_time());
  std::vector<std::string> problems = rig->readiness_problems();
  ASSERT_EQ(problems.size(), 6u);  // servo off and not referenced, per axis
  EXPECT_NE(problems[0].find("X axis"), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("servo is off"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("not referenced (FRF"), std::string::npos) << problems[1];
  // Nothing was switched on by looking.
  for (int a = 0; a < 3; ++a) EXPECT_FALSE(emulator_->axis(a).servo);
  rig->activate(true);
  EXPECT_TRUE(rig->readiness_problems().empty());
  for (int a = 0; a < 3; ++a) {
    EXPECT_TRUE(emulator_->axis(a).servo);
    EXPECT_TRUE(emulator_->axis(a).referenced);
  }
  const std::string d = rig->describe();
  EXPECT_NE(d.find("*IDN?  ipamacs, GCS emulator"), std::string::npos) << d;
  EXPECT_NE(d.find("stage IPAMACS-REF-Y"), std::string::npos) << d;
  EXPECT_NE(d.find("TMN -12.5 … TMX 12.5 mm"), std::string::npos) << d;
}

// A controller keeps an error code until ERR? reads it, across connections: an earlier
// session that ended with one pending (here a refused MOV sent without its ERR?, as when a
// process dies between a command and its check) must not fail the next session's first
// command. The rig reads and clears it at connect and says so.
TEST_F(GcsRig, AnErrorLeftByAnEarlierSessionIsClearedAtConnectAndReported) {
  {
    auto earlier = GcsClient::open("127.0.0.1:" + std::to_string(port_));
    earlier->send("MOV 1 1");  // servo off: refused with error 5, nobody reads it
    earlier->query("*IDN?");   // (answered after the MOV: the error is set by now)
  }
  auto rig = make_rig_backend(gcs_rig_file("stale.toml", port_, "x"));
  const std::vector<std::string> notices = rig->notices();
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("stale.toml:5:1: [axes.x.gcs]: tcp 127.0.0.1:" + std::to_string(port_) +
                            " held controller error 5 from before this "
                            "connection"),
            std::string::npos)
      << notices[0];
  EXPECT_NE(notices[0].find("read and cleared"), std::string::npos) << notices[0];
  rig->activate(true);  // SVO and FRF, each checked with ERR?: they must not see the old 5
  EXPECT_TRUE(rig->readiness_problems().empty());
  const controller::PatternFile p = controller::parse_pattern_file(
      "dt=200: fx(t)=0.5*t, fy(t)=0, fz(t)=0, videoRate=0;\n", "short.txt");
  ControlProgram program(p,
                         controller::load_calibration_file(kData + "/calibration/reference.calib"),
                         wall_clock_options(), rig->handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  EXPECT_FALSE(s.aborted) << s.stop_reason;
  // A clean controller: no notice.
  rig.reset();
  EXPECT_TRUE(make_rig_backend(gcs_rig_file("clean.toml", port_, "x"))->notices().empty());
}

TEST_F(GcsRig, ALimitsFrameIsTheControllersTravelIntersectedWithTheRigFile) {
  // The program's 0 at controller position 20 mm: the controller allows −32.5 … −7.5 mm
  // around it, the rig file ±12.5 mm; the intersection is −12.5 … −7.5 mm.
  auto rig = make_rig_backend(gcs_rig_file("framed.toml", port_, "x", "origin_mm = 20\n"));
  const TravelLimits l = rig->handles().axes[0]->travel_limits();
  EXPECT_DOUBLE_EQ(l.min_mm, -12.5);
  EXPECT_DOUBLE_EQ(l.max_mm, -7.5);
  // Y and Z stay simulated: the full ±12.5 mm of the model stage.
  EXPECT_DOUBLE_EQ(rig->handles().axes[1]->travel_limits().max_mm, 12.5);
  // Referenced, the stage is at controller 0 = program −20 mm: outside, and said so.
  rig->activate(true);
  const auto problems = rig->readiness_problems();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("position -20.0000 mm is outside the allowed travel -12.5 … -7.5"),
            std::string::npos)
      << problems[0];
}

TEST_F(GcsRig, AStageOtherThanTheRigFileSaysIsRefused) {
  const std::string path = write_file(
      "wrong_stage.toml", "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n" +
                              "[axes.x]\nbackend = \"gcs\"\n[axes.x.gcs]\naddress = \"127.0.0.1:" +
                              std::to_string(port_) + "\"\naxis = \"1\"\nstage = \"M-126.PD1\"\n");
  try {
    make_rig_backend(path);
    FAIL() << "the wrong stage must be refused";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("wrong_stage.toml:5:1"), std::string::npos) << what;
    EXPECT_NE(what.find("M-126.PD1"), std::string::npos) << what;
    EXPECT_NE(what.find("IPAMACS-REF-X"), std::string::npos) << what;
  }
}

TEST(GcsRigNoController, NoControllerListeningIsAClearError) {
  // A port nobody listens on (the emulator's, after it is gone).
  int port = 0;
  {
    GcsEmulator e;
    port = e.listen_tcp("127.0.0.1", 0);
  }
  try {
    make_rig_backend(gcs_rig_file("nobody.toml", port, "x"));
    FAIL() << "connecting to nothing must fail";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nobody.toml:"), std::string::npos) << what;
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << what;
  }
}

double tracking_r_squared(const std::vector<LogRow>& rows) {
  // The sawtooth's ideal X: 0 → 0.5 mm → 0 … at 0.5 mm/s, reversing every second.
  double mean = 0, e2 = 0, y2 = 0;
  for (const LogRow& r : rows) mean += r.position_mm[0];
  mean /= static_cast<double>(rows.size());
  for (const LogRow& r : rows) {
    const int leg = static_cast<int>(r.time_s);
    const double u = r.time_s - leg;
    const double ideal = leg % 2 == 0 ? 0.5 * u : 0.5 - 0.5 * u;
    e2 += (r.position_mm[0] - ideal) * (r.position_mm[0] - ideal);
    y2 += (r.position_mm[0] - mean) * (r.position_mm[0] - mean);
  }
  return 1.0 - e2 / y2;
}

const char kSawtooth[] =
    "dt=1000: fx(t)=0.5*t,  fy(t)=0, fz(t)=0, videoRate=0;\n"
    "dt=1000: fx(t)=-0.5*t, fy(t)=0, fz(t)=0, videoRate=0;\n"
    "dt=1000: fx(t)=0.5*t,  fy(t)=0, fz(t)=0, videoRate=0;\n";

TEST_F(GcsRig, TheSameControlProgramRunsOnTheSimulatedAndTheGcsRig) {
  const controller::PatternFile p = controller::parse_pattern_file(kSawtooth, "saw3.txt");
  const auto calibration =
      controller::load_calibration_file(kData + "/calibration/reference.calib");
  ControlOptions o = wall_clock_options();  // 50 Hz, velocity correction on
  std::array<double, 2> r2{};
  std::array<std::size_t, 2> rows{};
  for (int k = 0; k < 2; ++k) {
    const std::string file =
        k == 0 ? kData + "/rig/reference.toml" : gcs_rig_file("saw.toml", port_);
    auto rig = make_rig_backend(file, 1);
    if (k == 1) rig->activate(true);
    ASSERT_TRUE(rig->readiness_problems().empty());
    ControlProgram program(p, calibration, o, rig->handles());
    MemoryLog log;
    const RunSummary s = program.run(log);
    ASSERT_FALSE(s.aborted) << rig->name() << ": " << s.stop_reason;
    rows[k] = log.rows.size();
    r2[k] = tracking_r_squared(log.rows);
    RecordProperty(k == 0 ? "r_squared_sim" : "r_squared_gcs", std::to_string(r2[k]));
  }
  EXPECT_EQ(rows[0], 150u);
  EXPECT_EQ(rows[1], 150u);
  EXPECT_GE(r2[0], 0.99);
  EXPECT_NEAR(r2[1], r2[0], 0.02) << "simulated " << r2[0] << ", GCS " << r2[1];
  // The emulated stage really went there and came back to rest at the end: 0.5 mm.
  EXPECT_NEAR(emulator_->axis(0).position_mm, 0.5, 0.01);
}

// A 100 ms stall of the host loop in the middle of the sawtooth, across its reversal at
// pattern time 1.0 s, on the GCS emulator in real time: the absolute-trajectory law makes it up.
// The stall is a clock double that sleeps 0.1 s (5 periods at 50 Hz) in the wait for pattern
// time 0.96 s, which begins just after the reading at 0.94 s: no reading between 0.94 and
// 1.04 s. Mechanism and what the 10 µm / 0.5 s target allows for: during the stall the
// axis keeps its last command (GcsAxis's dead-man target is 0.25 s ahead, so the stage runs on
// at +0.5 mm/s past the reversal, about 2·0.5 mm/s·0.04 s = 40 µm off the falling ideal when
// the host wakes at 1.04 s: the stall must cost > 20 µm, or the test proves nothing); afterwards
// the law brakes onto the trajectory at ≥ a/10, a 100 µm error takes √(2·0.1 mm / 20 mm/s²) = 0.1 s
// at worst, so 0.5 s leaves 0.4 s for the host's own lateness on this shared machine: a period
// woken L late costs ≤ 0.5 mm/s·L of deviation, so 10 µm allows 20 ms of lateness in a period. The
// run's reported wake-up lateness is checked against that and recorded; beyond it the test is
// skipped (says why) rather than widened. A stall in the middle of a ramp costs nothing on this
// axis (the dead-man target carries the stage on at the right speed), which is why it straddles the
// reversal.
class StallClock final : public Clock {
 public:
  // at_pattern_s: pattern time of the wait that stalls. The control program's first wait is
  // the end of the tare, which is where pattern time starts (ControlProgram::run).
  StallClock(Clock& inner, double at_pattern_s, double stall_s)
      : inner_(inner), at_pattern_(at_pattern_s), stall_(stall_s) {}
  double now_s() override { return inner_.now_s(); }
  void wait_until(double t) override {
    if (std::isnan(origin_)) origin_ = t;  // NaN until the first wait
    const double at = origin_ + at_pattern_;
    if (!done_ && t >= at - 1e-9) {
      done_ = true;
      std::this_thread::sleep_until(std::chrono::steady_clock::now() +
                                    std::chrono::duration<double>(stall_));
    }
    inner_.wait_until(t);
    // The host's own lateness, outside the stall and the periods it made late.
    if (t < at - 1e-9 || t > at + stall_ + 0.02) {
      max_late_ = std::max(max_late_, inner_.now_s() - t);
    }
  }
  double max_late_s() const { return max_late_; }
  bool stalled() const { return done_; }
  long overruns() const override { return inner_.overruns(); }
  LatencyStats latency() const override { return inner_.latency(); }
  long missed_streak() const override { return inner_.missed_streak(); }

 private:
  Clock& inner_;
  double at_pattern_, stall_;
  double origin_ = std::numeric_limits<double>::quiet_NaN();
  bool done_ = false;
  double max_late_ = 0;
};

TEST_F(GcsRig, AStallOfTheHostLoopIsRecoveredOnTheEmulator) {
  const controller::PatternFile p = controller::parse_pattern_file(kSawtooth, "saw3.txt");
  auto rig = make_rig_backend(gcs_rig_file("stall.toml", port_, "x"), 1);
  rig->activate(true);
  ASSERT_TRUE(rig->readiness_problems().empty());
  RigHandles h = rig->handles();
  StallClock clock(*h.clock, 0.96, 0.1);
  h.clock = &clock;
  ControlProgram program(p,
                         controller::load_calibration_file(kData + "/calibration/reference.calib"),
                         wall_clock_options(), h);
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  ASSERT_TRUE(clock.stalled());
  const LatencyStats lat = h.clock->latency();
  RecordProperty("lateness", lat.text());
  auto ideal = [](double t) {
    return t < 1.0 ? 0.5 * t : t < 2.0 ? 0.5 - 0.5 * (t - 1.0) : 0.5 * (t - 2.0);
  };
  double worst = 0, back = -1, stall_end = -1, before = 0;
  for (const LogRow& r : log.rows) {
    const double dev = std::fabs(r.position_mm[0] - ideal(r.read_time_s));
    if (r.read_time_s < 0.95 && r.read_time_s > 0.5) before = std::max(before, dev);
    // The stall starts in the wait after the row read at 0.94 s and lasts 0.1 s: the next
    // reading comes after 1.0 s.
    if (stall_end < 0 && r.read_time_s > 1.0) stall_end = r.read_time_s;  // first row after
    if (stall_end < 0) continue;
    worst = std::max(worst, dev);
    if (dev > 10e-3) {
      back = -1;
    } else if (back < 0) {
      back = r.read_time_s - stall_end;
    }
  }
  RecordProperty("deviation_before_um", std::to_string(before * 1e3));
  RecordProperty("worst_after_stall_um", std::to_string(worst * 1e3));
  RecordProperty("max_lateness_outside_stall_ms", std::to_string(clock.max_late_s() * 1e3));
  if (clock.max_late_s() > 0.02) {
    GTEST_SKIP() << "outside the stall the host woke up to " << clock.max_late_s() * 1e3
                 << " ms late (" << lat.text() << "), above the 20 ms the 10 µm target allows";
  }
  EXPECT_LT(before, 10e-3) << "steady deviation before the stall";
  EXPECT_GT(worst, 20e-3) << "the stall must cost tracking (the test can fail); " << lat.text();
  ASSERT_GE(back, 0) << "never back within 10 µm; " << lat.text();
  EXPECT_LE(back, 0.5) << lat.text();
  EXPECT_LT(std::fabs(log.rows.back().position_mm[0] - ideal(log.rows.back().read_time_s)), 10e-3);
  std::printf(
      "stall on the GCS emulator: back within 10 µm %.3f s after it, worst %.1f µm, "
      "before %.1f µm; lateness outside the stall at most %.2f ms (%s)\n",
      back, worst * 1e3, before * 1e3, clock.max_late_s() * 1e3, lat.text().c_str());
}

TEST_F(GcsRig, ADroppedConnectionStopsTheRunCleanlyWithTheLogIntact) {
  const controller::PatternFile p = controller::parse_pattern_file(
      "dt=4000: fx(t)=1*t, fy(t)=0, fz(t)=0, videoRate=0;\n", "long.txt");
  const auto calibration =
      controller::load_calibration_file(kData + "/calibration/reference.calib");
  auto rig = make_rig_backend(gcs_rig_file("drop.toml", port_, "x"), 1);
  rig->activate(true);
  ControlProgram program(p, calibration, wall_clock_options(), rig->handles());
  MemoryLog log;
  std::thread dropper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    emulator_->drop_connections();
  });
  const auto t0 = std::chrono::steady_clock::now();
  const RunSummary s = program.run(log);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  dropper.join();
  EXPECT_TRUE(s.aborted);
  EXPECT_NE(s.stop_reason.find("device error"), std::string::npos) << s.stop_reason;
  EXPECT_LT(wall, 2.0);  // it did not run on for the pattern's 4 s
  // One row per period that ran, in order, 20 ms apart: the log is complete up to the stop.
  ASSERT_EQ(log.rows.size(), static_cast<std::size_t>(s.periods));
  EXPECT_GE(log.rows.size(), 15u);  // 0.6 s minus the tare at the start
  for (std::size_t k = 1; k < log.rows.size(); ++k) {
    EXPECT_NEAR(log.rows[k].time_s - log.rows[k - 1].time_s, 0.02, 1e-9);
  }
  // The controller keeps what it was told last: the dead-man far target, 1 mm/s × 0.25 s
  // ahead, so the stage comes to rest by itself shortly after the link went.
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  EXPECT_FALSE(emulator_->axis(0).moving);
  const double rest = emulator_->axis(0).position_mm;
  EXPECT_LT(rest, log.rows.back().position_mm[0] + 0.3);
}

}  // namespace
}  // namespace ipamacs::hw

namespace ipamacs::hw {
namespace {

const char kDaqDouble[] =
    "[daq]\nbackend = \"comedi\"\ndevice = \"double:ni-6035e\"\n"
    "[daq.force.x]\nchannel = 0\n[daq.force.z]\nchannel = 1\n";

const char kSawtoothWithCamera[] =
    "dt=1000: fx(t)=0.5*t,  fy(t)=0, fz(t)=0, videoRate=50;\n"
    "dt=1000: fx(t)=-0.5*t, fy(t)=0, fz(t)=0, videoRate=0;\n";

struct RunResult {
  RunSummary summary;
  std::vector<LogRow> rows;
};

RunResult run_on(const std::string& rig_file, const char* patterns = kSawtoothWithCamera) {
  const controller::PatternFile p = controller::parse_pattern_file(patterns, "test.txt");
  auto rig = make_rig_backend(rig_file, 1);
  rig->activate(true);
  EXPECT_TRUE(rig->readiness_problems().empty());
  ControlProgram program(p,
                         controller::load_calibration_file(kData + "/calibration/reference.calib"),
                         wall_clock_options(), rig->handles());
  MemoryLog log;
  RunResult r{program.run(log), {}};
  r.rows = log.rows;
  return r;
}

// X against the ideal sawtooth (0 → 0.5 mm in 1 s → 0): mean square error and variance [mm²].
struct SawtoothFit {
  double e2 = 0, var = 0;
  double r2() const { return 1.0 - e2 / var; }
};
SawtoothFit sawtooth_fit(const std::vector<LogRow>& rows) {
  double mean = 0;
  for (const LogRow& r : rows) mean += r.position_mm[0];
  mean /= static_cast<double>(rows.size());
  SawtoothFit f;
  for (const LogRow& r : rows) {
    const double ideal = r.time_s < 1.0 ? 0.5 * r.time_s : 0.5 - 0.5 * (r.time_s - 1.0);
    f.e2 += (r.position_mm[0] - ideal) * (r.position_mm[0] - ideal);
    f.var += (r.position_mm[0] - mean) * (r.position_mm[0] - mean);
  }
  f.e2 /= static_cast<double>(rows.size());
  f.var /= static_cast<double>(rows.size());
  return f;
}

// Tracking on a wall-clock rig as on the simulated rig: their R² within 0.02 (the quiet
// machine's difference), plus what the run's timing costs. The formula modes contour
// velocities without a position loop, so a period late by L logs X |v|·L off and leaves
// every later row |Δv|·L off after a change of speed: on the sawtooth (|v| ≤ 0.5 mm/s,
// Σ|Δv| = 0.5 + 1 + 0.5 mm/s) each row moves by at most δ = 2.5 mm/s · L_max, L_max the
// largest lateness the loop reports, so the RMS error by at most δ and R² by at most
// (2·e_rms·δ + δ²)/var.
void expect_tracking_as_simulated(const RunResult& rig, const RunResult& sim) {
  const SawtoothFit f = sawtooth_fit(rig.rows), s = sawtooth_fit(sim.rows);
  const double delta = 2.5 * rig.summary.latency.max_s;
  const double timing = (2.0 * std::sqrt(s.e2) * delta + delta * delta) / f.var;
  EXPECT_NEAR(f.r2(), s.r2(), 0.02 + timing)
      << "largest lateness " << rig.summary.latency.max_s << " s";
}

TEST_F(GcsRig, AxesOnTheEmulatorAndTheDaqOnTheSoftwareBoardBehaveAsTheSimulatedRig) {
  const RunResult sim = run_on(kData + "/rig/reference.toml");
  const std::string hw_file =
      write_file("gcs_daq.toml", std::string("[rig]\nbase = \"") +
                                     gcs_rig_file("gcs_part.toml", port_) + "\"\n" + kDaqDouble);
  const RunResult hw = run_on(hw_file);
  ASSERT_FALSE(sim.summary.aborted) << sim.summary.stop_reason;
  ASSERT_FALSE(hw.summary.aborted) << hw.summary.stop_reason;
  ASSERT_EQ(hw.rows.size(), sim.rows.size());
  EXPECT_EQ(hw.rows.size(), 100u);
  // The camera: 50 frames in the first second on the simulated rig. The board's counter is
  // armed when the first period of the pattern gets to it, on the wall clock, and halted by
  // the next pattern's first period: a start later than the end by L loses the frames of
  // L (the frames are the card's, the pulse train really stops). L is at most that period's
  // wake-up lateness (≤ the run's maximum, which the loop reports) plus the I/O before the
  // start, which is less than one 20 ms frame (else the period would be late itself).
  EXPECT_EQ(sim.summary.trigger_edges, 50);
  const long lag_frames = static_cast<long>(std::ceil(hw.summary.latency.max_s / 0.02)) + 1;
  EXPECT_LE(hw.summary.trigger_edges, 50);
  EXPECT_GE(hw.summary.trigger_edges, 50 - lag_frames)
      << "max wake-up lateness " << hw.summary.latency.max_s << " s";
  long frames_hw = 0, frames_sim = 0;
  for (std::size_t k = 0; k < hw.rows.size(); ++k) {
    frames_hw += hw.rows[k].camera;
    frames_sim += sim.rows[k].camera;
    EXPECT_DOUBLE_EQ(hw.rows[k].time_s, sim.rows[k].time_s);
  }
  // At 50 frames/s and 50 periods/s each frame flags its own row, on both rigs: the board's
  // pulse train runs at exactly the loop's period (400000 ticks of 50 ns) on the run's clock,
  // so each row's 20 ms holds exactly one edge time, and each edge flags the row its time falls
  // in. (Before the edges of later periods were held for their row, a period run more than
  // 20 ms late counted the next row's edge into its own: 50 edges in 46 rows under load.)
  EXPECT_EQ(frames_sim, sim.summary.trigger_edges);
  EXPECT_EQ(frames_hw, hw.summary.trigger_edges)
      << "max wake-up lateness " << hw.summary.latency.max_s << " s";
  // Tracking as on the simulated rig.
  expect_tracking_as_simulated(hw, sim);
  // The volts went through the 16-bit ±10 V converter: each period's mean of whole codes.
  double largest = 0;
  for (const LogRow& r : hw.rows) largest = std::max(largest, std::abs(r.volts[1]));
  EXPECT_GT(largest, 0.0);   // the model sensor's noise arrived through the board
  EXPECT_LT(largest, 0.05);  // free space: noise and drift only, as on the simulated rig
}

// Force feedback on the wedge with the stages on the emulator and the sensor on the software
// board: the model's sensor sees the emulated stages through their shadows, so the approach,
// the contact at the wedge surface (7 mm below) and the regulated −1 mN come out as on the
// simulated rig.
TEST_F(GcsRig, ForceFeedbackOnTheWedgeWorksWithTheAxesOnTheEmulatorAndTheDaqOnTheBoard) {
  const char kWedge[] =
      "dt=2500: fx(t)=0,       fy(t)=0, fz(t)=F(-1), videoRate=0;\n"
      "dt=1000: fx(t)=0.25*t,  fy(t)=0, fz(t)=F(-1), videoRate=50;\n";
  const RunResult sim = run_on(kData + "/rig/wedge.toml", kWedge);
  std::string gcs = "[rig]\nbase = \"" + kData + "/rig/wedge.toml\"\n";
  for (char a : std::string("xyz")) {
    gcs += std::string("[axes.") + a + "]\nbackend = \"gcs\"\n[axes." + a +
           ".gcs]\naddress = \"127.0.0.1:" + std::to_string(port_) + "\"\naxis = \"" +
           std::to_string(a - 'x' + 1) + "\"\n";
  }
  const RunResult hw = run_on(write_file("wedge_gcs_daq.toml", gcs + kDaqDouble), kWedge);
  ASSERT_FALSE(sim.summary.aborted) << sim.summary.stop_reason;
  ASSERT_FALSE(hw.summary.aborted) << hw.summary.stop_reason;
  ASSERT_EQ(hw.rows.size(), sim.rows.size());
  auto mean_last = [](const std::vector<LogRow>& rows, auto field) {
    double sum = 0;
    const std::size_t n = 25;  // the last 0.5 s
    for (std::size_t k = rows.size() - n; k < rows.size(); ++k) sum += field(rows[k]);
    return sum / n;
  };
  const auto normal = [](const LogRow& r) { return r.force_mn[1]; };
  const auto z = [](const LogRow& r) { return r.position_mm[2]; };
  EXPECT_NEAR(mean_last(sim.rows, normal), -1.0, 0.1);
  EXPECT_NEAR(mean_last(hw.rows, normal), -1.0, 0.1);
  EXPECT_LT(mean_last(hw.rows, z), -6.9);  // down at the wedge, 7 mm below the start
  // Where the model's sensor meets the wedge: the tip is the carriage plus the beam's
  // deflection F/k_F, on the surface z0 + X·tan 5° (plus the contact's and the lateral beam's
  // few µm, the same on both rigs). With the hardware's X, Z and the board's F, this holds
  // only if the model's stages (the shadows) are where the emulator's are. Their offset decays
  // with ShadowedAxis::kShadowTau_s (0.1 s; contact is made in the first second, the rows
  // compared are the last 0.5 s of 3.5 s: e⁻²⁰ of an offset is left) down
  // to the error of the readings' instants, |v|·rtt/2 (X: 0.25 mm/s · 5 ms, × tan 5°: 0.05 µm;
  // Z slower), and the encoder's 0.125 µm: 2 µm is a bound with margin. Without the shadows
  // commanded at the hardware's instant a busy machine left them 30…60 µm off (Δv·L at the
  // 10 mm/s approach's stop); with that alone, up to 6 µm (the emulator's own delay).
  const controller::CalibrationFile cal =
      controller::load_calibration_file(kData + "/calibration/reference.calib");
  const controller::ChannelCoefficients& zc = *cal.z;
  const double k_f = zc.stiffness_mn_per_mm(zc.lever_arm_mm(0.0));
  const auto surface = [k_f](const LogRow& r) {
    return r.position_mm[2] - r.force_mn[1] / k_f - r.position_mm[0] * std::tan(5.0 * M_PI / 180);
  };
  EXPECT_NEAR(mean_last(hw.rows, surface), mean_last(sim.rows, surface), 2e-3);
  // And Z itself: that plus the difference of the two runs' mean forces over k_F (each within
  // 0.1 mN of −1 mN, above: 0.06 mm) and of X (the same formula; the simulated camera's
  // 32 ms motion lag: 8 µm × tan 5°).
  EXPECT_NEAR(mean_last(hw.rows, z), mean_last(sim.rows, z),
              2e-3 + std::fabs(mean_last(hw.rows, normal) - mean_last(sim.rows, normal)) / k_f +
                  0.01 * std::tan(5.0 * M_PI / 180));
  RecordProperty("normal_force_sim_mn", std::to_string(mean_last(sim.rows, normal)));
  RecordProperty("normal_force_gcs_daq_mn", std::to_string(mean_last(hw.rows, normal)));
  RecordProperty("surface_offset_um", std::to_string(1e3 * (mean_last(hw.rows, surface) -
                                                            mean_last(sim.rows, surface))));
}

// The amplifiers' offsets reach the log's volts through the board, and the tare at the start
// of the run (the acquisition's first samples) takes them out of the forces.
TEST(DaqRig, TheTareRemovesTheAmplifierOffsetsSeenThroughTheBoard) {
  const std::string file =
      write_file("offsets.toml", "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n" +
                                     "[sensor.x]\namplifier_offset_v = 0.25\n[sensor.z]\n"
                                     "amplifier_offset_v = -0.5\n" +
                                     kDaqDouble);
  const RunResult r = run_on(file, "dt=500: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n");
  ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
  ASSERT_EQ(r.rows.size(), 25u);
  for (const LogRow& row : r.rows) {
    EXPECT_NEAR(row.volts[0], 0.25, 0.02);
    EXPECT_NEAR(row.volts[1], -0.5, 0.02);
    EXPECT_NEAR(row.force_mn[0], 0.0, 0.2);  // ±10 V/16 bit and the model's noise
    EXPECT_NEAR(row.force_mn[1], 0.0, 0.2);
  }
}

// Time between opening the rig and the run (referencing real stages takes tens of seconds):
// the board must not convert it all at the first wait (wrong tare, buffer overrun).
TEST(DaqRig, ALongPreparationDoesNotSpoilTheTare) {
  const std::string file =
      write_file("offsets_late.toml", "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n" +
                                          "[sensor.z]\namplifier_offset_v = -0.5\n" + kDaqDouble);
  auto rig = make_rig_backend(file, 1);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const controller::PatternFile p = controller::parse_pattern_file(
      "dt=300: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n", "rest.txt");
  ControlProgram program(p,
                         controller::load_calibration_file(kData + "/calibration/reference.calib"),
                         wall_clock_options(), rig->handles());
  MemoryLog log;
  const RunSummary s = program.run(log);
  ASSERT_FALSE(s.aborted) << s.stop_reason;
  for (const LogRow& row : log.rows) {
    EXPECT_NEAR(row.volts[1], -0.5, 0.02);
    EXPECT_NEAR(row.force_mn[1], 0.0, 0.2);
  }
}

TEST(AnalogRig, AnAnalogAxisOnTheModelStageRunsThePatternLikeTheSimulatedRig) {
  const std::string file = write_file(
      "analog.toml", "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n" +
                         "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\nio = \"model\"\n");
  auto rig = make_rig_backend(file, 1);
  const auto before = rig->readiness_problems();
  ASSERT_EQ(before.size(), 1u);
  EXPECT_NE(before[0].find("servo loop is not running"), std::string::npos) << before[0];
  EXPECT_NE(rig->describe().find("analog servo loop on the host, model amplifier"),
            std::string::npos);
  const RunResult analog = run_on(file);
  const RunResult sim = run_on(kData + "/rig/reference.toml");
  ASSERT_FALSE(analog.summary.aborted) << analog.summary.stop_reason;
  ASSERT_EQ(analog.rows.size(), sim.rows.size());
  expect_tracking_as_simulated(analog, sim);
}

TEST(AnalogRig, ConfigErrorsAndAMissingBoardAreClear) {
  const std::string no_io = write_file(
      "analog_bad.toml", "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\ndevice = \"x\"\n");
  try {
    load_hardware_config(no_io, {15, 15, 15});
    FAIL();
  } catch (const model::RigFileError& e) {
    EXPECT_NE(std::string(e.what()).find("analog_bad.toml:3:1: [axes.x.analog]: 'io' is required"),
              std::string::npos)
        << e.what();
  }
  const std::string no_device = write_file(
      "analog_nodev.toml", "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\nio = \"comedi\"\n");
  EXPECT_THROW(load_hardware_config(no_device, {15, 15, 15}), model::RigFileError);
  const std::string missing =
      write_file("analog_missing.toml",
                 "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\n" +
                     "[axes.x]\nbackend = \"analog\"\n[axes.x.analog]\nio = \"comedi\"\n"
                     "device = \"/dev/comedi_nonexistent\"\n");
  try {
    make_rig_backend(missing);
    FAIL() << "no board, no rig";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("analog_missing.toml:5:1"), std::string::npos) << what;
    EXPECT_NE(what.find("/dev/comedi_nonexistent"), std::string::npos) << what;
    EXPECT_NE(what.find("ipamacs hw-info"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace ipamacs::hw
