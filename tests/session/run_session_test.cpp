// The run session (session/run_session.h) without the CLI: on the scripted rig
// (hw/testing/scripted_rig.h) behind a RigBackend that records what was asked of it, and on
// the simulated reference rig.
#include "session/run_session.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hw/rig/rig_factory.h"
#include "hw/testing/scripted_rig.h"
#include "session/run_report.h"

namespace ipamacs::session {
namespace {

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

// The scripted rig as a backend, with what the session asked of it.
class ScriptedBackend final : public hw::RigBackend {
 public:
  hw::RigHandles handles() override { return rig.handles(); }
  const char* name() const override { return "scripted rig"; }
  bool real_time() const override { return real_time_; }
  std::vector<std::string> readiness_problems() override {
    ++readiness_asked;
    return prepared ? std::vector<std::string>{} : problems;
  }
  // The lifecycle's activate step (hw/interfaces.h): the session activates with referencing
  // only when asked to, and without it once the rig is found ready (which switches nothing
  // on); only the first counts as a preparation here.
  void on_activate(bool reference, const std::atomic<int>*) override {
    if (!reference) return;
    ++prepare_calls;
    prepared = true;
    if (raise_in_prepare != 0) raise(raise_in_prepare);
  }
  std::vector<std::string> notices() const override { return {"scripted notice"}; }

