#include "experiments/wedge_grid.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "controller/calibration_file.h"
#include "controller/log_writer.h"
#include "controller/pattern_file.h"
#include "core/number_format.h"
#include "core/text_file.h"
#include "hw/forwarding_axis.h"
#include "hw/rig/rig_factory.h"
#include "hw/sim/sim_rig.h"
#include "session/run_report.h"
#include "tuning/step_metrics.h"

namespace ipamacs::experiments {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Log times are n·T in double; window edges are compared with this slack.
constexpr double kTimeSlackS = 1e-9;

// Shortest text that reads back as the same double ("0.25", "10", "0.01"), with at least
// the integer digits so that 10 is "10", not "1e+01".
// Numbers that must read back exactly (pattern files, logs' parameters).
std::string number(double v) { return core::round_trip(v); }

std::string fixed(const char* fmt, double v) { return core::format_finite(fmt, v); }

long whole_ms(double s) { return std::lround(s * 1e3); }

// Mean and standard deviation of y over a ≤ t < b (NaN without samples).
struct WindowStats {
  double mean = kNaN, std = kNaN;
  long n = 0;
};
WindowStats window(const std::vector<double>& t, const std::vector<double>& y, double a, double b) {
  WindowStats w;
  double sum = 0.0, sq = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] >= a - kTimeSlackS && t[k] < b - kTimeSlackS) {
      sum += y[k];
      ++w.n;
    }
  }
  if (w.n == 0) return w;
  w.mean = sum / static_cast<double>(w.n);
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] >= a - kTimeSlackS && t[k] < b - kTimeSlackS) sq += (y[k] - w.mean) * (y[k] - w.mean);
  }
  w.std = w.n > 1 ? std::sqrt(sq / static_cast<double>(w.n - 1)) : 0.0;
  return w;
}

class MemorySink final : public controller::LogSink {
 public:
  MemorySink(std::vector<controller::LogRow>& rows, std::size_t capacity) : rows_(rows) {
    rows_.reserve(capacity);  // nothing allocates inside the run
  }
  void write(const controller::LogRow& row) noexcept override {
    if (rows_.size() < rows_.capacity()) rows_.push_back(row);
  }

 private:
  std::vector<controller::LogRow>& rows_;
};

// Forwards every command to the Z axis and notes, per velocity command (one per period in
// force feedback), its size and — on the simulated rig — the noise-free normal force then.
class ZTap final : public hw::ForwardingAxis {
 public:
  ZTap(hw::MotionAxis& inner, const hw::SimRig* sim, double limit_mm_s, WedgeRun& run,
       std::vector<double>& true_pressing, std::size_t capacity)
      : ForwardingAxis(inner), sim_(sim), limit_(limit_mm_s), run_(run), true_(true_pressing) {
    true_.reserve(capacity);
  }
  void set_velocity(double v, double a, double d) override {
    run_.z_max_speed_mm_s = std::max(run_.z_max_speed_mm_s, std::fabs(v));
    if (std::fabs(v) >= limit_ * (1.0 - 1e-9)) ++run_.z_at_velocity_limit;
    if (sim_ && true_.size() < true_.capacity()) true_.push_back(-sim_->rig().true_force_z_mn());
    inner().set_velocity(v, a, d);
  }

 private:
  const hw::SimRig* sim_;
  double limit_;
  WedgeRun& run_;
  std::vector<double>& true_;
};

controller::ControlOptions control_for(const WedgeGridOptions& o, std::size_t gains_index) {
  controller::ControlOptions c = o.control;
  const WedgeGainsSet& set = o.gains_sets.at(gains_index);
  c.gains = set.gains.gains;
  c.pid_form = set.gains.form;
  return c;
}

double total_s(const WedgeGridOptions& o) { return o.hold_s + 2.0 * o.slide_s + o.final_s; }

