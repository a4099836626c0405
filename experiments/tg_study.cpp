#include "experiments/tg_study.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "core/number_format.h"
#include "hw/forwarding_axis.h"
#include "hw/rig/rig_factory.h"
#include "hw/sim/sim_rig.h"
#include "model/stage.h"

namespace ipamacs::experiments {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kAxisNames = "xyz";

// Shortest text that reads back as the same double, so the pattern says what was run
// (at least the integer digits, so 30 is "30", not "3e+01").
// Numbers that must read back exactly (pattern files, logs' parameters).
std::string number(double v) { return core::round_trip(v); }

// The study's instrument: forwards every command to the rig's axis and, at each velocity
// command, first reads what the card's trajectory generator holds at that instant (the
// command itself acts from the next servo cycle on).
class RecordingAxis final : public hw::ForwardingAxis {
 public:
  RecordingAxis(hw::MotionAxis& inner, const model::Stage& stage, hw::Clock& clock, TgLog& log)
      : ForwardingAxis(inner), stage_(stage), clock_(clock), log_(log) {}

  void set_velocity(double v, double a, double d) override {
    log_.time_s.push_back(clock_.now_s());
    log_.velocity_mm_s.push_back(v);
    log_.tg_position_mm.push_back(static_cast<double>(stage_.trajectory().position_counts()) /
                                  stage_.params().counts_per_mm());
    log_.profile_velocity_mm_s.push_back(stage_.commanded_velocity_mm_s());
    log_.encoder_mm.push_back(stage_.actual_position_mm());
    inner().set_velocity(v, a, d);
  }

 private:
  const model::Stage& stage_;
  hw::Clock& clock_;
  TgLog& log_;
};

// Roots of z^na + a₁z^(na−1) + … + a_na (the poles of 1/A(q)), as companion eigenvalues.
double largest_pole(const std::vector<double>& a) {
  const int na = static_cast<int>(a.size());
  if (na == 0) return 0.0;
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(na, na);
  for (int i = 0; i < na; ++i) companion(0, i) = -a[i];
  for (int i = 1; i < na; ++i) companion(i, i - 1) = 1.0;
  return companion.eigenvalues().cwiseAbs().maxCoeff();
}

class NullLog final : public controller::LogSink {
 public:
  void write(const controller::LogRow&) noexcept override {}
};

hw::OpenedRig make_sim(const std::string& rig_file) {
  hw::OpenedRig b = hw::open_rig_backend(rig_file);
  if (!b.sim) {
    throw std::runtime_error(rig_file +
                             ": the TG study reads the trajectory generator's commanded "
                             "position from the simulated rig; backend '" +
                             std::string(b.backend->name()) + "' does not offer it");
  }
  return b;
}

}  // namespace

void TgStudyOptions::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("tg-study: " + what); };
  if (frequencies_hz.empty()) fail("--freqs needs at least one frequency");
  if (!(command_hz > 0.0) || !std::isfinite(command_hz)) fail("command rate must be > 0 Hz");
  for (double f : frequencies_hz) {
    if (!(f > 0.0) || !(f < command_hz / 2.0)) {
      fail("frequency " + number(f) + " Hz must be in (0, " + number(command_hz / 2.0) +
           ") Hz (below the Nyquist frequency of the " + number(command_hz) + " Hz commands)");
    }
    if (duration_s * f < 1.0 - 1e-9) {
      fail("--duration " + number(duration_s) + " s is shorter than one period of " + number(f) +
           " Hz");
    }
  }
  if (!(amplitude_mm_s > 0.0) || !std::isfinite(amplitude_mm_s)) {
    fail("--amplitude must be > 0 mm/s");
  }
  if (!(duration_s > 0.0) || duration_s > 3600.0) fail("--duration must be in (0, 3600] s");
  if (axis < 0 || axis > 2) fail("axis must be 0 (X), 1 (Y) or 2 (Z)");
  orders.validate();
}

void TgLog::write_tsv(const std::string& path, const std::string& metadata) const {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  f.precision(12);
  f << metadata
    << "# time_s\tcommanded_velocity_mm_s\ttg_position_mm\tprofile_velocity_mm_s\tencoder_mm\n";
  for (std::size_t n = 0; n < time_s.size(); ++n) {
    f << time_s[n] << '\t' << velocity_mm_s[n] << '\t' << tg_position_mm[n] << '\t'
      << profile_velocity_mm_s[n] << '\t' << encoder_mm[n] << '\n';
  }
  f.close();
  if (!f) throw std::runtime_error(path + ": write failed");
}

