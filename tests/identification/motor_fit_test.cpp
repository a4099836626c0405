// Motor fit (docs/protocols.md#motor-fit): parameters recovered from seeded synthetic sine
// responses of the drive model — encoder quantisation, amplifier noise, read-out glitches —
// from a start 50 % off; the voltage reconstruction, the result file and bad input.
#include "identification/motor_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "identification/log_table.h"
#include "model/open_loop.h"
#include "model/rig_file.h"

namespace ipamacs::identification {
namespace {

struct Sine {
  double hz, amplitude_v;
};
// The data set of data/motor/generate.sh.
constexpr Sine kSines[] = {{0.1, 2.0}, {1.0, 6.0}, {5.0, 8.0}, {20.0, 12.0}};

SineLog generate(const model::StageParams& truth, Sine s, double duration_s, std::uint64_t seed,
                 double noise_v, int glitches, double glitch_counts = 50.0,
                 std::vector<double>* exact_mm = nullptr) {
  model::OpenLoopOptions o;
  o.duration_s = duration_s;
  o.sample_rate_hz = 1000;
  o.voltage_noise_v = noise_v;
  o.encoder_glitches = glitches;
  o.glitch_counts = glitch_counts;
  o.seed = seed;
  SineLog log;
  log.name = std::to_string(s.hz) + " Hz";
  model::run_open_loop(
      truth, [&](double t) { return s.amplitude_v * std::sin(2 * M_PI * s.hz * t); }, o,
      [&](const model::OpenLoopSample& x) {
        log.time_s.push_back(x.time_s);
        log.voltage_v.push_back(x.voltage_v);
        log.position_mm.push_back(x.position_mm);
        if (exact_mm) exact_mm->push_back(x.encoder_exact_mm);
      });
  return log;
}

model::StageParams truth_params() {
  return model::load_stage_params(IPAMACS_SOURCE_DIR "/data/motor/truth.toml", model::Axis::kX);
}

model::StageParams fifty_percent_off(const model::StageParams& truth) {
  model::StageParams start = truth;
  start.drive.friction.viscous_nm_s_per_rad *= 1.5;
  start.drive.friction.coulomb_nm *= 0.5;
  start.drive.friction.static_nm *= 0.5;
  start.drive.dead_zone.upper_v *= 1.5;
  start.drive.dead_zone.lower_v *= 0.5;
  start.drive.velocity_backlash_rad_s *= 1.5;
  return start;
}

double relative_error(double fitted, double truth) { return std::fabs(fitted / truth - 1.0); }

TEST(MotorFit, RecoversTrueParametersFromFiftyPercentOff) {
  const model::StageParams truth = truth_params();
  ASSERT_EQ(truth.drive.velocity_backlash_rad_s, 2.0);
  std::vector<SineLog> logs;
  std::uint64_t seed = 1;
  for (const Sine& s : kSines) logs.push_back(generate(truth, s, 10.0, seed++, 0.01, 3));
  const MotorFitResult r = fit_motor(logs, fifty_percent_off(truth));
  std::puts(r.report().c_str());
  EXPECT_TRUE(r.converged) << r.termination;
  const model::DriveParams& f = r.fitted.drive;
  const model::DriveParams& t = truth.drive;
  EXPECT_LT(relative_error(f.friction.viscous_nm_s_per_rad, t.friction.viscous_nm_s_per_rad), 0.03);
  EXPECT_LT(relative_error(f.friction.coulomb_nm, t.friction.coulomb_nm), 0.03);
  EXPECT_LT(relative_error(f.dead_zone.upper_v, t.dead_zone.upper_v), 0.03);
  EXPECT_LT(relative_error(f.dead_zone.lower_v, t.dead_zone.lower_v), 0.03);
  // The backlash D [rad/s]: the encoder creeps at up to D/2 while the motor rests, so
  // an error δD shows as δD/2 rad/s of creep; within 3 % that is below one count
  // (1.6 mrad) per 30 ms rest at a zero crossing.
  EXPECT_LT(relative_error(f.velocity_backlash_rad_s, t.velocity_backlash_rad_s), 0.03);
  EXPECT_LT(0.5 * std::fabs(f.velocity_backlash_rad_s - 2.0) * 0.03, 2 * M_PI / 4000);
  // Static friction kept its start ratio to Coulomb friction (not free).
  EXPECT_NEAR(f.friction.static_nm / f.friction.coulomb_nm, 1.25, 1e-12);
  ASSERT_TRUE(r.covariance_ok);
  for (const FittedValue& v : r.values) {
    EXPECT_GT(v.standard_error, 0.0) << parameter_name(v.parameter);
    EXPECT_LT(v.standard_error, 0.05 * std::fabs(v.value)) << parameter_name(v.parameter);
    EXPECT_FALSE(v.at_bound) << parameter_name(v.parameter);
  }
  ASSERT_EQ(r.logs.size(), 4u);
  for (std::size_t i = 0; i < r.logs.size(); ++i) {
    EXPECT_GE(r.logs[i].r2_position, 0.95) << r.logs[i].name;
    EXPECT_GE(r.logs[i].r2_velocity, 0.95) << r.logs[i].name;
    EXPECT_NEAR(r.logs[i].frequency_hz, kSines[i].hz, 1e-3 * kSines[i].hz);
    EXPECT_GT(r.logs[i].r2_position, r.logs[i].r2_start - 1e-9);
  }
}

// Read-out glitches of 2000 counts: the Huber loss keeps them from pulling the fit.
TEST(MotorFit, GlitchesDoNotPullTheFit) {
  const model::StageParams truth = truth_params();
  std::vector<SineLog> clean, glitched;
  for (const Sine& s : {kSines[1], kSines[2]}) {
    clean.push_back(generate(truth, s, 3.0, 5, 0.0, 0));
    glitched.push_back(generate(truth, s, 3.0, 5, 0.0, 15, 2000.0));
  }
  MotorFitOptions o;
  o.free = parse_free_parameters("coulomb,deadzone");
  model::StageParams start = truth;  // the free ones 50 % off, the others true
  start.drive.friction.coulomb_nm *= 0.5;
  start.drive.friction.static_nm *= 0.5;
  start.drive.dead_zone.upper_v *= 1.5;
  start.drive.dead_zone.lower_v *= 0.5;
  const MotorFitResult a = fit_motor(clean, start, o);
  const MotorFitResult b = fit_motor(glitched, start, o);
  std::puts(a.report().c_str());
  std::puts(b.report().c_str());
  EXPECT_LT(relative_error(b.fitted.drive.friction.coulomb_nm, a.fitted.drive.friction.coulomb_nm),
            0.01);
  EXPECT_LT(relative_error(b.fitted.drive.dead_zone.upper_v, a.fitted.drive.dead_zone.upper_v),
            0.01);
  // The glitches are found as outliers and left out of R².
  EXPECT_GE(b.logs[0].outliers, 15);
  EXPECT_GT(b.logs[0].r2_position, 0.99);
}

// The model driven by the log's voltage (register values at the servo cycles that
// hold a sample, cubic interpolation between) against the same model driven by the
// card's actual register sequence: what the reconstruction cannot know is the value
// of the 59 % of servo cycles without a sample, which get the interpolated value
// (unrounded: within a fraction of the card's 0.73 mV register step of the value the
// card rounded). Over 2 s that stays below a quarter count, against the ½ count of
// quantisation in every reading.
TEST(MotorFit, VoltageReconstructionErrorIsBelowTheEncoderResolution) {
  const model::StageParams truth = truth_params();
  for (const Sine& s : kSines) {
    std::vector<double> exact;
    const SineLog log = generate(truth, s, 2.0, 1, 0.0, 0, 50.0, &exact);
    const std::vector<double> sim = simulate_log(truth, log);
    double worst = 0, worst_reading = 0;
    for (std::size_t n = 0; n < sim.size(); ++n) {
      worst = std::max(worst, std::fabs(sim[n] - (exact[n] - 0.5 / 8000.0)) * 8000.0);
      worst_reading = std::max(worst_reading, std::fabs(sim[n] - log.position_mm[n]) * 8000.0);
    }
    std::printf("%5.1f Hz: reconstruction %.3f counts, vs readings %.3f counts\n", s.hz, worst,
                worst_reading);
    EXPECT_LT(worst, 0.25) << s.hz << " Hz";
    EXPECT_LT(worst_reading, 0.5 + 0.25) << s.hz << " Hz";
  }
}

TEST(MotorFit, FreeParameterList) {
  const auto p = parse_free_parameters("viscous, deadzone,backlash");
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[1], MotorParameter::kUpper);
  EXPECT_EQ(p[2], MotorParameter::kLower);
  try {
    parse_free_parameters("viscous,stiction");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'stiction'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("coulomb"), std::string::npos);
  }
  EXPECT_THROW(parse_free_parameters(" , "), std::invalid_argument);
}

