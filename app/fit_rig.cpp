// ipamacs fit rig: rig-file keys from logged runs (docs/protocols.md#rig-fit).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "app/run_options.h"
#include "core/number_format.h"
#include "core/r_squared.h"
#include "core/text_out.h"
#include "experiments/twin_fit.h"
#include "identification/log_table.h"
#include "identification/rig_fit.h"
#include "identification/rig_overlay.h"

namespace ipamacs::app {
namespace {

using identification::RigFitOptions;
using identification::RigFitResult;
using identification::RigRun;

struct FitRigOptions {
  RunOptions run;                 // the options of `ipamacs run`, applied to every run
  bool force = false;             // write a poor fit anyway (identification/fit_gates.h's rule)
  std::vector<std::string> runs;  // PATTERN=LOG
  std::string free;
  RigFitOptions fit;
  std::int64_t seed = -1;
  std::string out;
  std::string plot;
  // --targets: fitted to published results (experiments/twin_fit.h) instead of logs.
  std::string targets;
  std::vector<std::string> exclude;
  std::string set;  // KEY=VALUE,…: held, not fitted
  std::string wedge_calib;
  std::string out_wedge_calib;
  std::string work_dir;
  int seeds = 5;
  int fit_threads = 2;
};

// PATTERN=LOG, or LOG alone when the log names its pattern ("# pattern: …", the metadata of
// `ipamacs run --log-header`, docs/file_formats.md#log-metadata).
std::pair<std::string, std::string> split_run(const std::string& spec) {
  const std::size_t eq = spec.find('=');
  if (eq == std::string::npos) {
    std::string pattern;
    try {
      pattern = identification::load_log_table(spec).meta("pattern");
    } catch (const identification::LogError& e) {
      throw std::invalid_argument("--run " + spec + ": " + e.what());
    }
    if (pattern.empty()) {
      throw std::invalid_argument("--run " + spec +
                                  ": expected PATTERN=LOG, or a log that names its pattern (a "
                                  "'# pattern: FILE' line, as `ipamacs run --log-header` writes)");
    }
    return {pattern, spec};
  }
  if (eq == 0 || eq + 1 == spec.size()) {
    throw std::invalid_argument("--run " + spec + ": expected PATTERN=LOG");
  }
  return {spec.substr(0, eq), spec.substr(eq + 1)};
}

// Logged vs fitted vs start traces: Z position and normal force per run, X position and
// lateral force beside them.
// Per run, system-identification style: positions and forces logged against the fitted (and
// start) model with the fit % in the titles, and the residuals (logged - fitted) of Z and of
// the normal force in a third panel.
void plot_fit(const FitRigOptions& o, const std::vector<RigRun>& runs, const RigFitResult& r) {
  std::vector<PlotSpec> panels;
  const double T = 1.0 / o.fit.control.frequency_hz;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RigRun& log = runs[i];
    const auto fitted =
        identification::simulate_rig_run(o.run.session.rig_file, r.keys, log, o.fit, r.seed + i);
    const auto start =
        identification::simulate_rig_run(o.run.session.rig_file, {}, log, o.fit, r.seed + i);
    auto at = [T](const std::vector<controller::LogRow>& m, double t) {
      const long k = std::lround(t / T);
      return k >= 0 && k < static_cast<long>(m.size()) ? &m[static_cast<std::size_t>(k)] : nullptr;
    };
    // The fit % (core::fit_percent) over the rows the model has.
    auto fit_pct = [&](const std::vector<double>& y, auto model_of) {
      std::vector<double> model(y.size(), std::nan(""));
      for (std::size_t k = 0; k < y.size(); ++k) {
        if (const controller::LogRow* a = at(fitted, log.t_s[k])) model[k] = model_of(*a);
      }
      return core::fit_percent(core::r_squared_where(
          y, model, [&model](std::size_t k) { return std::isfinite(model[k]); }));
    };
    const double fit_z =
        fit_pct(log.position_mm[2], [](const controller::LogRow& a) { return a.position_mm[2]; });
    const double fit_fz =
        fit_pct(log.force_mn[1], [](const controller::LogRow& a) { return a.force_mn[1]; });
    const std::string data = o.plot + "." + std::to_string(i + 1) + ".tsv";
    {
      core::TextFile f(data);
      f.text(
          "# time_s\tlog_x_mm\tfit_x_mm\tlog_z_mm\tfit_z_mm\tlog_fx_mn\tfit_fx_mn\tlog_fz_mn\t"
          "fit_fz_mn\tstart_z_mm\tstart_fz_mn\tresidual_z_um\tresidual_fz_mn\n");
      const double nan = std::nan("");
      for (std::size_t n = 0; n < log.t_s.size(); ++n) {
        const controller::LogRow* a = at(fitted, log.t_s[n]);
        const controller::LogRow* b = at(start, log.t_s[n]);
        f.value(log.t_s[n]).tab().value(log.position_mm[0][n]).tab();
        f.value(a ? a->position_mm[0] : nan).tab().value(log.position_mm[2][n]).tab();
        f.value(a ? a->position_mm[2] : nan).tab().value(log.force_mn[0][n]).tab();
        f.value(a ? a->force_mn[0] : nan).tab().value(log.force_mn[1][n]).tab();
        f.value(a ? a->force_mn[1] : nan).tab().value(b ? b->position_mm[2] : nan).tab();
        f.value(b ? b->force_mn[1] : nan).tab();
        f.value(a ? 1e3 * (log.position_mm[2][n] - a->position_mm[2]) : nan).tab();
        f.value(a ? log.force_mn[1][n] - a->force_mn[1] : nan).newline();
      }
      f.close();
    }
    const std::string name = short_name(log.name);
    PlotSpec pos;
    pos.title = core::format("%s: positions, Z fit %.1f %% (R² %.4f)", name.c_str(), fit_z,
                             r.runs[i].r2_position);
    pos.data_path = data;
    pos.x_label = "time [s]";
    pos.y_label = "position [mm]";
    pos.series = {{2, "X logged", false},
                  {3, "X fitted", false},
                  {4, "Z logged", false},
                  {5, "Z fitted", false},
                  {10, "Z start values", false}};
    PlotSpec force = pos;
    force.title = core::format("%s: forces, normal fit %.1f %% (R² %.4f)", name.c_str(), fit_fz,
                               r.runs[i].r2_force);
    force.y_label = "force [mN]";
    force.series = {{6, "lateral logged", false},
                    {7, "lateral fitted", false},
                    {8, "normal logged", false},
                    {9, "normal fitted", false},
                    {11, "normal, start values", false}};
    PlotSpec residual = pos;
    residual.title = name + ": residuals, logged - fitted";
    residual.y_label = "Z [µm]";
    residual.y2_label = "normal force [mN]";
    residual.series = {{12, "Z residual [µm]", false}, {13, "normal force residual [mN]", true}};
    panels.push_back(pos);
    panels.push_back(force);
    panels.push_back(residual);
  }
  plot_panels(o.plot, "ipamacs fit rig: logged vs simulated runs", panels, 3);
  std::printf("  plot:      %s (data %s.N.tsv)\n", o.plot.c_str(), o.plot.c_str());
}

// The command line as the fitted file records it.
std::string command_line(const FitRigOptions& o, const session::RunOptions& s,
                         const std::string& wedge_calib) {
  std::string c =
      "ipamacs fit rig --targets " + o.targets + " --rig " + s.rig_file + " --free " + o.free;
  if (!o.exclude.empty()) {
    c += " --exclude ";
    for (std::size_t i = 0; i < o.exclude.size(); ++i) c += (i ? "," : "") + o.exclude[i];
  }
  if (!o.set.empty()) c += " --set " + o.set;
  if (!wedge_calib.empty()) c += " --wedge-calib " + wedge_calib;
  c += " --seeds " + std::to_string(o.seeds);
  c += " --global-evaluations " + std::to_string(o.fit.global_evaluations);
  c += " --local-evaluations " + std::to_string(o.fit.local_evaluations);
  if (!o.out.empty()) c += " --out " + o.out;
  if (!o.out_wedge_calib.empty()) c += " --out-wedge-calib " + o.out_wedge_calib;
  return c;
}

void run_fit_targets(FitRigOptions& o) {
  const session::RunOptions s = o.run.resolved();
  if (!o.runs.empty()) {
    throw std::invalid_argument("--targets and --run: fit either to published results or to logs");
  }
  const std::string calib =
      s.calibration_file == "none" ? default_calibration_file() : s.calibration_file;
  {
    std::vector<NamedPath> in = {{"--rig", "rig file", s.rig_file},
                                 {"--targets", "targets file", o.targets},
                                 {"--calib", "calibration file", calib}};
    if (!o.wedge_calib.empty()) in.push_back({"--wedge-calib", "calibration file", o.wedge_calib});
    check_outputs({{"--out", "rig file", o.out},
                   {"--out-wedge-calib", "calibration file", o.out_wedge_calib}},
                  in);
  }
  experiments::TwinFitOptions t;
  t.base_rig = s.rig_file;
  t.targets_file = o.targets;
  t.free = identification::parse_free_rig_keys(o.free);
  if (!o.set.empty()) t.fixed = identification::parse_set_rig_keys(o.set);
  t.calibration_file = calib;
  t.wedge_calibration = o.wedge_calib;
  t.data_dir = data_file("data");
  t.exclude = o.exclude;
  t.seeds = o.seeds;
  t.global_evaluations = o.fit.global_evaluations;
  t.local_evaluations = o.fit.local_evaluations;
  t.threads = o.fit_threads;
  t.work_dir = !o.work_dir.empty() ? o.work_dir
               : o.out.empty()     ? std::string("twin_fit")
                                   : o.out + ".fit";
  const bool tty = isatty(fileno(stderr));
  auto last = std::chrono::steady_clock::now();
  t.progress = [&](const experiments::TwinFitProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last).count() < 0.5 && p.cost >= p.best_cost) return;
    last = now;
    std::string best;
    for (const double v : p.best) best += " " + core::format("%.5g", v);
    std::fprintf(stderr, "%s  %-8s evaluation %ld, cost %.4g, best %.4g at%s%s", tty ? "\r" : "",
                 p.stage, p.evaluations, p.cost, p.best_cost, best.c_str(), tty ? "   " : "\n");
  };
  std::printf(
      "fitting %zu key%s of %s to the published results in %s (%d noise seeds, work "
      "files in %s/)\n",
      t.free.size(), t.free.size() == 1 ? "" : "s", s.rig_file.c_str(), o.targets.c_str(), t.seeds,
      t.work_dir.c_str());
  std::fflush(stdout);
  const experiments::TwinFitResult r = experiments::fit_twin(t);
  if (tty) std::fprintf(stderr, "\r%100s\r", "");
  std::fputs(r.report_text().c_str(), stdout);
  const std::string command = command_line(o, s, o.wedge_calib);
  if (!o.out.empty()) {
    write_text_atomically(
        o.out, r.rig_file(identification::overlay_base_path(s.rig_file, o.out), command));
    std::printf("  rig file:  %s (inherits %s; use it as --rig)\n", o.out.c_str(),
                s.rig_file.c_str());
  }
  if (!o.out_wedge_calib.empty()) {
    if (!r.wedge_calibration) {
      throw std::invalid_argument(
          "--out-wedge-calib: no wedge-setup sensor key is free (setups.wedge.sensor.z.KEY), "
          "so there is no fitted wedge calibration to write");
    }
    write_text_atomically(
        o.out_wedge_calib,
        controller::format_calibration_file(
            *r.wedge_calibration,
            "The wedge setup's calibration (the needle on the sensor): the beam coefficients of\n"
            "the fitted wedge setup's sensor (docs/protocols.md#twin).\nWritten by: " +
                command));
    std::printf("  wedge calibration: %s (experiment reproduce --wedge-calib)\n",
                o.out_wedge_calib.c_str());
  }
}

