#include "experiments/reproduce.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/log_writer.h"
#include "controller/pattern_file.h"
#include "core/input_file.h"
#include "core/number_format.h"
#include "core/text_file.h"
#include "core/toml_reader.h"
#include "experiments/filter_study.h"
#include "experiments/tg_study.h"
#include "experiments/tracking_study.h"
#include "experiments/wedge_grid.h"
#include "hw/sim/sim_rig.h"
#include "identification/log_table.h"
#include "identification/sensor_calibration.h"
#include "model/rig_file.h"
#include "model/rig_table.h"

namespace ipamacs::experiments {
namespace {

[[noreturn]] void raise_published_error(const std::string& m) { throw std::runtime_error(m); }

std::string num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

const char* kTrackingCases[] = {"sawtooth_abs", "sine1", "sine2", "sine3"};
const double kForces[] = {10, 5, 1, 0.5, 0.2};
const double kTgFrequencies[] = {0.1, 0.2, 0.5, 1, 2, 5};
const double kMassesMg[] = {43, 51, 66, 100, 168};
constexpr double kWedgeVelocity = 5.0;  // mm/s

std::string force_text(double f) { return num(f) + "mN"; }

std::vector<MetricDef> build_registry() {
  std::vector<MetricDef> m;
  const char* cases_text[] = {"the 0.5 mm sawtooth as absolute moves (sawtooth_absolute.txt)",
                              "sine1 = 0.5·sin(3t)", "sine2 = 0.25·sin(10t)",
                              "sine3 = 0.1·sin(30t)"};
  for (int i = 0; i < 4; ++i) {
    for (const char* c : {"c", "nc"}) {
      const bool corr = c[0] == 'c';
      m.push_back({std::string("tracking.") + kTrackingCases[i] + "." + c + ".r2", "tracking",
                   std::string("R² of logged X vs ideal, ") + cases_text[i] +
                       ", 50 Hz, published formula law, " + (corr ? "with" : "without") +
                       " velocity correction",
                   Tolerance::kUnexplainedVariance});
    }
  }
  m.push_back({"tracking.sawtooth_formula.nc.r2", "tracking",
               "R² of logged X vs ideal, the ±0.5 mm/s sawtooth as position formulas "
               "(sawtooth.txt), 50 Hz, published formula law, without velocity correction",
               Tolerance::kUnexplainedVariance});
  for (double f : kForces) {
    m.push_back({"wedge." + force_text(f) + ".reach_s", "wedge",
                 "time from the pattern start (tip 7 mm above the 5° wedge) to the first "
                 "period within 2 % of F_ref = " +
                     num(f) + " mN, published gains [s]",
                 Tolerance::kRelative});
  }
  for (double f : kForces) {
    m.push_back({"wedge." + force_text(f) + ".v5.offset_pct", "wedge",
                 "the larger |mean offset| of the two 5 mm/s sliding directions, F_ref = " +
                     num(f) + " mN, published gains [% of F_ref]",
                 Tolerance::kRelative});
  }
  m.push_back({"wedge.1mN.v5.g0.5.offset_pct", "wedge",
               "as wedge.1mN.v5.offset_pct with G = 0.5 (other gains published) [% of F_ref]",
               Tolerance::kRelative});
  for (const char* f : {"mean10", "lowpass10"}) {
    const std::string what =
        f[0] == 'm' ? "10-sample mean" : "10 Hz low-pass (on the 10-sample mean)";
    m.push_back({std::string("filter.") + f + ".band_crossings", "filter",
                 "passages between 1 mN ± 2 % of the step after the noise-free 0.2 → 1 mN "
                 "step on the wedge, " +
                     what + " smoothing, published gains",
                 Tolerance::kExact});
    m.push_back({std::string("filter.") + f + ".oscillates", "filter",
                 "1 if that response, after its first crossing of the final value, has ≥ 3 "
                 "further local extrema deviating from it by > 5 % of the step, else 0; " +
                     what,
                 Tolerance::kBinary});
  }
  m.push_back({"camera.lag_s", "camera",
               "time from the camera trigger start to the first motion of X: an absolute move "
               "of 0.2 mm over 2 s from rest, its cruise's logged X extrapolated back to the "
               "start position (less the acceleration ramp's v/(2a)) [s]",
               Tolerance::kRelative});
  for (const char* axis : {"x", "z"}) {
    for (const char* s : {"raw", "mean10"}) {
      m.push_back({std::string("noise.") + axis + "." + s + ".sigma_mn", "noise",
                   std::string("standard deviation of the logged ") +
                       (axis[0] == 'x' ? "lateral" : "normal") +
                       " force at no load (free, at "
                       "rest, 5 s, 50 Hz), " +
                       (s[0] == 'r' ? "one sample per period" : "mean of the last 10 samples") +
                       " [mN]",
                   Tolerance::kRelative});
    }
  }
  for (double f : kTgFrequencies) {
    m.push_back({"tg." + num(f) + "hz.r2_free_run", "tg",
                 "R² of the free-run simulation of ARX(1,1,1) from commanded velocity to the "
                 "TG's commanded position, velocity sine 1 mm/s at " +
                     num(f) + " Hz, 50 Hz commands",
                 Tolerance::kUnexplainedVariance});
  }
  for (double mass : kMassesMg) {
    m.push_back({"calibration." + num(mass) + "mg.error_pct", "calibration",
                 "the weight protocol (docs/protocols.md#calibration-runs: five weights, four "
                 "lever arms, and the spring run on the probe) calibrated by `ipamacs calibrate` "
                 "(probe compliance corrected); the " +
                     num(mass) +
                     " mg weight read back with the fitted U/F, mean over the lever arms, "
                     "relative to m·g [%]",
                 Tolerance::kRelative});
  }
  return m;
}

struct Rows final : controller::LogSink {
  std::vector<controller::LogRow> rows;
  void write(const controller::LogRow& r) noexcept override { rows.push_back(r); }
};

// Runs `pattern` through the control program on a fresh simulated rig of `rig_file`.
std::vector<controller::LogRow> run_pattern(const std::string& rig_file,
                                            const std::string& calibration_file,
                                            const std::string& pattern,
                                            const controller::ControlOptions& options) {
  hw::SimRig rig(model::load_rig_params(rig_file));
  controller::ControlProgram program(controller::parse_pattern_file(pattern, "reproduce"),
                                     controller::load_calibration_file(calibration_file), options,
                                     rig.handles());
  Rows log;
  const controller::RunSummary s = program.run(log);
  if (s.aborted) throw std::runtime_error(rig_file + ": the run stopped: " + s.stop_reason);
  return std::move(log.rows);
}

double stddev(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

using Values = std::vector<std::pair<std::string, double>>;

struct Job {
  std::string label;
  int seed = 0;  // 0: noise-free, once
  std::function<Values()> run;
};

}  // namespace

const std::vector<MetricDef>& metric_registry() {
  static const std::vector<MetricDef> r = build_registry();
  return r;
}

std::map<std::string, PublishedValue> parse_published(const std::string& text,
                                                      const std::string& source) {
  const core::TomlReader r(source, raise_published_error);
  const toml::table root = r.parse(core::strip_utf8_bom(text));
  std::map<std::string, PublishedValue> out;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    const auto& reg = metric_registry();
    if (std::none_of(reg.begin(), reg.end(), [&](const MetricDef& d) { return d.id == k; })) {
      std::string known;
      for (const MetricDef& d : reg) known += (known.empty() ? "" : ", ") + d.id;
      const std::string hint =
          node.is_table() ? "; quote a dotted id, \"" + k + ".…\" = …, a bare one makes a table"
                          : "";
      r.fail(r.at(key.source()) + "unknown metric id '" + k + "'" + hint + " (known ids: " + known +
             ")");
    }
    PublishedValue v;
    const auto number = [&](const toml::node& n) {
      const std::optional<double> d = n.value<double>();
      if (!d || !std::isfinite(*d)) r.fail(r.at(n) + k + ": expected a finite number");
      return *d;
    };
    if (const toml::array* a = node.as_array()) {
      if (a->size() != 2) r.fail(r.at(node) + k + ": expected a number or [low, high]");
      v.low = number(*a->get(0));
      v.high = number(*a->get(1));
      if (v.low > v.high) r.fail(r.at(node) + k + ": low > high in [low, high]");
    } else {
      v.low = v.high = number(node);
    }
    out[k] = v;
  }
  return out;
}

std::map<std::string, PublishedValue> load_published(const std::string& path) {
  return parse_published(core::read_input_file(path, {1 << 20, "published-values"}), path);
}

std::string verdict(Tolerance tolerance, const PublishedValue& p, double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return "not";
  const auto overlaps = [&](double a, double b) { return hi >= a && lo <= b; };
  if (tolerance == Tolerance::kBinary) return lo == p.low && hi == p.high ? "equal" : "not";
  if (overlaps(p.low, p.high)) return "within";
  bool tol = false;
  if (tolerance == Tolerance::kUnexplainedVariance) {
    // 1 − R² of the simulated range [1 − hi, 1 − lo] against [(1 − high)/2, 2(1 − low)].
    const double ua = 0.5 * (1.0 - p.high), ub = 2.0 * (1.0 - p.low);
    tol = 1.0 - lo >= ua && 1.0 - hi <= ub;
  } else if (tolerance == Tolerance::kRelative) {
    const double a = std::min(0.75 * p.low, 1.25 * p.low),
                 b = std::max(0.75 * p.high, 1.25 * p.high);
    tol = overlaps(a, b);
  }
  return tol ? "within tolerance" : "not";
}

int ringing_extrema(const std::vector<double>& y, double y_initial, double y_final,
                    double fraction) {
  const double side = y_initial <= y_final ? 1.0 : -1.0;  // +1: rises to y_final
  const double band = fraction * std::fabs(y_final - y_initial);
  std::size_t k = 0;
  while (k < y.size() && side * (y[k] - y_final) < 0) ++k;
  if (k == y.size()) return 0;
  int count = 0, dir = 0;
  for (std::size_t i = std::max<std::size_t>(k, 1); i < y.size(); ++i) {
    const double d = y[i] - y[i - 1];
    if (d == 0) continue;
    const int nd = d > 0 ? 1 : -1;
    // y[i − 1] ends a run in direction `dir`: an extremum there (plateaus count once).
    if (dir != 0 && nd != dir && std::fabs(y[i - 1] - y_final) > band) ++count;
    dir = nd;
  }
  return count;
}

void ReproduceOptions::validate() const {
  if (seeds < 1 || seeds > 100) throw std::invalid_argument("--seeds must be in 1…100");
  if (threads < 1) throw std::invalid_argument("--threads must be ≥ 1");
  if (!(command_latency_s >= 0.0) || command_latency_s > 1.0) {
    throw std::invalid_argument("--command-latency must be in [0, 1] s");
  }
  for (const std::string& p : only) {
    const auto& reg = metric_registry();
    if (std::none_of(reg.begin(), reg.end(),
                     [&](const MetricDef& d) { return d.id.rfind(p, 0) == 0; })) {
      throw std::invalid_argument("--only: '" + p +
                                  "' selects no metric (ids start with "
                                  "tracking, wedge, filter, camera, noise, tg, calibration)");
    }
  }
}

bool ReproduceOptions::selected(const std::string& id) const {
  if (only.empty()) return true;
  return std::any_of(only.begin(), only.end(),
                     [&](const std::string& p) { return id.rfind(p, 0) == 0; });
}

const MetricResult* ReproduceReport::find(const std::string& id) const {
  for (const MetricResult& r : results) {
    if (r.def.id == id) return &r;
  }
  return nullptr;
}

std::string ReproduceReport::markdown() const {
  std::string s =
      "Rig: " + rig_file +
      "; published: " + (published_file.empty() ? std::string("none") : published_file) + "; " +
      std::to_string(seeds) + " noise seed(s); verdict rule: docs/protocols.md#reproduce\n\n";
  for (const std::string& w : warnings) s += "**Warning:** " + w + "\n\n";
  s += "| metric | published | simulated mean [min, max] | verdict |\n|---|---:|---:|---|\n";
  for (const MetricResult& r : results) {
    std::string pub = "—";
    if (r.published) {
      pub = r.published->low == r.published->high
                ? num(r.published->low)
                : "[" + num(r.published->low) + ", " + num(r.published->high) + "]";
    }
    std::string sim = num(r.mean);
    if (r.min != r.max) sim += " [" + num(r.min) + ", " + num(r.max) + "]";
    s += "| " + r.def.id + " | " + pub + " | " + sim + " | " +
         (r.verdict.empty() ? "simulated only" : r.verdict) + " |\n";
  }
  return s;
}

std::string ReproduceReport::csv() const {
  std::string s = "metric,published_low,published_high,simulated,verdict,mean,min,max,seeds\n";
  for (const MetricResult& r : results) {
    s += r.def.id + "," + (r.published ? num(r.published->low) : "") + "," +
         (r.published ? num(r.published->high) : "") + "," + num(r.mean) + "," + r.verdict + "," +
         num(r.mean) + "," + num(r.min) + "," + num(r.max) + "," + std::to_string(r.values.size()) +
         "\n";
  }
  return s;
}

void ReproduceReport::write_files(const std::string& dir, const std::string& metadata) const {
  std::filesystem::create_directories(dir);
  const std::filesystem::path d(dir);
  core::write_text_file(d / "report.md", core::markdown_metadata(metadata) + markdown());
  core::write_text_file(d / "report.csv", metadata + csv());
  std::string t = metadata +
                  "# force_mN\treach_published_s\treach_mean_s\treach_min_s\treach_max_s\t"
                  "offset_published_pct\toffset_mean_pct\toffset_min_pct\toffset_max_pct\n";
  for (double f : kForces) {
    const MetricResult* reach = find("wedge." + force_text(f) + ".reach_s");
    const MetricResult* off = find("wedge." + force_text(f) + ".v5.offset_pct");
    const auto col = [](const MetricResult* r, int which) {
      if (r == nullptr) return std::string("nan");
      if (which == 0) return r->published ? num(r->published->low) : std::string("nan");
      return num(which == 1 ? r->mean : which == 2 ? r->min : r->max);
    };
    t += num(f);
    for (const MetricResult* r : {reach, off}) {
      for (int w = 0; w < 4; ++w) t += "\t" + col(r, w);
    }
    t += "\n";
  }
  core::write_text_file(d / "wedge.tsv", t);
}

ReproduceReport run_reproduce(const ReproduceOptions& o) {
  o.validate();
  const auto start = std::chrono::steady_clock::now();
  ReproduceReport report;
  report.rig_file = o.rig_file;
  report.published_file = o.published_file;
  report.seeds = o.seeds;
  std::map<std::string, PublishedValue> published;
  if (!o.published_file.empty()) published = load_published(o.published_file);
  model::load_rig_params(o.rig_file);  // a bad base fails here, before anything runs

  // Overlay rig files: DIR/rigs/<environment>_seed<k>.toml.
  const std::filesystem::path rigs = std::filesystem::path(o.out_dir) / "rigs";
  std::filesystem::create_directories(rigs);
  const auto overlay = [&](const std::string& env, int seed) {
    const std::filesystem::path p = rigs / (env + "_seed" + std::to_string(seed) + ".toml");
    // The base rig's own setup for this environment, where it has one, goes over the
    // protocol's environment (model/rig_table.h): the twin knows its wedge's gap.
    const std::string kind = env.rfind("weight", 0) == 0 ? "weight" : env;
    std::string e;
    if (env == "wedge") {
      e = model::kWedgeEnvironmentToml;  // data/rig/wedge.toml's
    } else if (env == "probe") {
      e = "kind = \"probe\"\nprobe_z_mm = -0.5\n";  // data/rig/probe.toml's
    } else if (kind == "weight") {
      // data/rig/weight.toml's, with this weight's mass ("weight<mass>mg")
      e = "kind = \"weight\"\nweight_mass_mg = " + env.substr(6, env.size() - 8) +
          "\nweight_pickup_z_mm = 0.5\n";
    } else {
      e = "kind = \"free\"\n";
    }
    const std::string t = "# ipamacs experiment reproduce: the " + env +
                          " protocol environment on the base rig (docs/protocols.md#reproduce)\n" +
                          model::protocol_overlay_text(o.rig_file, env, kind, e, seed);
    core::write_text_file(p, t);
    return p.string();
  };
  const std::string calib = o.calibration_file;
  const std::string wedge_calib = o.wedge_calibration.empty() ? calib : o.wedge_calibration;
  const auto any_selected = [&](const std::string& prefix) {
    return o.selected(prefix) ||
           std::any_of(metric_registry().begin(), metric_registry().end(), [&](const MetricDef& d) {
             return d.id.rfind(prefix, 0) == 0 && o.selected(d.id);
           });
  };

  if (any_selected("wedge") || any_selected("filter")) {
    // The controller's k_F (the wedge calibration) against the wedge setup's sensor, at Y = 0.
    const model::RigParams w = model::load_rig_params(overlay("wedge", 1));
    const controller::CalibrationFile c = controller::load_calibration_file(wedge_calib);
    if (c.z) {
      const core::ChannelCalibration& s = w.sensor.z.calibration;
      const double k_rig = s.stiffness_mn_per_mm(s.lever_arm_mm(0.0));
      const double k_cal = c.z->stiffness_mn_per_mm(c.z->lever_arm_mm(0.0));
      if (std::fabs(k_cal / k_rig - 1.0) > 0.01) {
        report.warnings.push_back(
            "the wedge calibration " + wedge_calib +
            " gives the normal channel k_F = " + core::format("%.4g", k_cal) +
            " mN/mm, the wedge setup's sensor has " + core::format("%.4g", k_rig) +
            " mN/mm: the force loop runs with a wrong spring constant (a twin's wedge setup "
            "comes with its own calibration: --wedge-calib)");
      }
    }
  }

  std::vector<Job> jobs;
  for (int seed = 1; seed <= o.seeds; ++seed) {
    const std::string free_rig = overlay("free", seed);
    const std::string wedge_rig = overlay("wedge", seed);
    for (const char* c : kTrackingCases) {
      for (bool corr : {true, false}) {
        const std::string id = std::string("tracking.") + c + (corr ? ".c" : ".nc") + ".r2";
        if (!o.selected(id)) continue;
        jobs.push_back({id, seed, [=]() {
                          const TrackingCase r =
                              run_tracking_case(free_rig, calib, 0, c, 50, true, corr);
                          return Values{{id, r.r2}};
                        }});
      }
    }
    if (o.selected("tracking.sawtooth_formula.nc.r2")) {
      jobs.push_back({"tracking.sawtooth_formula.nc.r2", seed, [=]() {
                        const TrackingCase r =
                            run_tracking_case(free_rig, calib, 0, "sawtooth", 50, true, false);
                        return Values{{"tracking.sawtooth_formula.nc.r2", r.r2}};
                      }});
    }
    for (int g = 0; g < 2; ++g) {
      for (double f : kForces) {
        const std::string reach = "wedge." + force_text(f) + ".reach_s";
        const std::string off = g == 0 ? "wedge." + force_text(f) + ".v5.offset_pct"
                                       : "wedge." + force_text(f) + ".v5.g0.5.offset_pct";
        if (g == 1 && f != 1) continue;
        const bool want_reach = g == 0 && o.selected(reach);
        if (!want_reach && !o.selected(off)) continue;
        jobs.push_back({"wedge " + force_text(f) + (g ? " G=0.5" : ""), seed, [=]() {
                          WedgeGridOptions w;
                          w.rig_file = wedge_rig;
                          w.calibration_file = wedge_calib;
                          w.forces_mn = {f};
                          w.velocities_mm_s = {kWedgeVelocity};
                          w.threads = 1;
                          w.control.command_latency_s = o.command_latency_s;
                          if (g == 1) {
                            w.gains_sets[0].gains.gains[2].g = 0.5;
                            w.gains_sets[0].label = "g0.5";
                          }
                          const WedgeRun r = run_wedge_case(w, 0, f, kWedgeVelocity);
                          Values v{{off, std::max(std::fabs(r.metrics.offset_up_pct),
                                                  std::fabs(r.metrics.offset_down_pct))}};
                          if (want_reach) v.push_back({reach, r.metrics.time_to_reach_s});
                          return v;
                        }});
      }
    }
    if (any_selected("camera")) {
      jobs.push_back({"camera", seed, [=]() {
                        // At rest after an absolute move to 0 for 1 s, then, with the camera
                        // on, an absolute move of X to 0.2 mm over 2 s (a trapezoid cruising
                        // at 0.1 mm/s): its command waits for the rig's motion lag.
                        const std::string pattern =
                            "dt=1000: fx(t)=abs(0), fy(t)=0, fz(t)=0, videoRate=0;\n"
                            "dt=2000: fx(t)=abs(0.2), fy(t)=0, fz(t)=0, videoRate=50;\n";
                        controller::ControlOptions c;
                        c.velocity_correction = false;
                        c.command_latency_s = o.command_latency_s;
                        const auto rows = run_pattern(free_rig, calib, pattern, c);
                        const double accel =
                            model::load_rig_params(free_rig).stages[0].acceleration_mm_s2;
                        double trigger = NAN, x0 = NAN;
                        std::vector<std::pair<double, double>> pts;
                        for (const auto& r : rows) {
                          if (std::isnan(trigger) && r.camera != 0) {
                            trigger = r.time_s, x0 = r.position_mm[0];
                          }
                          if (!std::isnan(trigger) && r.read_time_s >= trigger + 0.3 &&
                              r.read_time_s < trigger + 1.5) {
                            pts.push_back({r.read_time_s, r.position_mm[0]});
                          }
                        }
                        // Least-squares line x = a + b·t over the cruise, back to x0; the
                        // acceleration ramp puts that line's start v/(2·accel) after the
                        // motion's start (0.25 ms at 200 mm/s²), which is removed.
                        double st = 0, sx = 0, stt = 0, stx = 0;
                        const double n = static_cast<double>(pts.size());
                        for (auto [t, x] : pts) st += t, sx += x, stt += t * t, stx += t * x;
                        const double b = (n * stx - st * sx) / (n * stt - st * st);
                        const double a = (sx - b * st) / n;
                        const double start = (x0 - a) / b - std::fabs(b) / (2 * accel);
                        return Values{{"camera.lag_s", start - trigger}};
                      }});
    }
    if (any_selected("noise")) {
      for (int raw = 0; raw < 2; ++raw) {
        jobs.push_back({raw ? "noise raw" : "noise mean10", seed, [=]() {
                          controller::ControlOptions c;
                          c.samples = raw ? 1 : 10;
                          c.command_latency_s = o.command_latency_s;
                          const auto rows =
                              run_pattern(free_rig, calib,
                                          "dt=5000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n", c);
                          std::vector<double> fx, fz;
                          for (const auto& r : rows) {
                            fx.push_back(r.force_mn[0]), fz.push_back(r.force_mn[1]);
                          }
                          const std::string s = raw ? "raw" : "mean10";
                          return Values{{"noise.x." + s + ".sigma_mn", stddev(fx)},
                                        {"noise.z." + s + ".sigma_mn", stddev(fz)}};
                        }});
      }
    }
    if (any_selected("calibration")) {
      if (o.data_dir.empty()) {
        throw std::invalid_argument("calibration metrics need ReproduceOptions::data_dir");
      }
      std::vector<std::string> weight_rigs;
      for (double mass : kMassesMg)
        weight_rigs.push_back(overlay("weight" + num(mass) + "mg", seed));
      const std::string probe_rig = overlay("probe", seed);
      const std::filesystem::path logs = std::filesystem::path(o.out_dir) / "calibration";
      jobs.push_back(
          {"calibration", seed, [=]() {
             std::filesystem::create_directories(logs);
             const std::filesystem::path patterns = std::filesystem::path(o.data_dir) / "patterns";
             const auto pattern = [&](const char* name) {
               return core::read_input_file((patterns / name).string(), {1 << 20, "pattern"});
             };
             const auto logged = [&](const std::string& rig, const std::string& text,
                                     const std::string& name) {
               const std::string path =
                   (logs / (name + "_seed" + std::to_string(seed) + ".tsv")).string();
               {
                 controller::LogWriter w(path, true, 256, o.log_metadata);
                 controller::ControlOptions c;
                 c.command_latency_s = o.command_latency_s;
                 for (const auto& r : run_pattern(rig, calib, text, c)) w.write(r);
               }
               return identification::load_log_table(path);
             };
             const std::string weight_text = pattern("calibration_weight.txt");
             std::vector<identification::WeightRun> runs;
             for (std::size_t i = 0; i < weight_rigs.size(); ++i) {
               runs.push_back({kMassesMg[i], logged(weight_rigs[i], weight_text,
                                                    "weight" + num(kMassesMg[i]) + "mg")});
             }
             const identification::LogTable spring =
                 logged(probe_rig, pattern("calibration_spring.txt"), "spring");
             identification::SensorCalibrationOptions c;
             c.probe_stiffness_mn_per_mm =
                 model::load_rig_params(probe_rig).environment.contact_stiffness_mn_per_mm;
             const identification::SensorCalibrationResult r =
                 identification::calibrate_sensor(runs, spring, c);
             Values v;
             for (const identification::WeightEvaluation& e : r.evaluation) {
               v.push_back(
                   {"calibration." + num(e.mass_mg) + "mg.error_pct", 100.0 * e.relative_error});
             }
             return v;
           }});
    }
    if (any_selected("tg")) {
      jobs.push_back(
          {"tg", seed, [=]() {
             TgStudyOptions t;
             t.rig_file = free_rig;
             t.calibration_file = calib;
             t.frequencies_hz.clear();
             for (double f : kTgFrequencies) {
               if (o.selected("tg." + num(f) + "hz.r2_free_run")) {
                 t.frequencies_hz.push_back(f);
               }
             }
             const TgStudySummary s = run_tg_study(t);
             Values v;
             for (const TgFrequencyResult& r : s.results) {
               v.push_back({"tg." + num(r.frequency_hz) + "hz.r2_free_run", r.r2_simulation});
             }
             return v;
           }});
    }
  }
  if (any_selected("filter")) {
    const std::string wedge_rig = overlay("wedge", 1);
    jobs.push_back({"filter", 0, [=]() {
                      FilterStudyOptions f;
                      f.rig_file = wedge_rig;
                      f.calibration_file = wedge_calib;
                      f.seeds = 0;  // the noise-free step only
                      f.threads = 1;
                      const FilterStudySummary s = run_filter_study(f);
                      Values v;
                      for (const FilterCaseResult& r : s.results) {
                        const std::string name =
                            r.smoothing.kind == controller::SmoothingKind::kMean ? "mean10"
                                                                                 : "lowpass10";
                        std::vector<double> y;
                        for (std::size_t k = 0; k < r.t_s.size(); ++k) {
                          if (r.t_s[k] >= s.step_time_s) y.push_back(r.clean_mn[k]);
                        }
                        // Final value: the mean of the last second of the response.
                        const std::size_t last = std::min<std::size_t>(y.size(), 50);
                        double yf = 0;
                        for (std::size_t k = y.size() - last; k < y.size(); ++k) yf += y[k];
                        yf /= static_cast<double>(last);
                        v.push_back({"filter." + name + ".band_crossings", r.clean_crossings});
                        v.push_back({"filter." + name + ".oscillates",
                                     ringing_extrema(y, f.preload_mn, yf) >= 3 ? 1.0 : 0.0});
                      }
                      return v;
                    }});
  }

  // Run the jobs, o.threads at a time.
  std::vector<Values> out(jobs.size());
  std::vector<std::string> errors(jobs.size());
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::size_t done = 0;
  const auto worker = [&]() {
    for (std::size_t k; (k = next++) < jobs.size();) {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        out[k] = jobs[k].run();
      } catch (const std::exception& e) {
        errors[k] = jobs[k].label + " (seed " + std::to_string(jobs[k].seed) + "): " + e.what();
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (o.progress) {
        char b[200];
        std::snprintf(b, sizeof b, "[%zu/%zu] %s, seed %d: %.2f s%s", done, jobs.size(),
                      jobs[k].label.c_str(), jobs[k].seed, s, errors[k].empty() ? "" : " FAILED");
        o.progress(b);
      }
    }
  };
  std::vector<std::thread> pool;
  const int n = std::max(1, std::min<int>(o.threads, static_cast<int>(jobs.size())));
  for (int i = 0; i < n; ++i) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  // A protocol that fails on this rig (a run the calibration cannot segment, say) leaves its
  // metrics unreached and says why; only when nothing at all could run is it an error.
  std::set<std::string> failed;
  std::size_t n_failed = 0;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    if (errors[k].empty()) continue;
    ++n_failed;
    const std::string& l = jobs[k].label;
    const std::string protocol = l.substr(0, l.find_first_of(". "));
    if (failed.insert(protocol).second) {
      report.warnings.push_back("the " + protocol + " protocol failed on this rig, its metrics " +
                                "are unreached: " + errors[k]);
    }
  }
  if (n_failed == jobs.size() && !jobs.empty()) {
    throw std::runtime_error("experiment reproduce: " + errors.front());
  }

  std::map<std::string, std::vector<double>> values;
  for (const Values& v : out) {
    for (const auto& [id, x] : v) values[id].push_back(x);
  }
  for (const MetricDef& d : metric_registry()) {
    if (!o.selected(d.id)) continue;
    MetricResult r;
    r.def = d;
    r.values = values[d.id];
    if (failed.count(d.protocol)) r.values.push_back(NAN);  // a failed seed: unreached
    if (r.values.empty()) continue;
    double sum = 0;
    r.min = HUGE_VAL, r.max = -HUGE_VAL;
    bool finite = true;
    for (double x : r.values) {
      sum += x, r.min = std::min(r.min, x), r.max = std::max(r.max, x);
      finite = finite && std::isfinite(x);
    }
    r.mean = sum / static_cast<double>(r.values.size());
    if (!finite) r.mean = r.min = r.max = NAN;
    const auto p = published.find(d.id);
    if (p != published.end()) {
      r.published = p->second;
      r.verdict = verdict(d.tolerance, p->second, r.min, r.max);
    }
    report.results.push_back(r);
  }
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ipamacs::experiments