TEST(MotorFit, AMissingLineInALogFileIsReportedAtItsFileLine) {
  // The issue: a line missing in a `fit motor` log was reported "at sample 2". Line 1 is
  // the header, so the sample after the gap stands on file line 12.
  const model::StageParams truth = truth_params();
  const SineLog log = generate(truth, kSines[1], 0.5, 1, 0.0, 0);
  const std::string dir = testing::TempDir() + "motor_fit_test_missing_line/";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "gap.tsv";
  {
    std::ofstream out(path);
    out << "# time_s voltage_v position_mm\n";
    for (std::size_t k = 0; k < log.time_s.size(); ++k) {
      if (k == 10) continue;  // the missing line
      out << log.time_s[k] << " " << log.voltage_v[k] << " " << log.position_mm[k] << "\n";
    }
  }
  const SineLog gap = load_sine_log(path);
  EXPECT_EQ(gap.lines.front(), 2);
  EXPECT_EQ(gap.where(10), path + ":12");
  try {
    fit_motor({gap}, truth);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind(path + ":12: the motor fit needs a constant sample rate", 0),
        0u)
        << e.what();
  }
}

TEST(MotorFit, BadLogsGetClearErrors) {
  const model::StageParams truth = truth_params();
  SineLog log = generate(truth, kSines[1], 0.5, 1, 0.0, 0);
  SineLog gap = log;
  gap.time_s.erase(gap.time_s.begin() + 100);
  gap.voltage_v.erase(gap.voltage_v.begin() + 100);
  gap.position_mm.erase(gap.position_mm.begin() + 100);
  try {
    fit_motor({gap}, truth);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("constant sample rate"), std::string::npos) << e.what();
  }
  SineLog nan = log;
  nan.position_mm[7] = std::nan("");
  EXPECT_THROW(fit_motor({nan}, truth), std::invalid_argument);
  SineLog short_log = log;
  short_log.time_s.resize(10);
  short_log.voltage_v.resize(10);
  short_log.position_mm.resize(10);
  EXPECT_THROW(fit_motor({short_log}, truth), std::invalid_argument);
  EXPECT_THROW(fit_motor({}, truth), std::invalid_argument);

  const std::string path = testing::TempDir() + "no_position.tsv";
  {
    std::ofstream f(path);
    f << "# time_s\tvoltage_v\n";
    for (int n = 0; n < 30; ++n) f << n * 1e-3 << "\t1\n";
  }
  try {
    load_sine_log(path);
    FAIL();
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("position_mm"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ipamacs::identification