std::string tg_sine_pattern(const TgStudyOptions& o, double frequency_hz) {
  // Position formula whose velocity is A·sin(2πft), starting at rest.
  const std::string w = "2*pi*" + number(frequency_hz);
  const std::string formula = number(o.amplitude_mm_s) + "/(" + w + ")*(1-cos(" + w + "*t))";
  std::string axes;
  for (int a = 0; a < 3; ++a) {
    axes += std::string("f") + kAxisNames[a] + "(t)=" + (a == o.axis ? formula : "0") + ", ";
  }
  return "dt=" + std::to_string(std::lround(o.duration_s * 1000.0)) + ": " + axes +
         "videoRate=0;\n";
}

TgLog record_tg_sine(const TgStudyOptions& o, double frequency_hz) {
  o.validate();
  const controller::PatternFile patterns = controller::parse_pattern_file(
      tg_sine_pattern(o, frequency_hz), "tg-study " + number(frequency_hz) + " Hz");
  hw::OpenedRig b = make_sim(o.rig_file);
  hw::RigHandles handles = b.backend->handles();
  TgLog log;
  log.frequency_hz = frequency_hz;
  const auto periods = static_cast<std::size_t>(std::lround(o.duration_s * o.command_hz)) + 2;
  for (auto* v : {&log.time_s, &log.velocity_mm_s, &log.tg_position_mm, &log.profile_velocity_mm_s,
                  &log.encoder_mm}) {
    v->reserve(periods);  // nothing allocates inside the run
  }
  RecordingAxis tap(*handles.axes[o.axis], b.sim->rig().stage(static_cast<model::Axis>(o.axis)),
                    *handles.clock, log);
  handles.axes[o.axis] = &tap;

  controller::ControlOptions control;
  control.frequency_hz = o.command_hz;
  control.velocity_correction = o.velocity_correction;
  // The published study fed the velocity sine through the published increments law (each
  // period's distance commanded as a velocity); the ARX fit is of that command path.
  control.published_formula = true;
  const double half_span_mm = o.amplitude_mm_s / (2.0 * kPi * frequency_hz);
  const hw::TravelLimits travel = handles.axes[o.axis]->travel_limits();
  if (half_span_mm >= std::min(-travel.min_mm, travel.max_mm)) {
    throw std::invalid_argument("tg-study " + number(frequency_hz) + " Hz: the sine spans ±" +
                                number(std::round(half_span_mm * 1e3) / 1e3) +
                                " mm (A/(2πf)), more than the travel " + number(travel.min_mm) +
                                " … " + number(travel.max_mm) +
                                " mm; lower --amplitude or raise the frequency");
  }
  std::array<double, 3> zero{0.0, 0.0, 0.0};
  zero[o.axis] = -half_span_mm;  // centres the motion: y = −A/(2πf)·cos 2πft
  control.zero_mm = zero;
  control.validate();
  controller::ControlProgram program(
      patterns, controller::load_calibration_file(o.calibration_file), control, handles);
  NullLog sink;
  const controller::RunSummary s = program.run(sink);
  if (s.aborted) {
    throw std::runtime_error("tg-study " + number(frequency_hz) + " Hz: " + s.stop_reason);
  }
  if (s.limit_events > 0) {
    throw std::runtime_error("tg-study " + number(frequency_hz) + " Hz: the control program " +
                             "clipped " + std::to_string(s.limit_events) +
                             " commands (first: " + s.first_limit_what + "); lower --amplitude");
  }
  if (log.time_s.size() < 4) throw std::runtime_error("tg-study: too few command periods");
  const double t0 = log.time_s.front();
  for (double& t : log.time_s) t -= t0;
  return log;
}

