#include "experiments/twin_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <nlopt.hpp>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "core/number_format.h"
#include "core/text_file.h"
#include "identification/rig_overlay.h"
#include "model/rig_file.h"
#include "model/rig_table.h"

namespace ipamacs::experiments {
namespace {

constexpr double kUnreached = 10.0;  // d of a metric the candidate cannot compute
constexpr double kRefused = 1e6;     // J of a candidate the rig reader refuses

bool is_wedge_sensor_key(const std::string& key) {
  return key.rfind("setups.wedge.sensor.", 0) == 0;
}

std::string number(double v) { return core::format("%.6g", v); }

}  // namespace

double target_distance(Tolerance tolerance, const PublishedValue& p, double s) {
  if (!std::isfinite(s)) return kUnreached;
  switch (tolerance) {
    case Tolerance::kUnexplainedVariance: {
      const double u = std::max(1.0 - s, 1e-9);
      const double u_hi = std::max(1.0 - p.low, 1e-9), u_lo = std::max(1.0 - p.high, 1e-9);
      return std::max({0.0, std::log2(u / u_hi), std::log2(u_lo / u)});
    }
    case Tolerance::kRelative: {
      if (s < p.low) return (p.low - s) / (0.25 * std::max(std::fabs(p.low), 1e-12));
      if (s > p.high) return (s - p.high) / (0.25 * std::max(std::fabs(p.high), 1e-12));
      return 0.0;
    }
    case Tolerance::kExact:
    case Tolerance::kBinary:
      break;
  }
  const double d = std::max({0.0, p.low - s, s - p.high});
  return d / std::max(std::fabs(p.low), 1.0);
}

void TwinFitOptions::validate() const {
  if (free.empty()) throw std::invalid_argument("--free: give at least one key to fit");
  for (const auto& [key, value] : fixed) {
    for (const identification::FreeRigKey& f : free) {
      if (f.key == key) {
        throw std::invalid_argument("--set " + key + ": also in --free (hold it or fit it)");
      }
    }
  }
  if (global_evaluations < 0 || local_evaluations < 0 ||
      global_evaluations + local_evaluations < 1) {
    throw std::invalid_argument(
        "--global-evaluations, --local-evaluations: ≥ 0 each, at least one evaluation");
  }
  if (seeds < 1 || seeds > 100) throw std::invalid_argument("--seeds must be in 1…100");
  if (threads < 1) throw std::invalid_argument("--threads must be ≥ 1");
  if (targets_file.empty()) throw std::invalid_argument("--targets: a published-values file");
}

controller::CalibrationFile setup_calibration(const controller::CalibrationFile& base,
                                              const std::string& rig_file,
                                              const std::string& setup) {
  const std::vector<std::string> names = model::rig_setup_names(rig_file);
  std::string path = rig_file;
  if (std::find(names.begin(), names.end(), setup) != names.end()) {
    // The rig as the setup sees it: an overlay selecting it, beside the candidate.
    path = rig_file + "." + setup + ".toml";
    core::write_text_file(
        path, "[rig]\nbase = \"" + std::filesystem::absolute(rig_file).lexically_normal().string() +
                  "\"\nsetup = \"" + setup + "\"\n");
  }
  const model::RigParams rig = model::load_rig_params(path);
  controller::CalibrationFile out = base;
  const auto take = [](std::optional<controller::ChannelCoefficients>& c,
                       const model::SensorChannelParams& s) {
    if (!c) return;
    static_cast<core::ChannelCalibration&>(*c) = s.calibration;
  };
  take(out.x, rig.sensor.x);
  take(out.z, rig.sensor.z);
  return out;
}

TwinFitResult fit_twin(const TwinFitOptions& o) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const std::map<std::string, PublishedValue> targets = load_published(o.targets_file);
  TwinFitResult result;
  for (const auto& target : targets) {
    const std::string& id = target.first;
    const bool out = std::any_of(o.exclude.begin(), o.exclude.end(),
                                 [&](const std::string& p) { return id.rfind(p, 0) == 0; });
    (out ? result.excluded : result.fitted).push_back(id);
  }
  if (result.fitted.empty()) {
    throw std::invalid_argument(o.targets_file + ": no metric left to fit (--exclude)");
  }
  const std::vector<identification::FreeKeyInterval> dims =
      identification::resolve_free_rig_keys(o.base_rig, o.free, false);
  const bool derive_calibration = std::any_of(
      dims.begin(), dims.end(),
      [](const identification::FreeKeyInterval& d) { return is_wedge_sensor_key(d.key); });
  const std::string base_abs = std::filesystem::absolute(o.base_rig).lexically_normal().string();
  const std::string wedge_base =
      o.wedge_calibration.empty() ? o.calibration_file : o.wedge_calibration;
  const controller::CalibrationFile wedge_base_file = controller::load_calibration_file(wedge_base);
  std::filesystem::create_directories(o.work_dir);
  const std::filesystem::path work(o.work_dir);