  hw::testing::ScriptedRig rig;
  bool real_time_ = false;
  std::vector<std::string> problems;  ///< until prepared
  bool prepared = false;
  int prepare_calls = 0, readiness_asked = 0;
  int raise_in_prepare = 0;
};

// The factory hands the backend to the session and keeps a pointer for the test.
struct Factory {
  ScriptedBackend* made = nullptr;
  std::unique_ptr<ScriptedBackend> next = std::make_unique<ScriptedBackend>();
  BackendFactory get() {
    return [this]() -> std::unique_ptr<hw::RigBackend> {
      made = next.get();
      return std::move(next);
    };
  }
};

std::string temp(const std::string& name) { return ::testing::TempDir() + name; }

std::string write_file(const std::string& name, const std::string& text) {
  const std::string p = temp(name);
  std::ofstream(p) << text;
  return p;
}

long lines_of(const std::string& path) {
  std::ifstream f(path);
  long n = 0;
  for (std::string line; std::getline(f, line);) ++n;
  return n;
}

// 2 s of motion on all three axes at 50 Hz: 100 periods.
RunOptions moving_options(const std::string& tag) {
  RunOptions o;
  o.patterns_file =
      write_file(tag + ".txt", "dt=2000: fx(t)=0.5*t, fy(t)=0.25*t, fz(t)=-0.2*t, videoRate=0;\n");
  o.rig_file = "scripted";
  o.calibration_file = kData + "/calibration/reference.calib";
  o.log_file = temp(tag + ".tsv");
  std::remove(o.log_file.c_str());
  o.control.tare_s = 0.0;
  return o;
}

// A real SIGINT in the middle of the run (the handler the session installed catches it):
// every axis is stopped at the next period, the log holds every period that ran, the outcome
// is kSignal (exit 130) and the handlers are the previous ones again afterwards.
TEST(RunSession, ASigintDuringTheRunHaltsEveryAxisAndCompletesTheLog) {
  Factory f;
  RunOptions o = moving_options("sigint");
  struct sigaction before {};
  sigaction(SIGINT, nullptr, &before);
  SessionResult r;
  {
    RunSession s(o, f.get());
    bool raised = false;
    r = s.run([&](int, int, double t) {
      if (!raised && t >= 0.5) {
        raised = true;
        raise(SIGINT);
      }
    });
    ASSERT_NE(f.made, nullptr);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(f.made->rig.axes[a].velocity_mm_s(), 0.0) << "axis " << a << " still moves";
    }
    EXPECT_EQ(format_run_stop(r),
              "  stopped:   interrupted (SIGINT); all axes halted, log complete up to the stop\n");
  }
  EXPECT_EQ(r.outcome(), Outcome::kSignal);
  EXPECT_EQ(r.summary.stop_signal, SIGINT);
  EXPECT_TRUE(r.summary.aborted);
  EXPECT_FALSE(r.summary.log_failed);
  // Stopped within a period of the signal at 0.5 s (T = 20 ms), long before the 2 s end.
  EXPECT_GE(r.summary.periods, 25);
  EXPECT_LE(r.summary.periods, 28);
  EXPECT_EQ(r.log_rows, r.summary.periods);
  EXPECT_EQ(lines_of(o.log_file), r.log_rows);
  EXPECT_EQ(run_stop_message(r), "run stopped: interrupted (SIGINT)");
  struct sigaction after {};
  sigaction(SIGINT, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);
}

// The order of checks: patterns, calibration, control options (gains), outputs — and only
// then the backend. Each refusal comes before the backend is made.
TEST(RunSession, AnInvalidLogPathIsRefusedBeforeTheBackendIsMade) {
  Factory f;
  RunOptions o = moving_options("nolog");
  o.log_file = temp("nodir/run.tsv");
  RunSession s(o, f.get());
  try {
    s.run();
    FAIL() << "a log in a missing folder must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--log " + o.log_file + ": the folder"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(f.made, nullptr) << "the backend was made before the outputs were checked";
}

TEST(RunSession, ALogThatIsAnInputIsRefusedBeforeTheBackendIsMade) {
  Factory f;
  RunOptions o = moving_options("login");
  o.extra_outputs.push_back({"--plot", "plot", temp("login.png")});
  o.log_file = o.patterns_file;
  RunSession s(o, f.get());
  try {
    s.validate();
    FAIL() << "the pattern file as the log must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is the pattern file (PATTERNS); refusing to overwrite"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(f.made, nullptr);
}

TEST(RunSession, TheGainsFileIsReadBeforeTheOutputsAreChecked) {
  Factory f;
  RunOptions o = moving_options("gains");
  o.gains_file = temp("no_such_gains.toml");
  o.log_file = temp("nodir/run.tsv");
  RunSession s(o, f.get());
  try {
    s.validate();
    FAIL() << "a missing gains file must be refused";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_gains.toml"), std::string::npos) << e.what();
  }
  EXPECT_EQ(f.made, nullptr);
}

TEST(RunSession, ABadPatternIsRefusedBeforeTheCalibrationIsRead) {
  Factory f;
  RunOptions o = moving_options("badpat");
  o.patterns_file = write_file("badpat.txt", "dt=-5: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;");
  o.calibration_file = temp("no_such.calib");
  RunSession s(o, f.get());
  try {
    s.validate();
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("badpat.txt:1:4: dt must be a non-negative integer"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(f.made, nullptr);
}

// With referencing, a pattern that leaves the travel is refused before the rig is prepared
// (nothing moved, the servos never switched on).
TEST(RunSession, APatternOutsideTheTravelIsRefusedBeforeReferencing) {
  Factory f;
  RunOptions o = moving_options("travel");
  o.patterns_file =
      write_file("travel.txt", "dt=5000: fx(t)=abs(20), fy(t)=0, fz(t)=0, videoRate=0;");
  o.reference = true;
  RunSession s(o, f.get());
  try {
    s.run();
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("fx(t) abs(20) is outside the travel"), std::string::npos) << what;
    EXPECT_NE(what.find("\nnothing was moved"), std::string::npos) << what;
  }
  ASSERT_NE(f.made, nullptr);
  EXPECT_EQ(f.made->prepare_calls, 0);
}

// Without referencing, a rig that is not ready is refused with what is wrong; nothing moves.
TEST(RunSession, ARigThatIsNotReadyIsRefusedWithoutReferencing) {
  Factory f;
  f.next->problems = {"X axis: servo off"};
  std::vector<std::string> messages;
  RunOptions o = moving_options("notready");
  o.message = [&](const std::string& m) { messages.push_back(m); };
  RunSession s(o, f.get());
  try {
    s.run();
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "the rig is not ready, nothing was moved:\n  X axis: servo off\n(run with "
              "--reference to switch the servos on and reference the axes first)");
  }
  EXPECT_EQ(f.made->prepare_calls, 0);
  for (const auto& a : f.made->rig.axes) EXPECT_EQ(a.position_mm(), 0.0);
  EXPECT_EQ(messages, std::vector<std::string>{"note: scripted notice"});
  EXPECT_EQ(lines_of(o.log_file), 0) << "no log is written for a refused run";
}

// With referencing the same rig is prepared (reference = true), then ready, and runs.
TEST(RunSession, ReferencingPreparesTheRigThenRuns) {
  Factory f;
  f.next->problems = {"X axis: not referenced"};
  std::vector<std::string> messages;
  RunOptions o = moving_options("referenced");
  o.reference = true;
  o.message = [&](const std::string& m) { messages.push_back(m); };
  RunSession s(o, f.get());
  const SessionResult r = s.run();
  EXPECT_EQ(f.made->prepare_calls, 1);
  EXPECT_EQ(r.outcome(), Outcome::kCompleted);
  EXPECT_EQ(r.summary.periods, 100);
  EXPECT_EQ(r.log_rows, 100);
  EXPECT_EQ(messages,
            (std::vector<std::string>{"note: scripted notice",
                                      "preparing scripted rig: servo on, referencing..."}));
}

// A stop signal during referencing ends the session before the run: no log.
TEST(RunSession, ASigtermDuringReferencingEndsTheSessionBeforeTheRun) {
  Factory f;
  f.next->raise_in_prepare = SIGTERM;
  RunOptions o = moving_options("sigterm_prepare");
  o.reference = true;
  RunSession s(o, f.get());
  try {
    s.run();
    FAIL();
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), SIGTERM);
    EXPECT_EQ(std::string(e.what()), "terminated during the preparation; the run did not start");
  }
  for (const auto& a : f.made->rig.axes) EXPECT_EQ(a.position_mm(), 0.0);
  EXPECT_EQ(lines_of(o.log_file), 0);
}

// A real-time backend gets the threaded log writer and the real-time setup (priority 0:
// nothing asked for); every row reaches the file.
TEST(RunSession, ARealTimeRigGetsTheThreadedWriter) {
  Factory f;
  f.next->real_time_ = true;
  RunOptions o = moving_options("threaded");
  o.realtime_priority = 0;
  RunSession s(o, f.get());
  const SessionResult r = s.run();
  EXPECT_TRUE(r.real_time);
  EXPECT_FALSE(r.realtime_text.empty());
  EXPECT_EQ(r.outcome(), Outcome::kCompleted);
  EXPECT_EQ(r.log_rows, 100);
  EXPECT_EQ(lines_of(o.log_file), 100);
  const std::string text = format_run_summary(s, r);  // its last line: the timing
  const std::size_t last = text.rfind('\n', text.size() - 2);
  ASSERT_NE(last, std::string::npos) << text;
  EXPECT_EQ(text.compare(last + 1, 13, "  timing:    "), 0) << text;
}

// The control defaults reach the run: a clock that reports a growing streak of missed
// deadlines ends the run after ControlOptions' default of 10 in a row.
TEST(RunSession, TheDefaultMissedDeadlineLimitIsTen) {
  EXPECT_EQ(RunOptions{}.control.max_missed_deadlines, 10);
  struct LateClock final : hw::Clock {
    hw::Clock* inner = nullptr;
    long periods = 0;
    double now_s() override { return inner->now_s(); }
    void wait_until(double t) override {
      inner->wait_until(t);
      ++periods;
    }
    long missed_streak() const override { return periods > 30 ? periods - 30 : 0; }
  };
  struct LateBackend final : hw::RigBackend {
    hw::testing::ScriptedRig rig;
    LateClock clock;
    hw::RigHandles handles() override {
      hw::RigHandles h = rig.handles();
      clock.inner = &rig.clock;
      h.clock = &clock;
      return h;
    }
    const char* name() const override { return "late rig"; }
  };
  RunOptions o = moving_options("late");
  RunSession s(o, [] { return std::make_unique<LateBackend>(); });
  const SessionResult r = s.run();
  EXPECT_EQ(r.outcome(), Outcome::kFault);
  EXPECT_NE(r.summary.stop_reason.find("missed deadlines"), std::string::npos)
      << r.summary.stop_reason;
  // The streak reaches 10 at the 40th wait; the run stops within a period of it.
  EXPECT_GE(r.summary.periods, 38);
  EXPECT_LE(r.summary.periods, 41);
}

// check(): what run would refuse, reported instead of thrown, without writing the log.
TEST(RunSession, CheckReportsTheRigsProblemsAndWritesNothing) {
  Factory f;
  f.next->problems = {"Y axis: not referenced"};
  RunOptions o = moving_options("check");
  RunSession s(o, f.get());
  const CheckResult c = s.check();
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(c.issues.empty());
  EXPECT_EQ(c.rig_problems, std::vector<std::string>{"Y axis: not referenced"});
  EXPECT_EQ(c.patterns, 1u);
  EXPECT_DOUBLE_EQ(c.total_s, 2.0);
  EXPECT_EQ(c.backend_name, "scripted rig");
  EXPECT_EQ(lines_of(o.log_file), 0);
}

// The summary of a run on the simulated reference rig: the `ipamacs run` block.
TEST(RunReport, TheSummaryOfASawtoothRunOnTheSimulatedRig) {
  RunOptions o;
  o.patterns_file = kData + "/patterns/sawtooth.txt";
  o.rig_file = kData + "/rig/reference.toml";
  o.calibration_file = kData + "/calibration/reference.calib";
  o.log_file = temp("sawtooth.tsv");
  o.catch_signals = false;
  RunSession s(o, [&] { return hw::make_rig_backend(o.rig_file, 1); });
  const SessionResult r = s.run();
  ASSERT_EQ(r.outcome(), Outcome::kCompleted) << r.summary.stop_reason;
  const std::string text = format_run_summary(s, r);
  EXPECT_EQ(text.rfind("run: " + o.patterns_file +
                           " on the simulated rig at 50 Hz (mean, 10 samples, velocity correction "
                           "on, formulas: absolute trajectory)\n  patterns:  9 of 9 run, ",
                       0),
            0u)
      << text;
  EXPECT_NE(
      text.find("\n  log:       " + std::to_string(r.log_rows) + " rows -> " + o.log_file + "\n"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("\n  speed:     "), std::string::npos) << text;
  EXPECT_EQ(format_run_stop(r), "");
  EXPECT_EQ(run_stop_message(r), "");
}

TEST(RunReport, OneLineNotes) {
  controller::RunSummary s;
  EXPECT_EQ(run_note(s), "");
  s.limit_events = 3;
  s.first_limit_s = 0.5;
  s.first_limit_axis = 1;
  s.first_limit_what = "travel limit";
  EXPECT_EQ(run_note(s), "3 clip(s), first at 0.50 s: Y axis at its travel limit");
  EXPECT_EQ(first_clip_text(s), "Y axis at its travel limit");
  s.aborted = true;
  s.duration_s = 1.234;
  s.stop_reason = "normal force above the force limit";
  EXPECT_EQ(run_note(s, 3), "aborted at 1.234 s: normal force above the force limit");
}

}  // namespace
}  // namespace ipamacs::session
