#include "experiments/tracking_study.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <stdexcept>
#include <thread>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "core/r_squared.h"
#include "hw/forwarding_axis.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_file.h"

namespace ipamacs::experiments {
namespace {

struct Rows final : controller::LogSink {
  std::vector<controller::LogRow> rows;
  void write(const controller::LogRow& r) noexcept override { rows.push_back(r); }
};

// Records, at each encoder reading of X, the profile (commanded) position at that instant: the
// law's own tracking, without the servo's following error that the encoder adds.
class ProfileTap final : public hw::ForwardingAxis {
 public:
  using ForwardingAxis::ForwardingAxis;
  double position_mm() const override {
    const double x = ForwardingAxis::position_mm();
    readings.push_back({x, profile_position_mm()});
    return x;
  }
  mutable std::vector<std::pair<double, double>> readings;  // (encoder, profile) [mm]
};

struct Segment {
  double duration_s;
  std::function<double(double)> f;
};

std::vector<Segment> segments_of(const std::string& name, std::string& text) {
  if (name == "sawtooth" || name == "sawtooth_abs") {
    // sawtooth_abs: data/patterns/sawtooth_absolute.txt, the same legs as absolute moves.
    const bool absolute = name == "sawtooth_abs";
    std::vector<Segment> s;
    for (int i = 0; i < 9; ++i) {
      const double sign = i % 2 == 0 ? 1.0 : -1.0;
      const char* leg =
          absolute ? (sign > 0 ? "abs(0.5)" : "abs(0)") : (sign > 0 ? "0.5*t" : "-0.5*t");
      text += std::string("dt=1000: fx(t)=") + leg + ", fy(t)=0, fz(t)=0, videoRate=0;\n";
      s.push_back({1.0, [sign](double t) { return 0.5 * sign * t; }});
    }
    return s;
  }
  double amp = 0, w = 0;
  if (name == "sine1")
    amp = 0.5, w = 3;
  else if (name == "sine2")
    amp = 0.25, w = 10;
  else if (name == "sine3")
    amp = 0.1, w = 30;
  else
    throw std::invalid_argument("unknown tracking case '" + name +
                                "' (sine1, sine2, sine3, sawtooth, sawtooth_abs)");
  char buf[160];
  std::snprintf(buf, sizeof buf, "dt=10000: fx(t)=%g*sin(%g*t), fy(t)=0, fz(t)=0, videoRate=0;\n",
                amp, w);
  text = buf;
  return {{10.0, [amp, w](double t) { return amp * std::sin(w * t); }}};
}

}  // namespace

TrackingCase run_tracking_case(const std::string& rig_file, const std::string& calibration_file,
                               double acceleration_mm_s2, const std::string& name, double rate_hz,
                               bool published, bool correction) {
  TrackingCase c;
  c.name = name;
  c.rate_hz = rate_hz;
  c.published = published;
  c.correction = correction;
  std::string text;
  const std::vector<Segment> segments = segments_of(name, text);
  model::RigParams params = model::load_rig_params(rig_file);
  if (acceleration_mm_s2 > 0) {
    for (auto& st : params.stages) st.acceleration_mm_s2 = acceleration_mm_s2;
  }
  hw::SimRig rig(params);
  hw::RigHandles handles = rig.handles();
  ProfileTap tap(*handles.axes[0]);
  handles.axes[0] = &tap;
  controller::ControlOptions o;
  o.frequency_hz = rate_hz;
  o.velocity_correction = correction;
  o.published_formula = published;
  o.following_error_limit_mm = 0;  // slow profiles lag far behind: measured, not stopped
  controller::ControlProgram program(controller::parse_pattern_file(text, name),
                                     controller::load_calibration_file(calibration_file), o,
                                     handles);
  Rows log;
  const controller::RunSummary s = program.run(log);
  if (s.aborted) throw std::runtime_error(name + ": the run stopped: " + s.stop_reason);
  c.uncorrectable = s.uncorrectable;
  const double x0 = log.rows.empty() ? 0.0 : log.rows.front().position_mm[0];
  double duration = 0.0;
  for (const Segment& g : segments) duration += g.duration_s;
  double lo = 1e300, hi = -1e300;
  std::vector<double> ideal(log.rows.size()), position(log.rows.size());
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    // The ideal at the instant the position belongs to (the encoder latch at the servo cycle
    // at or after n·T, LogRow::read_time_s), not at n·T: comparing a position latched up to
    // 409.6 µs later with the ideal at n·T adds up to v·409.6 µs of error that has nothing to
    // do with the law (1.2 µm at sine3's 3 mm/s), and it made R² fall with the rate.
    const double t = log.rows[k].read_time_s;
    double base = x0, t0 = 0;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const Segment& g = segments[i];
      if (t < t0 + g.duration_s - 1e-9 || i + 1 == segments.size()) {
        ideal[k] = base + g.f(t - t0) - g.f(0);
        break;
      }
      base += g.f(g.duration_s) - g.f(0);
      t0 += g.duration_s;
    }
    const double x = position[k] = log.rows[k].position_mm[0];
    // The steady oscillation: after the start's first second and before the last, where the
    // formula's end (it holds its last value) is within the position law's 0.3 s preview.
    if (log.rows[k].time_s >= 1.0 && log.rows[k].time_s <= duration - 1.0) {
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
  }
  // The profile at each row's reading: the rows are the period readings, in order, among all
  // the readings of X (a row's position is the one read at its period's start).
  std::vector<double> profile(log.rows.size(), std::nan(""));
  for (std::size_t k = 0, j = 0; k < log.rows.size(); ++k) {
    while (j < tap.readings.size() && tap.readings[j].first != log.rows[k].position_mm[0]) ++j;
    if (j < tap.readings.size()) profile[k] = tap.readings[j++].second;
  }
  double sse_f = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    sse_f += (profile[k] - position[k]) * (profile[k] - position[k]);
  }
  c.r2 = core::r_squared(position, ideal);
  c.r2_profile = core::r_squared(profile, ideal);  // NaN if a row's profile was not found
  c.following_rms_mm = std::sqrt(sse_f / static_cast<double>(log.rows.size()));
  c.amplitude_mm = 0.5 * (hi - lo);
  return c;
}