  // Reproduce on a rig file, all target ids (the excluded ones too, for the report).
  std::vector<std::string> ids = result.fitted;
  ids.insert(ids.end(), result.excluded.begin(), result.excluded.end());
  const auto reproduce = [&](const std::string& rig, const std::string& wedge_calib,
                             const std::vector<std::string>& only, const std::string& dir) {
    ReproduceOptions r;
    r.rig_file = rig;
    r.calibration_file = o.calibration_file;
    r.wedge_calibration = wedge_calib;
    r.published_file = o.targets_file;
    r.data_dir = o.data_dir;
    r.out_dir = dir;
    r.seeds = o.seeds;
    r.only = only;
    r.threads = o.threads;
    return run_reproduce(r);
  };
  const auto cost_of = [&](const ReproduceReport& rep) {
    double j = 0.0;
    for (const std::string& id : result.fitted) {
      const MetricResult* m = rep.find(id);
      const double d = m && m->published ? target_distance(m->def.tolerance, *m->published, m->mean)
                                         : kUnreached;
      j += d * d;
    }
    return j;
  };
  // A candidate's rig (and wedge calibration) files: the held keys, then the free ones
  // (none: the start).
  const auto write_candidate = [&](const std::vector<double>& v, const std::string& stem) {
    std::vector<std::pair<std::string, double>> dotted = o.fixed;
    for (std::size_t i = 0; i < v.size(); ++i) dotted.push_back({dims[i].key, v[i]});
    const std::string rig = (work / (stem + ".toml")).string();
    core::write_text_file(
        rig, identification::rig_overlay_text({"ipamacs fit rig --targets: candidate"}, base_abs,
                                              identification::group_rig_values(dotted)));
    std::string calib = wedge_base;
    if (derive_calibration) {
      calib = (work / (stem + "_wedge.calib")).string();
      core::write_text_file(calib, controller::format_calibration_file(
                                       setup_calibration(wedge_base_file, rig, "wedge"),
                                       "ipamacs fit rig --targets: candidate's wedge setup"));
    }
    return std::make_pair(rig, calib);
  };

  result.fixed = o.fixed;
  std::string start_rig = o.base_rig, start_calib = wedge_base;
  if (!o.fixed.empty()) {
    std::tie(start_rig, start_calib) = write_candidate({}, "start");
    try {
      static_cast<void>(model::load_rig_params(start_rig));
      for (const std::string& setup : model::rig_setup_names(start_rig)) {
        static_cast<void>(setup_calibration(wedge_base_file, start_rig, setup));
      }
    } catch (const model::RigFileError& e) {
      throw std::invalid_argument(std::string("--set: the rig refuses a held value: ") + e.what());
    }
  }
  result.start_report = reproduce(start_rig, start_calib, ids, (work / "start").string());
  result.start_cost = cost_of(result.start_report);

