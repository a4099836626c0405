// ipamacs fit motor: motor parameters from open-loop sine responses (docs/protocols.md#motor-fit).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/json_out.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "core/number_format.h"
#include "core/r_squared.h"
#include "core/text_out.h"
#include "identification/fit_gates.h"
#include "identification/motor_fit.h"
#include "identification/rig_overlay.h"
#include "model/rig_file.h"

namespace ipamacs::app {
namespace {

using identification::MotorFitOptions;
using identification::MotorFitResult;
using identification::SineLog;

struct FitMotorOptions {
  std::vector<std::string> logs;
  std::string rig = default_rig_file();
  std::string axis = "x";
  std::string free = "viscous,coulomb,deadzone,backlash";
  std::string match = "velocity";
  double window_ms = 10.0;
  double loss_scale = 10.0;
  int max_iterations = 100;
  int threads = 0;
  bool progress = false;
  std::string time_column = "time_s", voltage_column = "voltage_v", position_column = "position_mm";
  std::string out;
  std::string plot;
  // The gates (identification/fit_gates.h).
  bool force = false;
  double min_r2 = 0.9;
  double max_correlation = 0.95;
  std::vector<std::string> validate;
  std::string json;
};

// Per log, system-identification style: measured against the model (fitted and start values)
// with the fit % in the title, and the residual in encoder counts beside it.
void plot_fit(const FitMotorOptions& o, const std::vector<SineLog>& logs, const MotorFitResult& r,
              double counts_per_mm) {
  std::vector<PlotSpec> panels;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const std::vector<double> sim = identification::simulate_log(r.fitted, logs[i]);
    const std::vector<double> start = identification::simulate_log(r.start, logs[i]);
    const std::string data = o.plot + "." + std::to_string(i + 1) + ".tsv";
    // Three periods from the middle of the log (the whole log if it is shorter).
    const SineLog& l = logs[i];
    const double span = l.time_s.back() - l.time_s.front();
    const double f_hz = r.logs[i].frequency_hz;
    const double shown = f_hz > 0.0 ? std::min(span, 3.0 / f_hz) : span;
    const double t_from = l.time_s.front() + 0.5 * (span - shown);
    const double fit = core::fit_percent(core::r_squared(l.position_mm, sim));
    {
      core::TextFile f(data);
      f.text("# time_s\tmeasured_mm\tfitted_mm\tstart_mm\tvoltage_v\tresidual_counts\n");
      for (std::size_t n = 0; n < sim.size(); ++n) {
        if (l.time_s[n] < t_from || l.time_s[n] > t_from + shown) continue;
        f.value(l.time_s[n]).tab().value(l.position_mm[n]).tab().value(sim[n]).tab();
        f.value(start[n]).tab().value(l.voltage_v[n]).tab();
        f.value((l.position_mm[n] - sim[n]) * counts_per_mm).newline();
      }
      f.close();
    }
    PlotSpec p;
    p.title = core::format("%s (%.3g Hz): fit %.2f %%, R² %.5f", short_name(l.name).c_str(), f_hz,
                           fit, r.logs[i].r2_position);
    p.data_path = data;
    p.x_label = "time [s]";
    p.y_label = "encoder position [mm]";
    p.y2_label = "voltage [V]";
    p.series = {{2, "measured", false},
                {3, "model, fitted", false},
                {4, "model, start values", false},
                {5, "voltage", true}};
    panels.push_back(p);
    PlotSpec res;
    res.title = core::format("%s: residual, RMS %.2f counts", short_name(l.name).c_str(),
                             r.logs[i].rms_counts);
    res.data_path = data;
    res.x_label = "time [s]";
    res.y_label = "measured - fitted [counts]";
    res.series = {{6, "residual", false}};
    panels.push_back(res);
  }
  plot_panels(o.plot, "ipamacs fit motor: measured vs model", panels, 2);
  std::printf("  plot:      %s (data %s.N.tsv)\n", o.plot.c_str(), o.plot.c_str());
}

void run_fit_motor(const FitMotorOptions& o) {
  {
    std::vector<NamedPath> in = {{"--rig", "rig file", o.rig}};
    for (const std::string& p : o.logs) in.push_back({"LOGS", "log", p});
    check_outputs(
        {{"--out", "rig file", o.out}, {"--plot", "plot", o.plot}, {"--json", "JSON", o.json}}, in);
  }
  const model::Axis axis = model::parse_axis(o.axis);
  const model::StageParams start = model::load_stage_params(o.rig, axis);
  MotorFitOptions fo;
  fo.free = identification::parse_free_parameters(o.free);
  fo.match = o.match == "position" ? identification::ResidualKind::kPosition
                                   : identification::ResidualKind::kVelocity;
  fo.window_s = 1e-3 * o.window_ms;
  fo.loss_scale_counts = o.loss_scale;
  fo.max_iterations = o.max_iterations;
  fo.threads = o.threads;
  fo.progress = o.progress;
  fo.validate();
  std::vector<SineLog> logs;
  for (const std::string& p : o.logs) {
    logs.push_back(
        identification::load_sine_log(p, o.time_column, o.voltage_column, o.position_column));
  }
  std::printf("fitting %zu log%s, axis %c, start values from %s\n", logs.size(),
              logs.size() == 1 ? "" : "s", model::axis_name(axis), o.rig.c_str());
  std::fflush(stdout);
  const MotorFitResult r = identification::fit_motor(logs, start, fo);
  std::fputs(r.report().c_str(), stdout);
  identification::FitGateOptions gates;
  gates.min_r2 = o.min_r2;
  gates.max_correlation = o.max_correlation;
  std::vector<identification::FitFinding> found =
      identification::motor_fit_findings(r, logs, start, axis, gates);
  // Held-out logs: how well the fitted values predict what they were not fitted to.
  for (const std::string& p : o.validate) {
    const SineLog v =
        identification::load_sine_log(p, o.time_column, o.voltage_column, o.position_column);
    const double r2 = identification::validation_r2(r.fitted, v);
    std::printf("  validation: %s: R² of the position %.5f with the fitted values\n", p.c_str(),
                r2);
    if (!(r2 >= o.min_r2)) {
      found.push_back({"validate", core::format("%s: the fitted values predict this held-out log "
                                                "with R² %.4g, below %.4g (--min-r2)",
                                                p.c_str(), r2, o.min_r2)});
    }
  }
  std::vector<std::string> messages;
  for (const identification::FitFinding& f : found) messages.push_back(f.message);
  enforce_gates(messages, o.force, "reason(s) not to trust this fit");
  if (!o.json.empty()) {
    nlohmann::json j = json_document("fit_motor");
    j["axis"] = std::string(1, model::axis_name(axis));
    j["rig_file"] = o.rig;
    j["logs"] = o.logs;
    j["converged"] = r.converged;
    j["termination"] = r.termination;
    j["iterations"] = r.iterations;
    j["covariance"] = r.covariance_ok;
    nlohmann::json params = nlohmann::json::array();
    for (const identification::FittedValue& v : r.values) {
      params.push_back(
          {{"name", identification::parameter_name(v.parameter)},
           {"unit", identification::parameter_unit(v.parameter)},
           {"start", v.start},
           {"value", v.value},
           {"standard_error", r.covariance_ok ? json_number(v.standard_error) : nlohmann::json()},
           {"at_bound", v.at_bound},
           {"near_bound", v.near_bound}});
    }
    j["parameters"] = params;
    nlohmann::json quality = nlohmann::json::array();
    for (const identification::LogFitQuality& q : r.logs) {
      quality.push_back({{"log", q.name},
                         {"frequency_hz", q.frequency_hz},
                         {"r2_position", json_number(q.r2_position)},
                         {"r2_velocity", json_number(q.r2_velocity)},
                         {"rms_counts", q.rms_counts},
                         {"outliers", q.outliers}});
    }
    j["fit_per_log"] = quality;
    nlohmann::json findings = nlohmann::json::array();
    for (const identification::FitFinding& f : found) {
      findings.push_back({{"gate", f.gate}, {"message", f.message}});
    }
    j["findings"] = findings;
    j["forced"] = !found.empty();
    write_json(o.json, j);
    std::printf("  json:      %s\n", o.json.c_str());
  }
  if (!o.out.empty()) {
    std::string logs;
    for (const std::string& l : o.logs) logs += (logs.empty() ? "" : " ") + l;
    write_text_atomically(
        o.out, metadata_header({{"rig", o.rig},
                                {"rig_digest", file_digest(o.rig)},
                                {"axis", std::string(1, model::axis_name(axis))},
                                {"logs", logs}}) +
                   r.rig_file(identification::overlay_base_path(o.rig, o.out), axis, o.logs));
    std::printf("  rig file:  %s (inherits %s; use it as --rig)\n", o.out.c_str(), o.rig.c_str());
  }
  if (!o.plot.empty()) plot_fit(o, logs, r, start.counts_per_mm());
}

}  // namespace