TrackingStudyResult run_tracking_study(const TrackingStudyOptions& o) {
  TrackingStudyResult r;
  for (const std::string& name : o.cases) {
    for (double rate : o.rates_hz) {
      for (bool published : {false, true}) {
        for (bool correction : {true, false}) {
          TrackingCase c;
          c.name = name, c.rate_hz = rate, c.published = published, c.correction = correction;
          r.cases.push_back(c);
        }
      }
    }
  }
  std::atomic<std::size_t> next{0};
  const unsigned n = o.threads ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  std::vector<std::string> errors(r.cases.size());
  for (unsigned t = 0; t < n; ++t) {
    pool.emplace_back([&]() {
      for (std::size_t k; (k = next++) < r.cases.size();) {
        TrackingCase& c = r.cases[k];
        try {
          c = run_tracking_case(o.rig_file, o.calibration_file, o.acceleration_mm_s2, c.name,
                                c.rate_hz, c.published, c.correction);
        } catch (const std::exception& e) {
          errors[k] = e.what();
        }
      }
    });
  }
  for (std::thread& t : pool) t.join();
  for (const std::string& e : errors) {
    if (!e.empty()) throw std::runtime_error(e);
  }
  return r;
}

const TrackingCase* TrackingStudyResult::find(const std::string& name, double rate, bool published,
                                              bool correction) const {
  for (const TrackingCase& c : cases) {
    if (c.name == name && c.rate_hz == rate && c.published == published &&
        c.correction == correction) {
      return &c;
    }
  }
  return nullptr;
}

std::string TrackingStudyResult::table() const {
  std::string out =
      "| case | rate | default, corrected | default, uncorrected | published, corrected | "
      "published, uncorrected |\n|---|---:|---:|---:|---:|---:|\n";
  std::vector<std::pair<std::string, double>> keys;
  for (const TrackingCase& c : cases) {
    if (std::find(keys.begin(), keys.end(), std::make_pair(c.name, c.rate_hz)) == keys.end()) {
      keys.emplace_back(c.name, c.rate_hz);
    }
  }
  char buf[96];
  for (const auto& [name, rate] : keys) {
    std::snprintf(buf, sizeof buf, "| %s | %g Hz |", name.c_str(), rate);
    out += buf;
    for (bool published : {false, true}) {
      for (bool correction : {true, false}) {
        const TrackingCase* c = find(name, rate, published, correction);
        if (c) {
          std::snprintf(buf, sizeof buf, " %.6f |", c->r2);
        } else {
          std::snprintf(buf, sizeof buf, " – |");
        }
        out += buf;
      }
    }
    out += "\n";
  }
  return out;
}