void run_fit_rig(FitRigOptions& o) {
  if (!o.targets.empty()) {
    run_fit_targets(o);
    return;
  }
  if (o.runs.empty()) {
    throw std::invalid_argument("--run PATTERN=LOG (or --targets FILE) is required");
  }
  if (!o.set.empty()) {
    throw std::invalid_argument(
        "--set: with --targets only (fitting to logs, give the held values in the START rig "
        "file, an overlay of your own)");
  }
  const session::RunOptions s = o.run.resolved();
  std::vector<std::pair<std::string, std::string>> specs;
  {
    std::vector<NamedPath> in = {{"--rig", "rig file", s.rig_file},
                                 {"--gains", "gains file", s.gains_file}};
    if (s.calibration_file != "none")
      in.push_back({"--calib", "calibration file", s.calibration_file});
    for (const std::string& spec : o.runs) {
      specs.push_back(split_run(spec));
      in.push_back({"--run", "pattern file", specs.back().first});
      in.push_back({"--run", "log", specs.back().second});
    }
    check_outputs({{"--out", "rig file", o.out}, {"--plot", "plot", o.plot}}, in);
  }
  RigFitOptions& fo = o.fit;
  fo.free = identification::parse_free_rig_keys(o.free);
  fo.control = session::resolve_control(s);
  fo.calibration = session::load_calibration(s.calibration_file);
  if (o.seed >= 0) fo.seed = static_cast<std::uint64_t>(o.seed);
  std::vector<RigRun> runs;
  std::vector<std::string> names;
  for (const auto& [pattern, log] : specs) {
    runs.push_back(identification::load_rig_run(pattern, log));
    names.push_back(pattern + " = " + log);
  }
  const bool tty = isatty(fileno(stderr));
  auto last = std::chrono::steady_clock::now();
  fo.progress = [&](const identification::RigFitProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last).count() < 0.5) return;
    last = now;
    std::string best;
    for (const double v : p.best) best += " " + core::format("%.5g", v);
    std::fprintf(stderr, "%s  %-8s evaluation %ld, cost %.4g, best %.4g at%s%s", tty ? "\r" : "",
                 p.stage, p.evaluations, p.cost, p.best_cost, best.c_str(), tty ? "   " : "\n");
  };
  std::printf("fitting %zu key%s to %zu run%s, start values from %s\n", fo.free.size(),
              fo.free.size() == 1 ? "" : "s", runs.size(), runs.size() == 1 ? "" : "s",
              s.rig_file.c_str());
  std::fflush(stdout);
  const RigFitResult r = identification::fit_rig(s.rig_file, runs, fo);
  if (tty) std::fprintf(stderr, "\r%100s\r", "");
  std::fputs(r.report().c_str(), stdout);
  // A poor fit is refused like every other fit (docs/protocols.md#fit-gates): its reasons
  // printed, nothing written, status 5; --force writes it with the reasons as warnings.
  enforce_gates(r.warnings, o.force, "reason(s) not to trust this fit");
  if (!o.out.empty()) {
    write_text_atomically(
        o.out, metadata_header({{"rig", s.rig_file}, {"rig_digest", file_digest(s.rig_file)}}) +
                   r.rig_file(identification::overlay_base_path(s.rig_file, o.out), names));
    std::printf("  rig file:  %s (inherits %s; use it as --rig)\n", o.out.c_str(),
                s.rig_file.c_str());
  }
  if (!o.plot.empty()) plot_fit(o, runs, r);
}

}  // namespace