TgFrequencyResult fit_tg_log(const TgLog& log, const TgStudyOptions& o, double acceleration_mm_s2) {
  TgFrequencyResult r;
  r.frequency_hz = log.frequency_hz;
  const identification::Experiment e{log.velocity_mm_s, log.tg_position_mm};
  r.model = identification::fit_arx({e}, o.orders);
  const int from = r.model.first_row();
  r.r2_prediction = identification::r_squared(e.y, identification::predict(r.model, e), from);
  r.r2_simulation = identification::r_squared(e.y, identification::simulate(r.model, e), from);
  r.largest_pole = largest_pole(r.model.a);
  {
    std::vector<double> ideal(e.y.size());
    ideal[0] = e.y[0];
    for (std::size_t n = 1; n < e.y.size(); ++n) {
      ideal[n] = ideal[n - 1] + e.u[n - 1] / o.command_hz;
    }
    r.r2_integrator = identification::r_squared(e.y, ideal, from);
  }
  const auto [lo, hi] = std::minmax_element(e.y.begin(), e.y.end());
  r.position_amplitude_mm = 0.5 * (*hi - *lo);
  const double aT = acceleration_mm_s2 / o.command_hz;
  for (std::size_t n = 1; n < e.u.size(); ++n) {
    r.max_velocity_step_mm_s = std::max(r.max_velocity_step_mm_s, std::fabs(e.u[n] - e.u[n - 1]));
  }
  for (std::size_t n = 0; n < e.u.size(); ++n) {
    const double ramp = std::fabs(e.u[n] - log.profile_velocity_mm_s[n]) / aT;
    r.max_ramp_fraction = std::max(r.max_ramp_fraction, std::min(1.0, ramp));
  }
  return r;
}

TgStudySummary run_tg_study(const TgStudyOptions& o,
                            const std::function<void(const TgFrequencyResult&)>& on_result) {
  o.validate();
  TgStudySummary s;
  s.options = o;
  s.command_period_s = 1.0 / o.command_hz;
  {
    hw::OpenedRig b = make_sim(o.rig_file);  // fails early on a bad or non-simulated rig file
    const model::Stage& stage = b.sim->rig().stage(static_cast<model::Axis>(o.axis));
    s.servo_cycle_s = stage.params().units.cycle_s;
    s.acceleration_mm_s2 = b.backend->handles().axes[o.axis]->acceleration_mm_s2();
  }
  for (double f : o.frequencies_hz) {
    s.logs.push_back(record_tg_sine(o, f));
    s.results.push_back(fit_tg_log(s.logs.back(), o, s.acceleration_mm_s2));
    if (on_result) on_result(s.results.back());
  }
  return s;
}

namespace {

std::string coefficient_names(const identification::ArxOrders& o, const char* sep) {
  std::string h;
  for (int i = 0; i < o.na; ++i) h += sep + std::string("a") + std::to_string(i + 1);
  for (int j = 0; j < o.nb; ++j) h += sep + std::string("b") + std::to_string(j + 1);
  return h;
}

std::string coefficients(const identification::ArxModel& m, const char* sep, const char* fmt) {
  std::string s;
  char buf[64];
  for (double a : m.a) {
    std::snprintf(buf, sizeof buf, fmt, a);
    s += sep + std::string(buf);
  }
  for (double b : m.b) {
    std::snprintf(buf, sizeof buf, fmt, b);
    s += sep + std::string(buf);
  }
  return s;
}

}  // namespace

std::string r2_text(double r2) {
  return std::fabs(r2) < 1000.0 ? core::format("%.6f", r2) : core::format("%.3g", r2);
}

std::string TgStudySummary::table_markdown() const {
  std::ostringstream t;
  t << "| f [Hz] | rows" << coefficient_names(options.orders, " | ")
    << " | R² one-step prediction | R² free-run simulation | largest pole | R² ideal "
       "integrator (free run) | position amplitude [mm] | max ramp share of T |\n";
  t << "|---:|---:";
  for (int k = 0; k < options.orders.na + options.orders.nb; ++k) t << "|---:";
  t << "|---:|---:|---:|---:|---:|---:|\n";
  char buf[256];
  for (const TgFrequencyResult& r : results) {
    std::snprintf(buf, sizeof buf, "| %g | %ld", r.frequency_hz, r.model.rows);
    t << buf << coefficients(r.model, " | ", "%.7g");
    t << " | " << r2_text(r.r2_prediction) << " | " << r2_text(r.r2_simulation);
    std::snprintf(buf, sizeof buf, " | %.6f | ", r.largest_pole);
    t << buf << r2_text(r.r2_integrator);
    std::snprintf(buf, sizeof buf, " | %.4g | %.3f |\n", r.position_amplitude_mm,
                  r.max_ramp_fraction);
    t << buf;
  }
  return t.str();
}