std::string TrackingStudyResult::verdict(double accel) const {
  std::string out;
  char buf[320];
  auto line = [&](bool met, const std::string& what) {
    out += std::string(met ? "met     " : "NOT met ") + what + "\n";
  };
  if (accel > 0) {
    struct Sine {
      const char* name;
      double amp, w;
    };
    for (const Sine& g : {Sine{"sine1", 0.5, 3}, Sine{"sine2", 0.25, 10}, Sine{"sine3", 0.1, 30}}) {
      for (double rate : {50.0, 200.0, 1000.0}) {
        const TrackingCase* dc = find(g.name, rate, false, true);
        const TrackingCase* du = find(g.name, rate, false, false);
        const TrackingCase* pc = find(g.name, rate, true, true);
        const TrackingCase* pu = find(g.name, rate, true, false);
        if (!dc || !du || !pc || !pu) continue;
        std::snprintf(buf, sizeof buf,
                      "%s at %g Hz: default law R² >= published uncorrected: %.6f (corrected), "
                      "%.6f (uncorrected) vs %.6f",
                      g.name, rate, dc->r2, du->r2, pu->r2);
        line(dc->r2 >= pu->r2 && du->r2 >= pu->r2, buf);
        std::snprintf(buf, sizeof buf,
                      "%s at %g Hz: published law with correction >= without: %.6f vs %.6f "
                      "(the law itself: tests/controller/position_tracking_run_test.cpp)",
                      g.name, rate, pc->r2, pu->r2);
        line(pc->r2 >= pu->r2, buf);
        const double P = 2 * 3.14159265358979323846 / g.w;
        const double bound = accel * P * P / 32;
        std::snprintf(buf, sizeof buf,
                      "%s at %g Hz: amplitude within 5 %% of %g mm (default law, from 1 s to 1 s "
                      "before the end): "
                      "%.4f mm corrected, %.4f mm uncorrected; |x''| <= %g mm/s² bounds any "
                      "periodic profile of period %.4f s to a·P²/32 = %.4f mm",
                      g.name, rate, g.amp, dc->amplitude_mm, du->amplitude_mm, accel, P, bound);
        line(std::fabs(dc->amplitude_mm - g.amp) <= 0.05 * g.amp &&
                 std::fabs(du->amplitude_mm - g.amp) <= 0.05 * g.amp,
             buf);
      }
    }
    return out;
  }
  if (const TrackingCase* c = find("sine3", 50, false, true)) {
    std::snprintf(buf, sizeof buf, "sine3 R² >= 0.995 at 50 Hz (default law): %.6f", c->r2);
    line(c->r2 >= 0.995, buf);
  }
  if (const TrackingCase* c = find("sine3", 1000, false, true)) {
    std::snprintf(buf, sizeof buf, "sine3 R² >= 0.9995 at 1 kHz (default law): %.6f", c->r2);
    line(c->r2 >= 0.9995, buf);
  }
  for (const char* name : {"sine1", "sine2", "sawtooth"}) {
    double worst = 1;
    for (const TrackingCase& c : cases) {
      if (c.name == name && !c.published && c.correction) worst = std::min(worst, c.r2);
    }
    std::snprintf(buf, sizeof buf, "%s R² >= 0.9995 at every rate (default law): lowest %.6f", name,
                  worst);
    line(worst >= 0.9995, buf);
  }
  for (const char* name : {"sine1", "sine2", "sine3", "sawtooth"}) {
    const TrackingCase* a = find(name, 50, false, true);
    const TrackingCase* b = find(name, 200, false, true);
    const TrackingCase* c = find(name, 1000, false, true);
    if (!a || !b || !c) continue;
    std::snprintf(buf, sizeof buf,
                  "%s R² does not fall from 50 to 200 to 1000 Hz (default law): %.7f, %.7f, %.7f; "
                  "the law's own (profile vs ideal) %.7f, %.7f, %.7f; servo following error "
                  "%.3f, %.3f, %.3f µm RMS",
                  name, a->r2, b->r2, c->r2, a->r2_profile, b->r2_profile, c->r2_profile,
                  a->following_rms_mm * 1e3, b->following_rms_mm * 1e3, c->following_rms_mm * 1e3);
    line(b->r2 >= a->r2 && c->r2 >= b->r2, buf);
  }
  return out;
}

}  // namespace ipamacs::experiments