void add_fit_rig(CLI::App& fit) {
  auto o = std::make_shared<FitRigOptions>();
  auto* cmd = fit.add_subcommand(
      "rig",
      "Fit chosen rig-file keys so that the simulated rig reproduces logged runs\n"
      "(docs/protocols.md#rig-fit): each --run's pattern file is run by the control program on\n"
      "the model of the candidate rig (START with the free keys set), with the options of\n"
      "'ipamacs run' (--freq, --gains, --calib, --filter, ... apply to every run), and its log\n"
      "rows are compared with the logged ones by time: positions and forces, each weighted by\n"
      "its noise as estimated from the log, with a robust (Huber) loss. NLopt searches the\n"
      "keys' intervals globally (DIRECT-L), then locally (BOBYQA); standard errors and\n"
      "correlations come from the Jacobian at the optimum. A key at its bound, two keys the\n"
      "runs cannot tell apart (|correlation| > 0.95, or a singular Jacobian) or a run with\n"
      "R² < 0.9 is a poor fit: refused (exit status 5, nothing written; --force writes it).\n"
      "The result is a rig file that\n"
      "inherits START with the fitted keys: use it as --rig anywhere.\n"
      "Example (logs of 'ipamacs run P --rig truth.toml --log L'):\n"
      "  ipamacs fit rig --run step.txt=step.tsv --run sine.txt=sine.tsv --rig start.toml \\\n"
      "      --free command_path.latency_s=0:0.01,contact_layer.stiffness_mn_per_mm \\\n"
      "      --out fitted.toml --plot fit.png\n"
      "With --targets FILE instead of --run, the keys are fitted to published results\n"
      "(docs/protocols.md#twin): each candidate runs 'experiment reproduce' and the cost is\n"
      "the squared distance of each metric to its published range in units of its\n"
      "tolerance (0 inside). Setup keys (setups.wedge.sensor.z.l_ofs_mm, ...) are allowed.\n"
      "  ipamacs fit rig --targets data/published/thesis_2008.toml --rig data/rig/reference.toml "
      "\\\n"
      "      --free command_path.latency_s=0:0.03,setups.wedge.sensor.z.l_ofs_mm=5:30 \\\n"
      "      --out data/rig/published.toml --out-wedge-calib "
      "data/calibration/published_needle.calib");
  cmd->add_option(
      "--run", o->runs,
      "PATTERN=LOG: a movement-pattern file and the 9-column log of its run "
      "(docs/file_formats.md#log), or LOG alone when it names its pattern (run --log-header); "
      "repeat for several runs, fitted jointly (or --targets)");
  cmd->add_option("--targets", o->targets,
                  "Fit to published results instead of logs: a published-values file "
                  "(experiments reproduce's format, e.g. data/published/thesis_2008.toml)");
  cmd->add_option("--exclude", o->exclude,
                  "With --targets: metric id prefixes reported but left out of the cost")
      ->delimiter(',');
  cmd->add_option("--set", o->set,
                  "With --targets: KEY=VALUE,… rig keys held at a value in every candidate and "
                  "written to the fitted file, not searched (a whole-number key such as "
                  "sensor.z.amplifier_order=1, or a value the targets cannot tell)");
  cmd->add_option("--wedge-calib", o->wedge_calib,
                  "With --targets: the wedge setup's calibration (default: --calib); with a free "
                  "setups.wedge.sensor key, the base its fitted calibration starts from");
  cmd->add_option("--out-wedge-calib", o->out_wedge_calib,
                  "With --targets: write the fitted wedge setup's calibration");
  cmd->add_option("--seeds", o->seeds, "With --targets: noise seeds 1…N per metric")
      ->check(in_range(1, 100))
      ->capture_default_str();
  cmd->add_option("--work-dir", o->work_dir,
                  "With --targets: candidates' rig files and reports (default: OUT.fit)");
  cmd->add_option("--fit-threads", o->fit_threads, "With --targets: protocol runs in parallel")
      ->check(positive_number())
      ->capture_default_str();
  add_run_options(*cmd, o->run);
  cmd->get_option("--rig")
      ->description(
          "START rig file: the start values of the free keys and every other value (its model "
          "part; the backend is not used)")
      ->default_str("")
      ->required();
  cmd->add_option("--free", o->free,
                  "Rig keys to fit, comma-separated dotted paths of numeric keys "
                  "(command_path.latency_s, contact_layer.stiffness_mn_per_mm, "
                  "sensor.z.amplifier_cutoff_hz, axes.z.friction.coulomb_nm, "
                  "environment.contact_stiffness_mn_per_mm, ...), each searched in its "
                  "physical range ∩ [start/4, 4·start], or KEY=LOW:HIGH")
      ->required();
  cmd->add_option("--seed", o->seed,
                  "Noise seed of the model's runs, run i seed+i (default: START's [rig] seed "
                  "+ 1000). Keep it different from the seeds simulated logs were made with")
      ->check(non_negative_number());
  cmd->add_option("--replicates", o->fit.replicates,
                  "Noise realisations of the model per run and candidate (seeds +1000·j); the "
                  "fit compares their mean with the log, which keeps the noise's effect on the "
                  "closed loop and divides the model's own noise variance by N")
      ->check(in_range(1, 64))
      ->capture_default_str();
  cmd->add_flag(
      "--no-model-noise", [o](std::int64_t) { o->fit.model_noise = false; },
      "Noise-free model runs (the logs keep theirs); under force feedback this biases keys "
      "the noise's dither acts through (friction)");
  cmd->add_option("--global-evaluations", o->fit.global_evaluations,
                  "Candidates of the global search (DIRECT-L)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--local-evaluations", o->fit.local_evaluations,
                  "Candidates of the local search (BOBYQA; 0: none)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--loss-scale", o->fit.loss_scale,
                  "Huber loss scale [noise σ]: larger residuals count linearly")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--threads", o->fit.threads,
                  "Runs of one candidate in parallel (0: one per core)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Write the fitted rig file (inherits START)");
  cmd->add_option("--plot", o->plot, "Draw logged vs fitted traces per run (PNG, gnuplot)");
  cmd->add_flag("--force", o->force,
                "Write the result although the fit is poor (a key at its bound, keys the runs "
                "cannot tell apart, a run not reproduced); the reasons print as warnings");
  cmd->footer(
      "Exit status: 0 a good fit, 1 input refused (unknown or non-numeric key, unreadable\n"
      "file; nothing written), 5 the fit finished but is poor (nothing written; --force\n"
      "writes it).");
  cmd->callback([o]() { run_fit_rig(*o); });
}

}  // namespace ipamacs::app