void add_fit_motor(CLI::App& fit) {
  auto o = std::make_shared<FitMotorOptions>();
  auto* cmd = fit.add_subcommand(
      "motor",
      "Fit the drive model's nonlinear parameters (viscous and Coulomb friction, dead zone,\n"
      "velocity backlash; optionally R, L, Ke, inertia) to open-loop voltage sine\n"
      "responses (docs/protocols.md#motor-fit) by nonlinear least squares (Ceres). Each log needs "
      "time,\n"
      "commanded voltage and encoder position columns, and starts at rest, e.g. from\n"
      "  ipamacs simulate open-loop --axis x --voltage '6*sin(2*pi*1*t)' --duration 10\n"
      "or a host program on the rig (data/motor/generate.sh makes a test set with known\n"
      "parameters). The rig file gives the start values and fixed parameters; the result\n"
      "is a rig file that inherits it with the fitted values.\n"
      "Example: ipamacs fit motor sine_*.tsv --axis x --out fitted.toml --plot fit.png");
  cmd->add_option("LOG", o->logs, "Open-loop log(s); several are fitted jointly")->required();
  cmd->add_option("--rig", o->rig, "Rig file: start values, bounds and fixed parameters")
      ->capture_default_str();
  cmd->add_option("--axis", o->axis, "Axis whose motor the logs drove")
      ->transform(axis_name())
      ->capture_default_str();
  cmd->add_option("--free", o->free,
                  "Parameters to fit, comma-separated: viscous, coulomb, static, deadzone (= "
                  "upper,lower), upper, lower, backlash, resistance, inductance, ke, inertia. "
                  "Without 'static', static friction keeps its ratio to Coulomb friction")
      ->capture_default_str();
  cmd->add_option("--match", o->match,
                  "Residual: 'velocity' (encoder travel per window; robust to drift) or "
                  "'position'")
      ->check(CLI::IsMember({"velocity", "position"}))
      ->capture_default_str();
  cmd->add_option("--window", o->window_ms, "Velocity window [ms]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--loss-scale", o->loss_scale,
                  "Robust loss scale [counts] (Huber, then Cauchy): larger residuals (glitches) "
                  "stop pulling the fit")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--max-iterations", o->max_iterations, "Ceres iteration limit")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads for the model runs (0: one per core)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_flag("--progress", o->progress, "Print Ceres' progress per iteration");
  cmd->add_option("--time", o->time_column, "Time column (name or number)")->capture_default_str();
  cmd->add_option("--voltage", o->voltage_column, "Voltage column")->capture_default_str();
  cmd->add_option("--position", o->position_column, "Encoder position column [mm]")
      ->capture_default_str();
  cmd->add_option("--min-r2", o->min_r2,
                  "Refuse the fit when a log's R² of the position is below this")
      ->check(in_range(-1e9, 1.0))
      ->capture_default_str();
  cmd->add_option("--max-correlation", o->max_correlation,
                  "Refuse the fit when two parameters are correlated above this |ρ|")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--validate", o->validate,
                  "Held-out log(s) to predict with the fitted values (R² reported, gated by "
                  "--min-r2)");
  cmd->add_flag("--force", o->force,
                "Write the result although a gate refuses it (R², a parameter at a bound, "
                "correlated parameters, positions beyond the travel, a log that starts moving "
                "or names another axis); the reasons print as warnings");
  cmd->add_option("--json", o->json,
                  "Write the result as JSON (docs/file_formats.md#json: parameters with "
                  "standard errors, R² per log, the gates' findings)");
  cmd->add_option("--out", o->out, "Write a rig file with the fitted values");
  cmd->add_option("--plot", o->plot, "Draw measured vs model per log (PNG, gnuplot)");
  cmd->callback([o]() { run_fit_motor(*o); });
}

}  // namespace ipamacs::app