WedgeRun run_case(const WedgeGridOptions& o, const controller::CalibrationFile& calibration,
                  std::size_t gains_index, double force_mn, double velocity_mm_s) {
  const auto start = std::chrono::steady_clock::now();
  WedgeRun run;
  run.gains_index = gains_index;
  run.force_mn = force_mn;
  run.velocity_mm_s = velocity_mm_s;
  run.name = wedge_run_name(force_mn, velocity_mm_s);
  run.pattern = wedge_pattern(o, force_mn, velocity_mm_s);
  const controller::ControlOptions control = control_for(o, gains_index);
  // Parsed and built per run: muparser objects and rigs are never shared between threads.
  controller::PatternFile patterns = controller::parse_pattern_file(run.pattern, run.name + ".txt");
  const hw::OpenedRig rig = hw::open_rig_backend(o.rig_file, o.seed);
  hw::RigHandles handles = rig.backend->handles();
  const auto rows = static_cast<std::size_t>(total_s(o) * control.frequency_hz) + 4;
  std::vector<double> true_pressing;
  ZTap tap(*handles.axes[2], rig.sim, control.force_velocity_limit_mm_s, run, true_pressing, rows);
  handles.axes[2] = &tap;
  controller::ControlProgram program(std::move(patterns), calibration, control, handles);
  MemorySink sink(run.log, rows);
  run.summary = program.run(sink);

  const std::vector<double> t = run.times_s(), y = run.pressing_mn();
  run.metrics = wedge_metrics(t, y, force_mn, o);
  run.true_overshoot_pct = kNaN;
  if (!true_pressing.empty()) {
    const std::size_t hold_rows =
        std::min(true_pressing.size(),
                 static_cast<std::size_t>(std::lround(o.hold_s * control.frequency_hz)));
    double peak = -1e300;
    for (std::size_t k = 0; k < hold_rows; ++k) peak = std::max(peak, true_pressing[k] - force_mn);
    run.true_overshoot_pct = std::max(0.0, peak) / force_mn * 100.0;
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

}  // namespace

std::string WedgeGainsSet::text() const {
  const controller::ForcePidGains& z = gains.gains[2];
  std::string s = "G = " + number(z.g) + ", Ti = " + number(z.ti) + ", Td = " + number(z.td);
  if (gains.form == controller::PidForm::kPublished) s += " (literal published law)";
  return s;
}

WedgeGainsSet published_gains_set() {
  WedgeGainsSet s;
  s.label = "published";
  return s;
}

WedgeGainsSet load_gains_set(const std::string& spec) {
  WedgeGainsSet s;
  const std::size_t eq = spec.find('=');
  if (eq != std::string::npos && eq > 0 && spec.find('/') > eq) {
    s.label = spec.substr(0, eq);
    s.file = spec.substr(eq + 1);
  } else {
    s.file = spec;
    s.label = std::filesystem::path(spec).stem().string();
  }
  if (s.file.empty()) throw std::runtime_error("--gains '" + spec + "': no file name");
  s.gains = controller::load_gains_file(s.file);
  return s;
}

void WedgeGridOptions::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("wedge-grid: " + what); };
  if (gains_sets.empty()) fail("no gains set to run");
  for (std::size_t i = 0; i < gains_sets.size(); ++i) {
    const std::string& l = gains_sets[i].label;
    if (l.empty() || l == "." || l == ".." || l.find_first_of("/\\") != std::string::npos) {
      fail("gains label '" + l + "' is not usable as a directory name");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (gains_sets[j].label == l) {
        fail("two gains sets are labelled '" + l + "' (name them with --gains LABEL=FILE)");
      }
    }
    for (const controller::ForcePidGains& g : gains_sets[i].gains.gains) g.validate();
  }
  if (forces_mn.empty()) fail("no reference force");
  for (double f : forces_mn) {
    if (!(f > 0.0) || !(f < control.force_limit_mn)) {
      fail("reference force " + number(f) + " mN must be > 0 and below the force limit " +
           number(control.force_limit_mn) + " mN");
    }
  }
  if (velocities_mm_s.empty()) fail("no sliding velocity");
  for (double v : velocities_mm_s) {
    if (!(v > 0.0) || !std::isfinite(v)) fail("sliding velocity " + number(v) + " must be > 0");
  }
  control.validate();
  const double T = 1.0 / control.frequency_hz;
  auto whole = [&](double s, const char* what, double min_s) {
    if (!(s >= min_s) || s > 3600.0 || std::fabs(s * 1e3 - std::round(s * 1e3)) > 1e-6 ||
        std::fabs(s / T - std::round(s / T)) > 1e-6) {
      fail(std::string(what) + " " + number(s) + " s must be at least " + number(min_s) +
           " s, whole milliseconds and whole operation periods of " + number(T) + " s");
    }
  };
  whole(hold_s, "hold time", 1.0 + T);  // the hold offset averages the hold's last second
  whole(slide_s, "sliding time", T);
  whole(final_s, "final hold", 0.0);
  if (!(transient_s >= 0.0) || !(transient_s < slide_s - T / 2)) {
    fail("transient " + number(transient_s) + " s must be in [0, sliding time)");
  }
  if (!(reach_band > 0.0) || !(reach_band < 1.0)) fail("reach band must be in (0, 1)");
  if (video_rate_hz < 0) fail("video rate must be >= 0");
  if (threads < 0) fail("threads must be >= 0");
}