  TwinFitProgress progress;
  std::vector<double> best_u(dims.size(), 0.5);
  double best = HUGE_VAL;
  const auto values_of = [&](const std::vector<double>& u) {
    std::vector<double> v(dims.size());
    for (std::size_t i = 0; i < dims.size(); ++i) v[i] = dims[i].value(u[i]);
    return v;
  };
  const auto evaluate = [&](const std::vector<double>& u, const char* stage) {
    const std::vector<double> v = values_of(u);
    double j = kRefused;
    try {
      const auto [rig, calib] = write_candidate(v, "candidate");
      j = cost_of(reproduce(rig, calib, result.fitted, (work / "candidate").string()));
    } catch (const model::RigFileError&) {
      // A combination the rig reader refuses: the worst cost, the search moves on.
    }
    ++progress.evaluations;
    if (j < best) best = j, best_u = u;
    progress.stage = stage;
    progress.cost = j;
    progress.best_cost = best;
    progress.values = v;
    progress.best = values_of(best_u);
    if (o.progress) o.progress(progress);
    return j;
  };
  struct Context {
    const decltype(evaluate)* f;
    const char* stage;
  };
  const auto objective = [](unsigned n, const double* x, double*, void* data) {
    const auto* c = static_cast<const Context*>(data);
    return (*c->f)(std::vector<double>(x, x + n), c->stage);
  };
  const unsigned p = static_cast<unsigned>(dims.size());
  // One NLopt stage on the unit box from x; the objective's own errors propagate.
  const auto stage = [&](nlopt::algorithm algorithm, int budget, const char* name,
                         std::vector<double> x) {
    nlopt::opt opt(algorithm, p);
    opt.set_lower_bounds(std::vector<double>(p, 0.0));
    opt.set_upper_bounds(std::vector<double>(p, 1.0));
    Context c{&evaluate, name};
    opt.set_min_objective(objective, &c);
    opt.set_maxeval(budget);
    if (algorithm == nlopt::LN_BOBYQA) {
      opt.set_xtol_rel(1e-3);
      opt.set_initial_step(0.05);
    }
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
      // as far as the cost's resolution allows: the best point is kept
    }
  };
  if (o.global_evaluations > 0) {
    stage(nlopt::GN_DIRECT_L, o.global_evaluations, "global", std::vector<double>(p, 0.5));
  }
  if (o.local_evaluations > 0) stage(nlopt::LN_BOBYQA, o.local_evaluations, "local", best_u);
  const std::vector<double> v = values_of(best_u);
  for (std::size_t i = 0; i < dims.size(); ++i) {
    identification::FittedRigKey k;
    k.key = dims[i].key;
    k.start = dims[i].start;
    k.value = v[i];
    k.low = dims[i].low;
    k.high = dims[i].high;
    k.std_error = std::numeric_limits<double>::quiet_NaN();
    k.at_bound = best_u[i] < 0.01 || best_u[i] > 0.99;
    result.keys.push_back(k);
  }
  const auto [rig, calib] = write_candidate(v, "fitted");
  if (derive_calibration) result.wedge_calibration = controller::load_calibration_file(calib);
  result.report = reproduce(rig, calib, ids, (work / "fitted").string());
  result.cost = cost_of(result.report);
  result.evaluations = progress.evaluations;
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::string TwinFitResult::report_text() const {
  std::string s = "Fitted to published results: " + std::to_string(fitted.size()) + " metrics";
  if (!excluded.empty()) s += " (" + std::to_string(excluded.size()) + " reported, not fitted)";
  s += "\n\n  key                                      start        fitted       interval\n";
  for (const identification::FittedRigKey& k : keys) {
    s += core::format("  %-40s %-12s %-12s [%s, %s]%s\n", k.key.c_str(), number(k.start).c_str(),
                      number(k.value).c_str(), number(k.low).c_str(), number(k.high).c_str(),
                      k.at_bound ? "  at its bound" : "");
  }
  for (const auto& [key, value] : fixed) {
    s += core::format("  %-40s %-12s held (--set)\n", key.c_str(), number(value).c_str());
  }
  s += core::format(
      "\n  cost: %.4g at the start, %.4g fitted (Σ d², d = 1 is the edge of the "
      "tolerance band); %ld evaluations, %.1f s\n\n",
      start_cost, cost, evaluations, wall_s);
  s += "  metric                              published          start        fitted       d   "
       "verdict\n";
  for (const MetricResult& m : report.results) {
    const MetricResult* st = start_report.find(m.def.id);
    const bool in = std::find(fitted.begin(), fitted.end(), m.def.id) != fitted.end();
    std::string pub = "—";
    double d = NAN;
    if (m.published) {
      pub = m.published->low == m.published->high
                ? number(m.published->low)
                : "[" + number(m.published->low) + ", " + number(m.published->high) + "]";
      d = target_distance(m.def.tolerance, *m.published, m.mean);
    }
    s += core::format("  %-35s %-18s %-12s %-12s %-4.2f %s%s\n", m.def.id.c_str(), pub.c_str(),
                      st ? number(st->mean).c_str() : "—", number(m.mean).c_str(), d,
                      m.verdict.c_str(), in ? "" : " (not fitted)");
  }
  return s;
}

std::string TwinFitResult::rig_file(const std::string& base_rig, const std::string& command) const {
  std::vector<std::string> comment{
      "Written by: " + command,
      "A rig fitted to published results (docs/protocols.md#twin): the free keys below, by",
      "NLopt DIRECT-L then BOBYQA, cost Σ d² over " + std::to_string(fitted.size()) + " metrics (" +
          core::format("%.4g", start_cost) + " at the start, " + core::format("%.4g", cost) +
          " fitted, " + std::to_string(evaluations) + " evaluations).",
      ""};
  for (const identification::FittedRigKey& k : keys) {
    comment.push_back("  " + k.key + " = " + number(k.value) + "   (start " + number(k.start) +
                      ", interval [" + number(k.low) + ", " + number(k.high) + "])");
  }
  for (const auto& [key, value] : fixed) {
    comment.push_back("  " + key + " = " + number(value) + "   (held: --set)");
  }
  comment.push_back("");
  comment.push_back("Achieved (mean [min, max] over " + std::to_string(report.seeds) +
                    " noise seeds; published; verdict):");
  for (const MetricResult& m : report.results) {
    std::string pub = "—";
    if (m.published) {
      pub = m.published->low == m.published->high
                ? number(m.published->low)
                : "[" + number(m.published->low) + ", " + number(m.published->high) + "]";
    }
    const bool in = std::find(fitted.begin(), fitted.end(), m.def.id) != fitted.end();
    comment.push_back("  " + m.def.id + ": " + number(m.mean) + " [" + number(m.min) + ", " +
                      number(m.max) + "]; " + pub + "; " + m.verdict + (in ? "" : " (not fitted)"));
  }
  std::vector<std::pair<std::string, double>> dotted = fixed;
  for (const identification::FittedRigKey& k : keys) dotted.push_back({k.key, k.value});
  return identification::rig_overlay_text(comment, base_rig,
                                          identification::group_rig_values(dotted));
}

}  // namespace ipamacs::experiments
