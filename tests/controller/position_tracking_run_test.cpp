// Position formulas in the control program on the simulated reference rig: the published law
// reproduces main's numbers, the default law recovers a stall of the loop, tracking error is
// reported and can stop the run, and --trigger-with-motion starts the stage with the frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "controller/velocity_correction.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_file.h"

namespace ipamacs::controller {
namespace {

const std::string kData = std::string(IPAMACS_SOURCE_DIR) + "/data";

struct MemoryLog final : LogSink {
  std::vector<LogRow> rows;
  void write(const LogRow& r) noexcept override { rows.push_back(r); }
};

std::string sawtooth_text() {
  std::string t;
  for (int i = 0; i < 9; ++i) {
    t += std::string("dt=1000: fx(t)=") + (i % 2 == 0 ? "0.5*t" : "-0.5*t") +
         ", fy(t)=0, fz(t)=0, videoRate=0;\n";
  }
  return t;
}
double sawtooth(double t) {  // the ideal, chained at the ideal ends
  const int i = std::min(8, static_cast<int>(std::floor(t + 1e-9)));
  const double base = i % 2 == 0 ? 0.0 : 0.5;
  return base + (i % 2 == 0 ? 0.5 : -0.5) * (t - i);
}

double r_squared(const std::vector<LogRow>& rows, double (*ideal)(double)) {
  double mean = 0, sse = 0, sst = 0;
  for (const LogRow& r : rows) mean += r.position_mm[0];
  mean /= static_cast<double>(rows.size());
  for (const LogRow& r : rows) {
    const double x = r.position_mm[0];
    sse += (x - ideal(r.time_s)) * (x - ideal(r.time_s));
    sst += (x - mean) * (x - mean);
  }
  return 1.0 - sse / sst;
}

double sine1(double t) { return 0.5 * std::sin(3 * t); }
double sine2(double t) { return 0.25 * std::sin(10 * t); }
double sine3(double t) { return 0.1 * std::sin(30 * t); }

struct RunResult {
  RunSummary summary;
  std::vector<LogRow> rows;
};

RunResult run_on(hw::RigHandles h, const std::string& text, ControlOptions o) {
  ControlProgram program(parse_pattern_file(text, "p.txt"),
                         load_calibration_file(kData + "/calibration/reference.calib"), o, h);
  MemoryLog log;
  RunResult r;
  r.summary = program.run(log);
  r.rows = std::move(log.rows);
  return r;
}

RunResult run_sim(const std::string& text, ControlOptions o) {
  hw::SimRig rig(model::load_rig_params(kData + "/rig/reference.toml"));
  return run_on(rig.handles(), text, o);
}

RunResult run_sim_accel(const std::string& text, ControlOptions o, double accel_mm_s2) {
  model::RigParams params = model::load_rig_params(kData + "/rig/reference.toml");
  for (auto& st : params.stages) st.acceleration_mm_s2 = accel_mm_s2;
  hw::SimRig rig(params);
  o.following_error_limit_mm = 0;  // a slow profile lags far behind: measured, not stopped
  return run_on(rig.handles(), text, o);
}

std::string sine_text(const char* f) {
  return std::string("dt=10000: fx(t)=") + f + ", fy(t)=0, fz(t)=0, videoRate=0;";
}

// R² measured on main's code (before issue 14) on the reference rig: the published law with
// --published-formula must give them to 1e-6 wherever every period has a root (all uncorrected
// runs; corrected at 50 Hz: sine1 and the sawtooth; sine2 and sine3 have 1 and 2 periods
// without a root at the start from rest, where the published rule now commands v_ref).
TEST(PublishedFormula, ReproducesMainWhereEveryPeriodHasARoot) {
  struct Case {
    const char* name;
    double (*ideal)(double);
    std::string text;
    double freq;
    bool correction;
    double r2_main;
  };
  const std::vector<Case> cases = {
      {"sine1", sine1, sine_text("0.5*sin(3*t)"), 50, true, 0.999995621},
      {"sawtooth", sawtooth, sawtooth_text(), 50, true, 0.999984668},
      {"sine1", sine1, sine_text("0.5*sin(3*t)"), 50, false, 0.999798072},
      {"sine2", sine2, sine_text("0.25*sin(10*t)"), 50, false, 0.994053273},
      {"sine3", sine3, sine_text("0.1*sin(30*t)"), 50, false, 0.969985440},
      {"sawtooth", sawtooth, sawtooth_text(), 50, false, 0.999913283},
      {"sine3", sine3, sine_text("0.1*sin(30*t)"), 200, false, 0.934962116},
      {"sine3", sine3, sine_text("0.1*sin(30*t)"), 1000, false, 0.920570227},
  };
  for (const Case& c : cases) {
    ControlOptions o;
    o.frequency_hz = c.freq;
    o.velocity_correction = c.correction;
    o.published_formula = true;
    const RunResult r = run_sim(c.text, o);
    ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
    EXPECT_EQ(r.summary.formula_law, "published increments");
    if (c.correction) {
      EXPECT_EQ(r.summary.uncorrectable, 0) << c.name;
    }
    EXPECT_NEAR(r_squared(r.rows, c.ideal), c.r2_main, 1e-6)
        << c.name << " at " << c.freq << " Hz, correction " << c.correction;
  }
}

TEST(PositionTracking, DefaultLawTracksSine3AndNamesItself) {
  ControlOptions o;
  const RunResult r = run_sim(sine_text("0.1*sin(30*t)"), o);
  ASSERT_FALSE(r.summary.aborted);
  EXPECT_EQ(r.summary.formula_law, "absolute trajectory");
  EXPECT_GE(r_squared(r.rows, sine3), 0.995);  // published: 0.965
  // Tracking error: the worst axis-pattern is X of pattern 1; its max is the start from rest
  // (≈ (Aω)²/(2a) scale, 3²/400 = 22.5 µm bound), its RMS is microns.
  ASSERT_GE(r.summary.worst_tracking, 0);
  const TrackingError& w = r.summary.tracking[static_cast<std::size_t>(r.summary.worst_tracking)];
  EXPECT_EQ(w.axis, 0);
  EXPECT_EQ(w.rows, 500);
  EXPECT_LT(w.max_mm, 22.5e-3);
  EXPECT_GT(w.max_mm, 5e-3);
  EXPECT_LT(w.rms_mm, 2e-3);
  EXPECT_LT(w.max_at_s, 0.1);  // the start
}

// A command path 16 ms late (the twin's): after an abs() move ends, a formula that holds the
// axis still gets the arrival's last microns (the move acts late too). Planned from "now", a
// command that acts L late overcorrects by what the profile travels meanwhile: with e the
// error, p(n+1) = (L/T)·(p(n) − p(n−1)), roots z = 0.4 ± 0.8i at L/T = 0.8, |z| = 0.89 per
// period, 63° per period: it rings at ~8.8 Hz (about 2 reversals per 0.11 s) and loses only
// a factor 0.26 in 12 periods. Planned from where the profile will be when the command acts
// (ControlOptions::command_latency_s = L), the arrival is absorbed and the axis is still to
// the count 0.2 s into the hold.
TEST(PositionTracking, AKnownCommandLatencyDoesNotRing) {
  const std::string text =
      "dt=1000: fx(t)=abs(0.5), fy(t)=0, fz(t)=0, videoRate=0;\n"
      "dt=1000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n";
  model::RigParams params = model::load_rig_params(kData + "/rig/reference.toml");
  params.command_path.latency_s = 0.016;
  // Sign changes of the step from row to row, and the largest |x − 0.5| after 0.2 s of hold.
  auto measure = [&](double host_latency) {
    hw::SimRig rig(params);
    ControlOptions o;
    o.command_latency_s = host_latency;
    const RunResult r = run_on(rig.handles(), text, o);
    EXPECT_FALSE(r.summary.aborted);
    int reversals = 0;
    double late = 0, prev_step = 0;
    for (std::size_t n = 1; n < r.rows.size(); ++n) {
      if (r.rows[n].time_s < 1.0) continue;
      const double step = r.rows[n].position_mm[0] - r.rows[n - 1].position_mm[0];
      if (std::fabs(step) > 1.5e-4 && step * prev_step < 0) ++reversals;  // > 1 count
      if (std::fabs(step) > 1.5e-4) prev_step = step;
      if (r.rows[n].time_s > 1.2) late = std::max(late, std::fabs(r.rows[n].position_mm[0] - 0.5));
    }
    return std::make_pair(reversals, late);
  };
  const auto [rings, late_rings] = measure(0.0);
  const auto [calm, late_calm] = measure(0.016);
  EXPECT_GE(rings, 6);           // ≥ 3 cycles at ~8.8 Hz before it decays below a count
  EXPECT_GT(late_rings, 1e-3);   // microns still swinging 0.2 s into the hold
  EXPECT_LE(calm, 2);            // the arrival's own overshoot and return
  EXPECT_LE(late_calm, 2.5e-4);  // within two encoder counts (0.125 µm each)
}

TEST(PositionTracking, TrackingErrorAboveTheLimitStopsTheRun) {
  ControlOptions o;
  o.max_tracking_error_mm = 0.005;
  hw::SimRig rig(model::load_rig_params(kData + "/rig/reference.toml"));
  const RunResult r = run_on(rig.handles(), sine_text("0.1*sin(30*t)"), o);
  ASSERT_TRUE(r.summary.aborted);
  EXPECT_NE(r.summary.stop_reason.find("X axis: tracking error"), std::string::npos)
      << r.summary.stop_reason;
  EXPECT_NE(r.summary.stop_reason.find("above the limit 5 µm"), std::string::npos);
  EXPECT_EQ(static_cast<long>(r.rows.size()), r.summary.periods);  // log complete
  rig.rig().advance_to(rig.rig().time_s() + 0.2);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(rig.handles().axes[a]->velocity_mm_s(), 0.0) << a;
}

// A clock that stalls once: the wait for the period due at `at_s` returns `stall_s` late (the
// host was descheduled), as a real-time clock would after a stall, and counts an overrun.
class StallClock final : public hw::Clock {
 public:
  StallClock(hw::Clock& inner, double at_s, double stall_s)
      : inner_(inner), at_(at_s), stall_(stall_s) {}
  double now_s() override { return inner_.now_s(); }
  void wait_until(double t) override {
    if (!done_ && t >= at_ - 1e-9) {
      done_ = true;
      ++overruns_;
      inner_.wait_until(t + stall_);
      return;
    }
    inner_.wait_until(t);
  }
  long overruns() const override { return overruns_; }