std::string TgStudySummary::table_csv() const {
  std::ostringstream t;
  t << "frequency_hz,rows" << coefficient_names(options.orders, ",")
    << coefficient_names(options.orders, ",se_")
    << ",rank,r2_prediction,r2_simulation,largest_pole,r2_integrator,position_amplitude_mm,"
       "max_velocity_step_mm_s,max_ramp_fraction\n";
  char buf[256];
  for (const TgFrequencyResult& r : results) {
    std::snprintf(buf, sizeof buf, "%.10g,%ld", r.frequency_hz, r.model.rows);
    t << buf << coefficients(r.model, ",", "%.17g");
    for (const std::vector<double>* se : {&r.model.a_se, &r.model.b_se}) {
      for (double v : *se) {
        std::snprintf(buf, sizeof buf, ",%.6g", v);
        t << buf;
      }
    }
    std::snprintf(buf, sizeof buf, ",%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6f\n", r.model.rank,
                  r.r2_prediction, r.r2_simulation, r.largest_pole, r.r2_integrator,
                  r.position_amplitude_mm, r.max_velocity_step_mm_s, r.max_ramp_fraction);
    t << buf;
  }
  return t.str();
}

std::string TgStudySummary::report() const {
  std::ostringstream p;
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "TG study: velocity sines of %g mm/s on axis %c, commanded every %g ms by the "
                "control program (velocity correction %s), profile acceleration %g mm/s^2, "
                "servo cycle %g us (%.2f cycles per command period); ARX %s from the commanded "
                "velocity to the TG's commanded position at each command instant.",
                options.amplitude_mm_s, std::toupper(kAxisNames[options.axis]),
                command_period_s * 1e3, options.velocity_correction ? "on" : "off",
                acceleration_mm_s2, servo_cycle_s * 1e6, command_period_s / servo_cycle_s,
                options.orders.text().c_str());
  p << buf;
  if (results.empty()) return p.str();
  double min_pred = 1.0;
  for (const TgFrequencyResult& r : results) min_pred = std::min(min_pred, r.r2_prediction);
  std::snprintf(buf, sizeof buf,
                " The one-step prediction (one period ahead of a measured position) keeps R2 >= "
                "%.6f at every frequency: the position changes little in one period.",
                min_pred);
  p << buf;
  // The free run: up to which frequency it explains 99 % of the variance, and what fails.
  std::size_t good = 0;
  while (good < results.size() && results[good].r2_simulation >= 0.99) ++good;
  if (good == results.size()) {
    std::snprintf(buf, sizeof buf,
                  " The free-run simulation explains >= 99 %% of the variance at every "
                  "frequency (lowest R2 %s).",
                  r2_text(results.back().r2_simulation).c_str());
    p << buf;
  } else {
    const TgFrequencyResult& bad = results[good];
    if (good > 0) {
      std::snprintf(buf, sizeof buf,
                    " The free-run simulation explains >= 99 %% of the variance up to %g Hz; "
                    "at %g Hz its R2 is %s",
                    results[good - 1].frequency_hz, bad.frequency_hz,
                    r2_text(bad.r2_simulation).c_str());
    } else {
      std::snprintf(buf, sizeof buf,
                    " The free-run simulation explains less than 99 %% of the variance already "
                    "at %g Hz (R2 %s)",
                    bad.frequency_hz, r2_text(bad.r2_simulation).c_str());
    }
    p << buf;
    if (bad.largest_pole > 1.0) {
      std::snprintf(buf, sizeof buf,
                    ": least squares put the pole at |z| = %.6f > 1 there, so the model's free "
                    "run diverges (how far depends on the record: |z|^%ld over its %ld rows)",
                    bad.largest_pole, bad.model.rows, bad.model.rows);
      p << buf;
    }
    p << ".";
  }
  const TgFrequencyResult& lo = results.front();
  const TgFrequencyResult& hi = results.back();
  std::snprintf(buf, sizeof buf,
                " The ideal sampled integrator (a1 = -1, b1 = T = %g s, nothing fitted) runs "
                "free with R2 %s at %g Hz and %s at %g Hz: the TG ramps to each new velocity at "
                "the profile acceleration a, so a period moves u*T - D*|D|/(2a) with D the "
                "velocity step (docs/control_laws.md#velocity-correction), and it ramps for up to "
                "%.1f %% of a period at %g Hz "
                "(%.1f %% at %g Hz). D grows as A*2*pi*f*T while the position amplitude "
                "A/(2*pi*f) shrinks, and for a sine the lost distance is in phase with the "
                "position, so a one-step fit reads it as position feedback: a1 below -1.",
                command_period_s, r2_text(lo.r2_integrator).c_str(), lo.frequency_hz,
                r2_text(hi.r2_integrator).c_str(), hi.frequency_hz, 100.0 * hi.max_ramp_fraction,
                hi.frequency_hz, 100.0 * lo.max_ramp_fraction, lo.frequency_hz);
  p << buf;
  return p.str();
}

}  // namespace ipamacs::experiments
