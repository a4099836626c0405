// ipamacs fit arx: ARX models from logged input/output columns (docs/protocols.md#arx).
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
#include "identification/arx.h"
#include "identification/log_table.h"
#include "identification/servo_check.h"
#include "model/rig_file.h"

namespace ipamacs::app {
namespace {

using identification::ArxModel;
using identification::ArxOrders;
using identification::Experiment;

struct FitArxOptions {
  std::vector<std::string> logs;
  std::string input, output;
  int na = 1, nb = 1, nk = 1;
  std::vector<std::string> validate;
  std::vector<int> select;
  std::string out;
  std::string plot;
  double min_r2 = 0.9;  // the gate (identification/fit_gates.h) on the one-step prediction
  bool force = false;
  std::string json;
};

Experiment load_experiment(const std::string& path, const std::string& in, const std::string& out) {
  const identification::LogTable t = identification::load_log_table(path);
  Experiment e;
  e.u = t.column(t.find(in));
  e.y = t.column(t.find(out));
  if (e.y.size() < 10) throw identification::LogError(path + ": too few samples for a fit");
  return e;
}

double mean_r2(const ArxModel& m, const std::vector<Experiment>& data, bool free_run) {
  double sum = 0;
  for (const Experiment& e : data) {
    sum += identification::r_squared(
        e.y, free_run ? identification::simulate(m, e) : identification::predict(m, e),
        m.first_row());
  }
  return sum / data.size();
}

void run_fit_arx(const FitArxOptions& o) {
  {
    std::vector<NamedPath> in;
    for (const std::string& p : o.logs) in.push_back({"LOGS", "log", p});
    for (const std::string& p : o.validate) in.push_back({"--validate", "validation log", p});
    check_outputs(
        {{"--out", "model file", o.out}, {"--plot", "plot", o.plot}, {"--json", "JSON", o.json}},
        in);
  }
  std::vector<Experiment> est, val;
  for (const std::string& p : o.logs) est.push_back(load_experiment(p, o.input, o.output));
  for (const std::string& p : o.validate) val.push_back(load_experiment(p, o.input, o.output));
  ArxOrders orders{o.na, o.nb, o.nk};
  if (!o.select.empty()) {
    if (o.select.size() != 3) throw std::invalid_argument("--select needs NA,NB,NK");
    const auto ranked =
        identification::select_orders(est, val, {o.select[0], o.select[1], o.select[2]});
    if (ranked.empty()) throw std::runtime_error("no order could be fitted");
    std::printf("order selection (free-run loss on %s data):\n",
                val.empty() ? "the estimation" : "the validation");
    std::printf("  %-18s %14s %10s %10s %10s\n", "orders", "loss", "R2 (sim)", "AIC", "MDL");
    const identification::OrderCandidate* best_mdl = &ranked[0];
    for (std::size_t k = 0; k < ranked.size(); ++k) {
      const auto& c = ranked[k];
      if (c.mdl < best_mdl->mdl) best_mdl = &c;
      if (k < 10) {
        std::printf("  %-18s %14.6g %10.5f %10.4f %10.4f\n", c.orders.text().c_str(),
                    c.validation_loss, c.validation_r2, c.aic, c.mdl);
      }
    }
    std::printf("  best by loss: %s; best by MDL: %s (used)\n\n", ranked[0].orders.text().c_str(),
                best_mdl->orders.text().c_str());
    orders = best_mdl->orders;
  }
  const ArxModel m = identification::fit_arx(est, orders);
  std::printf("ARX %s from %zu log%s (%ld regression rows), input '%s', output '%s'\n",
              orders.text().c_str(), est.size(), est.size() == 1 ? "" : "s", m.rows,
              o.input.c_str(), o.output.c_str());
  if (m.rank_deficient()) {
    std::printf(
        "  WARNING: regressors have rank %d < %d parameters: the input is not "
        "persistently exciting for these orders; coefficients are not unique\n",
        m.rank, m.parameters);
  }
  for (int i = 0; i < orders.na; ++i) {
    std::printf("  a%-2d = %+.8g  ± %.3g\n", i + 1, m.a[i], m.a_se[i]);
  }
  for (int j = 0; j < orders.nb; ++j) {
    std::printf("  b%-2d = %+.8g  ± %.3g\n", j + 1, m.b[j], m.b_se[j]);
  }
  std::printf("  noise variance %.6g; AIC %.4f, MDL %.4f\n", m.noise_variance, m.aic(), m.mdl());
  std::printf("  R² estimation data: one-step prediction %.6f, free-run simulation %.6f\n",
              mean_r2(m, est, false), mean_r2(m, est, true));
  if (!val.empty()) {
    std::printf("  R² validation data: one-step prediction %.6f, free-run simulation %.6f\n",
                mean_r2(m, val, false), mean_r2(m, val, true));
  }
  const auto residuals = identification::analyse_residuals(m, val.empty() ? est : val);
  std::printf("  residuals: %s\n", residuals.verdict().c_str());
  // The gate: a model that does not even predict one step ahead is not to be used.
  std::vector<std::string> refused;
  const double r2_est = mean_r2(m, est, false);
  if (!(r2_est >= o.min_r2)) {
    refused.push_back(
        core::format("one-step prediction R² %.4g on the estimation data is below "
                     "%.4g (--min-r2): check the columns and the orders",
                     r2_est, o.min_r2));
  }
  if (!val.empty() && !(mean_r2(m, val, false) >= o.min_r2)) {
    refused.push_back(
        core::format("one-step prediction R² %.4g on the validation data is below %.4g (--min-r2)",
                     mean_r2(m, val, false), o.min_r2));
  }
  enforce_gates(refused, o.force, "reason(s) not to trust this model");
  if (!o.json.empty()) {
    nlohmann::json j = json_document("fit_arx");
    j["logs"] = o.logs;
    j["input"] = o.input;
    j["output"] = o.output;
    j["orders"] = {{"na", orders.na}, {"nb", orders.nb}, {"nk", orders.nk}};
    j["a"] = m.a;
    j["a_se"] = m.a_se;
    j["b"] = m.b;
    j["b_se"] = m.b_se;
    j["noise_variance"] = m.noise_variance;
    j["aic"] = m.aic();
    j["mdl"] = m.mdl();
    j["r2"] = {{"prediction", json_number(mean_r2(m, est, false))},
               {"simulation", json_number(mean_r2(m, est, true))}};
    if (!val.empty()) {
      j["r2_validation"] = {{"prediction", json_number(mean_r2(m, val, false))},
                            {"simulation", json_number(mean_r2(m, val, true))}};
    }
    j["residuals"] = residuals.verdict();
    j["findings"] = refused;
    j["forced"] = !refused.empty();
    write_json(o.json, j);
    std::printf("  json:      %s\n", o.json.c_str());
  }
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    if (!f) throw std::runtime_error(o.out + ": cannot open for writing");
    f.precision(17);
    f << "# ARX model from ipamacs fit arx: A(q) y = q^-nk B(q) u + e\n[arx]\n";
    f << "na = " << orders.na << "\nnb = " << orders.nb << "\nnk = " << orders.nk << "\n";
    auto list = [&](const char* key, const std::vector<double>& v) {
      f << key << " = [";
      for (std::size_t k = 0; k < v.size(); ++k) f << (k ? ", " : "") << v[k];
      f << "]\n";
    };
    list("a", m.a);
    list("a_se", m.a_se);
    list("b", m.b);
    list("b_se", m.b_se);
    f << "noise_variance = " << m.noise_variance << "\n";
    f << "r2_prediction = " << mean_r2(m, est, false) << "\n";
    f << "r2_simulation = " << mean_r2(m, est, true) << "\n";
    if (!f) throw std::runtime_error(o.out + ": write failed");
    std::printf("  model:     %s\n", o.out.c_str());
  }
  if (!o.plot.empty()) {
    // System-identification style (SITB's compare): measured against the model over time
    // with the fit % in the title, the one-step residual below it, and the residual's
    // autocorrelation (and its cross-correlation with the input) against the 95 % band.
    const Experiment& e = val.empty() ? est[0] : val[0];
    const std::string& shown = val.empty() ? o.logs[0] : o.validate[0];
    const std::vector<double> sim = identification::simulate(m, e),
                              pred = identification::predict(m, e);
    const identification::LogTable table = identification::load_log_table(shown);
    std::vector<double> t(e.y.size());
    const bool timed = [&] {
      try {
        const std::vector<double>& col = table.column(table.find("time_s"));
        if (col.size() != t.size()) return false;
        t = col;
        return true;
      } catch (const identification::LogError&) {
        return false;
      }
    }();
    if (!timed) {
      for (std::size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k);
    }
    auto fit_pct = [&](const std::vector<double>& model) {
      return core::fit_percent(core::r_squared(e.y, model));
    };
    const std::string data = o.plot + ".tsv";
    {
      core::TextFile f(data);
      f.text("# time\tmeasured\tsimulated\tpredicted\tresidual\n");
      for (std::size_t k = 0; k < e.y.size(); ++k) {
        f.value(t[k]).tab().value(e.y[k]).tab().value(sim[k]).tab().value(pred[k]).tab();
        f.value(e.y[k] - pred[k]).newline();
      }
      f.close();
    }
    const std::string corr = o.plot + ".corr.tsv";
    {
      core::TextFile f(corr);
      // The cross-correlation's bars a third of a lag to the right, so both show.
      f.text("# lag\tautocorrelation\tcross_correlation\tlag_shifted\n");
      for (std::size_t k = 0; k < residuals.cross_correlation.size(); ++k) {
        f.integer(static_cast<long long>(k)).tab();
        f.value(k == 0 ? 1.0 : residuals.autocorrelation[k - 1]).tab();
        f.value(residuals.cross_correlation[k]).tab().value(static_cast<double>(k) + 0.33);
        f.newline();
      }
      f.close();
    }
    const std::string x = timed ? "time [s]" : "sample";
    PlotSpec compare{
        "",
        core::format("%s, %s: simulation fit %.1f %%, prediction fit %.1f %%",
                     short_name(shown).c_str(), o.output.c_str(), fit_pct(sim), fit_pct(pred)),
        data,
        x,
        o.output,
        "",
        {{2, "measured"}, {3, "free-run simulation"}, {4, "one-step prediction"}}};
    PlotSpec residual{
        "", "one-step residual (measured - predicted)", data, x, o.output, "", {{5, "residual"}}};
    PlotSpec ac{"",
                "residual correlations",
                corr,
                "lag [samples]",
                "correlation",
                "",
                {{2, "autocorrelation of the residual", false, false, true},
                 {3, "cross-correlation with the input", false, false, true, 4}}};
    ac.band = residuals.band;
    ac.key = "top right";
    plot_panels(o.plot, "ipamacs fit arx " + orders.text(), {compare, residual, ac});
    std::printf("  plot:      %s (data %s, %s)\n", o.plot.c_str(), data.c_str(), corr.c_str());
  }
}

void run_fit_servo(const std::string& trace_path, const std::string& rig, const std::string& axis,
                   const std::string& json) {
  if (!json.empty()) check_outputs({{"--json", "JSON", json}}, {{"TRACE", "trace", trace_path}});
  const identification::ServoTrace t =
      identification::servo_trace_from_log(identification::load_log_table(trace_path));
  const model::StageParams params = model::load_stage_params(rig, model::parse_axis(axis));
  const identification::ServoReplay r = identification::replay_servo(t, params.servo);
  std::printf("servo replica on %s (%ld servo cycles), gains of axis %s in %s\n",
              trace_path.c_str(), r.samples, axis.c_str(), rig.c_str());
  std::printf(
      "  R² of the replica's motor command vs the logged one: %.6f (docs/model.md#servo-filter "
      "expects "
      "> 0.97); identical in %ld of %ld cycles\n",
      r.r2, r.identical, r.samples);
  const identification::ServoGainEstimate g =
      identification::estimate_servo_gains(t, params.servo.output_limit);
  std::printf(
      "  gains estimated from the trace (least squares, Kout = 65536, %ld unsaturated "
      "cycles, R² %.6f):\n",
      g.samples_used, g.r2);
  std::printf(
      "    kp %.2f (rig %d), ki %.2f (%d), kd %.2f (%d), kvff %.1f (%d), kaff %.0f (%d), "
      "bias %.1f (%d)\n",
      g.kp, params.servo.kp, g.ki, params.servo.ki, g.kd, params.servo.kd, g.kvff,
      params.servo.kvff, g.kaff, params.servo.kaff, g.bias, params.servo.bias);
  if (!json.empty()) {
    nlohmann::json j = json_document("fit_servo");
    j["trace"] = trace_path;
    j["rig_file"] = rig;
    j["axis"] = axis;
    j["replica"] = {
        {"r2", json_number(r.r2)}, {"identical_cycles", r.identical}, {"cycles", r.samples}};
    j["estimated_gains"] = {{"kp", g.kp},
                            {"ki", g.ki},
                            {"kd", g.kd},
                            {"kvff", g.kvff},
                            {"kaff", g.kaff},
                            {"bias", g.bias},
                            {"r2", json_number(g.r2)},
                            {"cycles_used", g.samples_used}};
    j["rig_gains"] = {{"kp", params.servo.kp},     {"ki", params.servo.ki},
                      {"kd", params.servo.kd},     {"kvff", params.servo.kvff},
                      {"kaff", params.servo.kaff}, {"bias", params.servo.bias}};
    write_json(json, j);
    std::printf("  json:      %s\n", json.c_str());
  }
}

}  // namespace