 private:
  hw::Clock& inner_;
  double at_, stall_;
  bool done_ = false;
  long overruns_ = 0;
};

TEST(PositionTracking, RecoversAStallOfFivePeriodsAtASawtoothReversal) {
  // 100 ms stall (5 periods at 50 Hz) from 3.96 s, across the reversal at 4 s: the stage runs
  // on at +0.5 mm/s, 60 µm past the ideal. Back within 2 encoder counts (0.25 µm) within
  // 0.3 s of the stall's end, and within 2 counts at the end; the summary warns.
  hw::SimRig rig(model::load_rig_params(kData + "/rig/reference.toml"));
  const double count = rig.handles().axes[0]->encoder_resolution_mm();
  ASSERT_DOUBLE_EQ(count, 0.125e-3);
  // The run without the stall is the reference: on the sawtooth the steady deviation from the
  // ideal itself is 2–3 counts (the position is read up to one 409.6 µs servo cycle after the
  // row's time, 0.2 µm at 0.5 mm/s, plus a count of quantisation), so "back" is measured
  // against it: what the stall cost.
  std::vector<LogRow> reference;
  {
    ControlOptions o;
    reference = run_sim(sawtooth_text(), o).rows;
  }
  for (bool published : {false, true}) {
    hw::SimRig sim(model::load_rig_params(kData + "/rig/reference.toml"));
    hw::RigHandles h = sim.handles();
    StallClock clock(*h.clock, h.clock->now_s() + 0.2 /*tare*/ + 3.96, 0.1);
    h.clock = &clock;
    ControlOptions o;
    o.published_formula = published;
    const RunResult r = run_on(h, sawtooth_text(), o);
    ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
    ASSERT_EQ(r.rows.size(), reference.size());
    // The stall also shifts the 409.6 µs servo cycles against the period grid (0.1 s is 244.14
    // cycles), so the two runs read their encoders at instants up to a cycle apart: 2 counts
    // plus v·t_cycle = 0.205 µm.
    const double tol = 2 * count + 0.5 * 409.6e-6;
    double worst = 0, back = -1, last = 0;
    for (std::size_t k = 0; k < r.rows.size(); ++k) {
      const LogRow& row = r.rows[k];
      const double dev = std::fabs(row.position_mm[0] - reference[k].position_mm[0]);
      if (row.time_s > 4.06 + 1e-9) {
        if (dev > tol) {
          back = -1;
        } else if (back < 0) {
          back = row.time_s - 4.06;
        }
      }
      if (row.time_s > 4.0 && row.time_s < 4.2) worst = std::max(worst, dev);
      last = dev;
    }
    EXPECT_GT(worst, 0.04) << "the stall must cost tracking (test can fail)";
    if (published) {  // never made up: a permanent offset
      EXPECT_GT(last, 0.03);
      continue;
    }
    ASSERT_GE(back, 0) << "never back within 2 counts";
    EXPECT_LE(back, 0.3);
    EXPECT_LE(last, tol);
    EXPECT_GT(r.summary.late_cost_counts, 2.0);
    EXPECT_NE(r.summary.tracking_warning.find("late or missed control periods"), std::string::npos);
  }
}

// A slow card profile (issue 14): the stage cannot follow sine3 (90 mm/s² peak) at 60 mm/s²,
// nor sine2 (25 mm/s² peak) at 25 mm/s². The default law, with and without velocity
// correction, must track at least as well as the published law without correction (which
// commands the formula's increments and so can neither oscillate nor recover). Without
// correction the default law used to command v = (x₁ − p)/T every period, a deadbeat P law
// the acceleration limit turned into a limit cycle: R² −1.06 (sine3) and −0.81 (sine2).
// Measured now: 0.9403 / 0.9403 against 0.6062 (sine3, 60 mm/s²) and 0.9953 / 0.9952
// against 0.7727 (sine2, 25 mm/s²), corrected / uncorrected against published uncorrected.
// sine3 out-accelerates the profile, so the law plans over its preview (position_tracking.h
// case 3): before, chasing it gave 0.7589 at 50 Hz and 0.566 / 0.439 at 200 Hz / 1 kHz, worse
// than the published law there; now 0.940 / 0.962 / 0.955, tested ≥ 0.93 at every rate.
TEST(PositionTracking, SlowProfileNeverWorseThanThePublishedUncorrectedLaw) {
  struct Case {
    const char* name;
    double (*ideal)(double);
    std::string text;
    double accel;
  };
  const std::vector<Case> cases = {{"sine3", sine3, sine_text("0.1*sin(30*t)"), 60},
                                   {"sine2", sine2, sine_text("0.25*sin(10*t)"), 25}};
  for (const Case& c : cases) {
    ControlOptions published;
    published.published_formula = true;
    published.velocity_correction = false;
    const double r2_published = r_squared(run_sim_accel(c.text, published, c.accel).rows, c.ideal);
    EXPECT_LT(r2_published, 0.9) << "the profile must be too slow to follow (test can fail)";
    for (bool correction : {true, false}) {
      ControlOptions o;
      o.velocity_correction = correction;
      const RunResult r = run_sim_accel(c.text, o, c.accel);
      ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
      const double r2 = r_squared(r.rows, c.ideal);
      EXPECT_GE(r2, r2_published) << c.name << " at " << c.accel << " mm/s², correction "
                                  << correction;
    }
  }
  for (double rate : {50.0, 200.0, 1000.0}) {
    ControlOptions o;
    o.frequency_hz = rate;
    const RunResult r = run_sim_accel(sine_text("0.1*sin(30*t)"), o, 60);
    ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
    EXPECT_GE(r_squared(r.rows, sine3), 0.93) << rate << " Hz";
  }
}

// --published-formula with correction is worse than without at 60 mm/s² (0.5793 against
// 0.6062 on the rig, sine3 at 50 Hz), and that is the published law itself, not a fault of its
// no-root rule: the rule is applied as docs/control_laws.md#velocity-correction says (v_ref
// uncorrected in the 444 periods without a root), and the same law on an exact velocity-contouring
// profile (no servo, no encoder) gives 0.5668 corrected against 0.5726 uncorrected (444 periods
// without a root). Why: in a period with a root the correction lands the period's distance but ends
// up to a·T beyond v_ref (Δ = 2u/(1 + √(1 − 2u/(aT))), twice v_ref − v_act at the edge), so the
// next period starts further from its v_ref and has no root; there v_ref is commanded and the
// distance the ramp does not travel is lost for good (the law never makes it up). Without
// correction the profile lags v_ref but no period starts off that far.
TEST(PublishedFormula, WithCorrectionWorseThanWithoutOnASlowProfileIsTheLawItself) {
  const double a = 60, T = 0.02;
  auto model = [&](bool correction, long& no_root) {
    double p = 0, u = 0, mean = 0;
    std::vector<double> x, ideal;
    no_root = 0;
    for (int k = 0; k < 500; ++k) {
      const double t = k * T;
      x.push_back(p);
      ideal.push_back(sine3(t));
      const double v_ref = (sine3(t + T) - sine3(t)) / T;
      double v = v_ref;
      if (correction) {
        const CorrectionResult r = correct_type2(v_ref, u, a, T);
        if (r.exact) {
          v = r.v_new_mm_s;
        } else {
          ++no_root;
        }
      }
      p += type2_distance(v, u, a, T);
      u = std::fabs(v - u) <= a * T ? v : u + std::copysign(a * T, v - u);
    }
    for (double xi : x) mean += xi / 500;
    double sse = 0, sst = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      sse += (x[k] - ideal[k]) * (x[k] - ideal[k]);
      sst += (x[k] - mean) * (x[k] - mean);
    }
    return 1 - sse / sst;
  };
  long no_root_c = 0, no_root_u = 0;
  const double model_c = model(true, no_root_c), model_u = model(false, no_root_u);
  EXPECT_NEAR(model_c, 0.5668, 1e-3);
  EXPECT_NEAR(model_u, 0.5726, 1e-3);
  EXPECT_EQ(no_root_c, 444);
  EXPECT_LT(model_c, model_u);
  double rig[2];
  for (bool correction : {true, false}) {
    ControlOptions o;
    o.published_formula = true;
    o.velocity_correction = correction;
    const RunResult r = run_sim_accel(sine_text("0.1*sin(30*t)"), o, a);
    ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
    rig[correction ? 0 : 1] = r_squared(r.rows, sine3);
    if (correction) {
      EXPECT_EQ(r.summary.uncorrectable, 444);
    }
  }
  EXPECT_NEAR(rig[0], 0.5793, 1e-3);
  EXPECT_NEAR(rig[1], 0.6062, 1e-3);
  EXPECT_LT(rig[0], rig[1]);  // same order as the exact profile: the law, not the rig
}

// --trigger-with-motion: the first frame comes with the first command and the axis is under
// way within one period of it, at every rate, with and without correction; without the flag
// the published ~32 ms lag holds the axis back (so the check can fail).
TEST(TriggerWithMotion, AxisUnderWayWithinOnePeriodOfTheFirstFrame) {
  const std::string text = "dt=1000: fx(t)=0.5*t, fy(t)=0, fz(t)=0, videoRate=100;";
  for (double freq : {50.0, 200.0, 1000.0}) {
    for (bool correction : {true, false}) {
      for (bool flag : {true, false}) {
        ControlOptions o;
        o.frequency_hz = freq;
        o.velocity_correction = correction;
        o.trigger_with_motion = flag;
        const RunResult r = run_sim(text, o);
        ASSERT_FALSE(r.summary.aborted) << r.summary.stop_reason;
        std::size_t first_frame = r.rows.size();
        for (std::size_t k = 0; k < r.rows.size(); ++k) {
          if (r.rows[k].camera) {
            first_frame = k;
            break;
          }
        }
        ASSERT_LT(first_frame, r.rows.size());
        const double t_frame = r.rows[first_frame].time_s;
        // Under way within one period of the first frame: the encoder has moved by the
        // row after that period (2T: a count is 0.125 µm, the ramp from rest 0.4 µm at 1 kHz).
        const double T = 1.0 / freq;
        bool moved = false, moved_20ms = false;
        double dev_after_lag = 0;
        for (const LogRow& row : r.rows) {
          const double dt = row.time_s - t_frame;
          if (dt > 0 && dt <= 2 * T + 1e-9) moved = moved || row.position_mm[0] != 0.0;
          if (dt > 0 && dt <= 0.02 + 1e-9) moved_20ms = moved_20ms || row.position_mm[0] != 0.0;
          if (row.time_s >= 0.04 && row.time_s <= 0.1) {
            dev_after_lag =
                std::max(dev_after_lag, std::fabs(row.position_mm[0] - 0.5 * row.time_s));
          }
        }
        if (flag) {
          EXPECT_TRUE(moved) << freq << " Hz, correction " << correction;
          // 40–100 ms in: the ramp's start-from-rest lag only (0.5²/(2·200) = 0.6 µm), not
          // 32 ms of it (16 µm).
          EXPECT_LT(dev_after_lag, 5e-3) << freq << " Hz, correction " << correction;
        } else {
          EXPECT_FALSE(moved_20ms) << "without the flag the published lag holds the axis";
        }
      }
    }
  }
}

}  // namespace
}  // namespace ipamacs::controller