bool WedgeMetrics::finite() const {
  for (double v : {time_to_reach_s, overshoot_pct, settling_time_s, hold_offset_pct, hold_noise_pct,
                   offset_up_pct, offset_down_pct}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

WedgeMetrics wedge_metrics(const std::vector<double>& t, const std::vector<double>& y,
                           double force_mn, const WedgeGridOptions& o) {
  if (t.size() != y.size()) throw std::invalid_argument("wedge metrics: t and y differ in size");
  std::vector<double> th, yh;
  for (std::size_t k = 0; k < t.size() && t[k] < o.hold_s - kTimeSlackS; ++k) {
    th.push_back(t[k]);
    yh.push_back(y[k]);
  }
  if (th.size() < 3) throw std::invalid_argument("wedge metrics: fewer than 3 samples in the hold");
  const tuning::StepMetrics step = tuning::step_metrics(th, yh, 0.0, 0.0, force_mn, o.reach_band);
  WedgeMetrics m;
  m.time_to_reach_s = step.time_to_reach_s;
  m.overshoot_pct = step.overshoot_pct;
  m.settling_time_s = step.settling_time_s;
  const double pct = 100.0 / force_mn;
  const WindowStats hold = window(t, y, o.hold_s - 1.0, o.hold_s);
  m.hold_offset_pct = (hold.mean - force_mn) * pct;
  m.hold_noise_pct = hold.std * pct;
  const double up = o.hold_s, down = o.hold_s + o.slide_s;
  m.offset_up_pct = (window(t, y, up + o.transient_s, up + o.slide_s).mean - force_mn) * pct;
  m.offset_down_pct = (window(t, y, down + o.transient_s, down + o.slide_s).mean - force_mn) * pct;
  return m;
}

std::vector<double> WedgeRun::pressing_mn() const {
  std::vector<double> y;
  y.reserve(log.size());
  for (const controller::LogRow& r : log) y.push_back(-r.force_mn[1]);
  return y;
}

std::vector<double> WedgeRun::times_s() const {
  std::vector<double> t;
  t.reserve(log.size());
  for (const controller::LogRow& r : log) t.push_back(r.time_s);
  return t;
}

void WedgeRun::write_log(const std::string& path, const std::string& metadata) const {
  controller::LogWriter w(path, true, 256, metadata);  // rows from memory: many per write(2)
  for (const controller::LogRow& r : log) w.write(r);
  w.flush();
  if (!w.ok()) throw std::runtime_error(path + ": write failed");
}

std::string wedge_run_name(double force_mn, double velocity_mm_s) {
  return "wedge_" + number(force_mn) + "mN_" + number(velocity_mm_s) + "mm_s";
}

std::string wedge_pattern(const WedgeGridOptions& o, double force_mn, double velocity_mm_s) {
  const std::string f = "F(" + number(-force_mn) + ")";
  const std::string v = number(velocity_mm_s);
  const std::string video = std::to_string(o.video_rate_hz);
  auto entry = [&](double s, const std::string& fx, const std::string& rate) {
    return "dt=" + std::to_string(whole_ms(s)) + ": fx(t)=" + fx + ", fy(t)=0, fz(t)=" + f +
           ", videoRate=" + rate + ";\n";
  };
  std::string text =
      "# Force feedback on the 5 degree wedge (docs/protocols.md#wedge), one run of `ipamacs "
      "experiment "
      "wedge-grid`:\n# press with " +
      number(force_mn) + " mN, after " + number(o.hold_s) + " s slide up the wedge in X at +" + v +
      " mm/s for " + number(o.slide_s) + " s, then down.\n# Rig: " + o.rig_file +
      "\n# Re-run: ipamacs run THIS_FILE --rig RIG --calib CALIB [--gains GAINS] (see the "
      "grid's report)\n";
  text += entry(o.hold_s, "0", "0");
  text += entry(o.slide_s, v + "*t", video);
  text += entry(o.slide_s, "-" + v + "*t", video);
  if (whole_ms(o.final_s) > 0) text += entry(o.final_s, "0", "0");
  return text;
}

WedgeRun run_wedge_case(const WedgeGridOptions& o, std::size_t gains_index, double force_mn,
                        double velocity_mm_s) {
  o.validate();
  if (gains_index >= o.gains_sets.size())
    throw std::invalid_argument("wedge-grid: no such gains set");
  return run_case(o, controller::load_calibration_file(o.calibration_file), gains_index, force_mn,
                  velocity_mm_s);
}

WedgeGridSummary run_wedge_grid(const WedgeGridOptions& o, const WedgeProgressFn& progress) {
  o.validate();
  const controller::CalibrationFile calibration =
      controller::load_calibration_file(o.calibration_file);
  if (!calibration.z) {
    throw std::invalid_argument(calibration.source +
                                ": no z-koef entry: force feedback on Z needs the normal channel");
  }
  // Everything the control program would refuse, before anything runs.
  {
    std::unique_ptr<hw::RigBackend> backend = hw::make_rig_backend(o.rig_file, o.seed);
    std::string problems;
    for (std::size_t g = 0; g < o.gains_sets.size(); ++g) {
      const controller::ControlOptions control = control_for(o, g);
      for (double f : o.forces_mn) {
        for (double v : o.velocities_mm_s) {
          const std::string name = wedge_run_name(f, v);
          const controller::PatternFile p =
              controller::parse_pattern_file(wedge_pattern(o, f, v), name + ".txt");
          for (const controller::CheckIssue& i :
               controller::check_program(p, calibration, control, backend->handles())) {
            problems += (problems.empty() ? "" : "\n") + i.text();
          }
        }
      }
      if (!problems.empty()) break;  // the same problems would repeat for every gains set
    }
    if (!problems.empty()) throw std::invalid_argument(problems);
  }

  struct Job {
    std::size_t gains, force, velocity;
  };
  std::vector<Job> jobs;
  for (std::size_t g = 0; g < o.gains_sets.size(); ++g) {
    for (std::size_t f = 0; f < o.forces_mn.size(); ++f) {
      for (std::size_t v = 0; v < o.velocities_mm_s.size(); ++v) jobs.push_back({g, f, v});
    }
  }
  WedgeGridSummary s;
  s.options = o;
  s.runs.resize(jobs.size());
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  s.threads = std::clamp(o.threads > 0 ? o.threads : cores, 1, static_cast<int>(jobs.size()));
  std::vector<std::exception_ptr> errors(jobs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex report_mutex;
  int done = 0;
  const auto start = std::chrono::steady_clock::now();
  auto work = [&]() {
    while (!failed) {
      const std::size_t k = next++;
      if (k >= jobs.size()) break;
      try {
        const Job& j = jobs[k];
        s.runs[k] =
            run_case(o, calibration, j.gains, o.forces_mn[j.force], o.velocities_mm_s[j.velocity]);
        std::lock_guard<std::mutex> lock(report_mutex);
        ++done;
        if (progress) progress(s.runs[k], done, static_cast<int>(jobs.size()));
      } catch (...) {
        errors[k] = std::current_exception();
        failed = true;
      }
    }
  };
  if (s.threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < s.threads; ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
  }
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

const WedgeRun& WedgeGridSummary::run(std::size_t g, std::size_t f, std::size_t v) const {
  const std::size_t nf = options.forces_mn.size(), nv = options.velocities_mm_s.size();
  return runs.at((g * nf + f) * nv + v);
}

std::string WedgeGridSummary::table_markdown() const {
  std::ostringstream t;
  t << "| F_ref [mN] | v [mm/s]";
  for (const WedgeGainsSet& g : options.gains_sets) {
    t << " | reach [s] (" << g.label << ") | overshoot [%] (" << g.label << ") | offset up [%] ("
      << g.label << ") | offset down [%] (" << g.label << ")";
  }
  t << " |\n|---:|---:";
  for (std::size_t g = 0; g < options.gains_sets.size(); ++g) t << "|---:|---:|---:|---:";
  t << "|\n";
  std::string notes;
  for (std::size_t f = 0; f < options.forces_mn.size(); ++f) {
    for (std::size_t v = 0; v < options.velocities_mm_s.size(); ++v) {
      t << "| " << number(options.forces_mn[f]) << " | " << number(options.velocities_mm_s[v]);
      for (std::size_t g = 0; g < options.gains_sets.size(); ++g) {
        const WedgeRun& r = run(g, f, v);
        const WedgeMetrics& m = r.metrics;
        const bool flagged = r.summary.aborted || r.summary.limit_events > 0;
        t << " | " << fixed("%.2f", m.time_to_reach_s) << " | " << fixed("%.1f", m.overshoot_pct)
          << " | " << fixed("%+.2f", m.offset_up_pct) << " | " << fixed("%+.2f", m.offset_down_pct)
          << (flagged ? " *" : "");
        if (flagged) {
          notes += "* " + options.gains_sets[g].label + ", " + r.name + ": " +
                   session::run_note(r.summary, 2) + "\n";
        }
      }
      t << " |\n";
    }
  }
  if (!notes.empty()) t << "\n" << notes;
  return t.str();
}

std::string WedgeGridSummary::table_csv() const {
  std::ostringstream t;
  t << "gains,gains_file,g,ti,td,force_mn,velocity_mm_s,time_to_reach_s,overshoot_pct,"
       "true_overshoot_pct,settling_time_s,hold_offset_pct,hold_noise_pct,offset_up_pct,"
       "offset_down_pct,limit_events,first_limit,z_commands_at_force_velocity_limit,"
       "z_max_speed_mm_s,aborted,stop_reason,periods,wall_s\n";
  char buf[512];
  for (const WedgeRun& r : runs) {
    const WedgeGainsSet& g = options.gains_sets[r.gains_index];
    const controller::ForcePidGains& z = g.gains.gains[2];
    const WedgeMetrics& m = r.metrics;
    std::string first;
    if (r.summary.limit_events > 0) {
      first = std::string(1, "XYZ"[std::max(0, r.summary.first_limit_axis)]) + " " +
              r.summary.first_limit_what + " at " + fixed("%.3f", r.summary.first_limit_s) + " s";
    }
    std::snprintf(buf, sizeof buf,
                  "%s,%s,%.10g,%.10g,%.10g,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%ld,"
                  "%s,%ld,%.6g,%d,%s,%ld,%.4f\n",
                  g.label.c_str(), g.file.c_str(), z.g, z.ti, z.td, r.force_mn, r.velocity_mm_s,
                  m.time_to_reach_s, m.overshoot_pct, r.true_overshoot_pct, m.settling_time_s,
                  m.hold_offset_pct, m.hold_noise_pct, m.offset_up_pct, m.offset_down_pct,
                  r.summary.limit_events, first.c_str(), r.z_at_velocity_limit, r.z_max_speed_mm_s,
                  r.summary.aborted ? 1 : 0, r.summary.stop_reason.c_str(), r.summary.periods,
                  r.wall_s);
    t << buf;
  }
  return t.str();
}

std::string WedgeGridSummary::trace_path(const std::string& dir, std::size_t g,
                                         std::size_t f) const {
  return (std::filesystem::path(dir) / options.gains_sets.at(g).label /
          ("trace_" + number(options.forces_mn.at(f)) + "mN.tsv"))
      .string();
}

void WedgeGridSummary::write_files(const std::string& dir) const {
  const std::filesystem::path root(dir);
  std::filesystem::create_directories(root);
  for (std::size_t g = 0; g < options.gains_sets.size(); ++g) {
    std::filesystem::create_directories(root / options.gains_sets[g].label);
  }
  for (const WedgeRun& r : runs) {
    if (r.gains_index == 0) core::write_text_file(root / (r.name + ".txt"), r.pattern);
    r.write_log((root / options.gains_sets[r.gains_index].label / (r.name + ".tsv")).string(),
                options.log_metadata);
  }
  for (std::size_t g = 0; g < options.gains_sets.size(); ++g) {
    for (std::size_t f = 0; f < options.forces_mn.size(); ++f) {
      std::ostringstream t;
      t << options.log_metadata << "# time_s";
      std::size_t rows = 0;
      for (std::size_t v = 0; v < options.velocities_mm_s.size(); ++v) {
        t << "\tpressing_mn_at_" << number(options.velocities_mm_s[v]) << "_mm_s";
        rows = std::max(rows, run(g, f, v).log.size());
      }
      t << "\treference_mn\n";
      const double T = 1.0 / options.control.frequency_hz;
      char buf[48];
      for (std::size_t k = 0; k < rows; ++k) {
        std::snprintf(buf, sizeof buf, "%.6f", static_cast<double>(k) * T);
        t << buf;
        for (std::size_t v = 0; v < options.velocities_mm_s.size(); ++v) {
          const WedgeRun& r = run(g, f, v);
          if (k < r.log.size()) {
            std::snprintf(buf, sizeof buf, "\t%.6f", -r.log[k].force_mn[1]);
            t << buf;
          } else {
            t << "\tNaN";
          }
        }
        t << '\t' << number(options.forces_mn[f]) << '\n';
      }
      core::write_text_file(trace_path(dir, g, f), t.str());
    }
  }
  core::write_text_file(root / "wedge_grid.md",
                        core::markdown_metadata(options.log_metadata) + table_markdown());
  core::write_text_file(root / "wedge_grid.csv", options.log_metadata + table_csv());
}

std::string WedgeGridSummary::report() const {
  const WedgeGridOptions& o = options;
  std::ostringstream p;
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "Wedge grid (docs/protocols.md#wedge): %zu reference force(s) x %zu sliding velocit%s per "
      "gains set, "
      "control program at %g Hz (%s smoothing, %zu samples%s), on %s. Time to reach: from the "
      "start of the pattern (tip 7 mm above the wedge) to the first period whose smoothed "
      "force is within %g %% of the reference; overshoot: the largest excess over the "
      "reference before sliding starts (t < %g s); offsets: mean(F - F_ref)/F_ref over each "
      "sliding phase after its first %g s (+: presses harder). %zu runs in %.2f s wall on %d "
      "thread(s).",
      o.forces_mn.size(), o.velocities_mm_s.size(), o.velocities_mm_s.size() == 1 ? "y" : "ies",
      o.control.frequency_hz, controller::smoothing_kind_name(o.control.smoothing),
      o.control.samples,
      o.control.smoothing == controller::SmoothingKind::kLowPass
          ? (", cut-off " + number(o.control.cutoff_hz) + " Hz").c_str()
          : "",
      o.rig_file.c_str(), o.reach_band * 100.0, o.hold_s, o.transient_s, runs.size(), wall_s,
      threads);
  p << buf;
  const double x_span =
      *std::max_element(o.velocities_mm_s.begin(), o.velocities_mm_s.end()) * o.slide_s;
  std::snprintf(buf, sizeof buf,
                " X slides from 0 to +%g mm and back at the fastest velocity (travel +-12.5 "
                "mm on the reference stages; check_program() verified every pattern first).",
                x_span);
  p << buf;
  for (std::size_t g = 0; g < o.gains_sets.size(); ++g) {
    p << "\n\n" << o.gains_sets[g].label << " (" << o.gains_sets[g].text() << "):";
    for (std::size_t f = 0; f < o.forces_mn.size(); ++f) {
      // The hold is the same run for every velocity (same pattern, seed and rig): report it
      // once, then the sliding offsets' range over the velocities.
      const WedgeRun& first = run(g, f, 0);
      double up_lo = 1e300, up_hi = -1e300, dn_lo = 1e300, dn_hi = -1e300;
      bool same_hold = true;
      for (std::size_t v = 0; v < o.velocities_mm_s.size(); ++v) {
        const WedgeMetrics& m = run(g, f, v).metrics;
        up_lo = std::min(up_lo, m.offset_up_pct);
        up_hi = std::max(up_hi, m.offset_up_pct);
        dn_lo = std::min(dn_lo, m.offset_down_pct);
        dn_hi = std::max(dn_hi, m.offset_down_pct);
        same_hold = same_hold && m.time_to_reach_s == first.metrics.time_to_reach_s;
      }
      const WedgeRun& fastest = run(g, f, o.velocities_mm_s.size() - 1);
      std::snprintf(
          buf, sizeof buf,
          " %g mN: reach %s s%s, overshoot %s %% (noise-free force %s %%), hold %s %% (noise "
          "%s %%) before sliding; sliding up %s ... %s %%, down %s ... %s %% (at %g mm/s: %s "
          "/ %s %%);",
          o.forces_mn[f], fixed("%.2f", first.metrics.time_to_reach_s).c_str(),
          same_hold ? "" : " (differs between velocities)",
          fixed("%.1f", first.metrics.overshoot_pct).c_str(),
          fixed("%.1f", first.true_overshoot_pct).c_str(),
          fixed("%+.2f", first.metrics.hold_offset_pct).c_str(),
          fixed("%.2f", first.metrics.hold_noise_pct).c_str(), fixed("%+.2f", up_lo).c_str(),
          fixed("%+.2f", up_hi).c_str(), fixed("%+.2f", dn_lo).c_str(),
          fixed("%+.2f", dn_hi).c_str(), fastest.velocity_mm_s,
          fixed("%+.2f", fastest.metrics.offset_up_pct).c_str(),
          fixed("%+.2f", fastest.metrics.offset_down_pct).c_str());
      p << buf;
      if (first.z_at_velocity_limit > 0) {
        std::snprintf(buf, sizeof buf, " Z at the %g mm/s force-feedback limit for %ld periods;",
                      o.control.force_velocity_limit_mm_s, first.z_at_velocity_limit);
        p << buf;
      }
    }
    long clips = 0, aborted = 0;
    for (const WedgeRun& r : runs) {
      if (r.gains_index != g) continue;
      clips += r.summary.limit_events;
      aborted += r.summary.aborted ? 1 : 0;
    }
    std::snprintf(buf, sizeof buf,
                  " %ld clip(s) at axis velocity or travel limits, %ld aborted run(s).", clips,
                  aborted);
    p << buf;
  }
  return p.str();
}

}  // namespace ipamacs::experiments