void add_fit(CLI::App& app) {
  auto* fit = app.add_subcommand("fit", "Identify models from logged data");
  fit->require_subcommand(1);
  auto o = std::make_shared<FitArxOptions>();
  auto* arx = fit->add_subcommand(
      "arx",
      "Least-squares ARX model A(q)y = q^-nk B(q)u + e from logged columns "
      "(docs/protocols.md#arx),\n"
      "with standard errors, R² of the one-step prediction and of the free-run\n"
      "simulation, and a residual analysis.\n"
      "Example: ipamacs fit arx tg.tsv --input velocity --output position --na 1 --nb 1 --nk 1");
  arx->add_option("LOG", o->logs, "Log file(s); several are fitted jointly")->required();
  arx->add_option("--input", o->input, "Input column (header name or 1-based number)")->required();
  arx->add_option("--output", o->output, "Output column (name or number)")->required();
  arx->add_option("--na", o->na, "Order of A")->capture_default_str();
  arx->add_option("--nb", o->nb, "Order of B")->capture_default_str();
  arx->add_option("--nk", o->nk, "Input delay in samples")->capture_default_str();
  arx->add_option("--validate", o->validate, "Validation log(s) for R² and order selection");
  arx->add_option("--select", o->select, "Search orders up to NA,NB,NK; rank by loss and AIC/MDL")
      ->delimiter(',');
  arx->add_option("--min-r2", o->min_r2,
                  "Refuse the model when its one-step prediction R² is below this")
      ->check(in_range(-1e9, 1.0))
      ->capture_default_str();
  arx->add_flag("--force", o->force, "Write the model although its R² is below --min-r2");
  arx->add_option("--json", o->json,
                  "Write the model and its R² as JSON (docs/file_formats.md#json)");
  arx->add_option("--out", o->out, "Write the model (TOML)");
  arx->add_option("--plot", o->plot, "Draw measured vs model (PNG, gnuplot)");
  arx->callback([o]() { run_fit_arx(*o); });

  auto trace = std::make_shared<std::string>();
  auto rig = std::make_shared<std::string>(default_rig_file());
  auto axis = std::make_shared<std::string>("x");
  auto* servo = fit->add_subcommand(
      "servo",
      "Check the servo-filter replica against a motion-card trace (position error,\n"
      "commanded velocity and acceleration, motor command per servo cycle; written by\n"
      "'ipamacs simulate move --trace'), and estimate the gains from the trace.");
  servo->add_option("TRACE", *trace, "Trace file")->required();
  servo->add_option("--rig", *rig, "Rig file whose servo gains the replica uses")
      ->capture_default_str();
  servo->add_option("--axis", *axis, "Axis of the rig file")
      ->transform(axis_name())
      ->capture_default_str();
  auto servo_json = std::make_shared<std::string>();
  servo->add_option("--json", *servo_json,
                    "Write the replica check and the estimated gains as JSON "
                    "(docs/file_formats.md#json)");
  servo->callback([=]() { run_fit_servo(*trace, *rig, *axis, *servo_json); });
  add_fit_motor(*fit);
  add_fit_rig(*fit);
}

}  // namespace ipamacs::app
