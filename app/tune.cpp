// ipamacs tune: G, Ti, Td of the force PID from simulated step responses
// (docs/protocols.md#tuning).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/json_out.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/gains_file.h"
#include "controller/smoothing.h"
#include "core/input_file.h"
#include "core/number_format.h"
#include "hw/rig/hardware_config.h"
#include "model/low_pass_filter.h"
#include "model/rig_file.h"
#include "model/rig_table.h"
#include "model/rig_toml.h"
#include "tuning/shard.h"
#include "tuning/task.h"
#include "tuning/tuner.h"
#include "tuning/variants.h"

namespace ipamacs::app {
namespace {

struct TuneCliOptions {
  std::string rig = default_rig_file();
  std::string calib = default_calibration_file();
  std::string axis = "z";
  double step_mn = 1.0;
  double preload_mn = 0.2;
  double step_s = 10.0;
  double approach_s = 3.0;
  std::string env = "wedge";
  // The control program's options default as everywhere (controller::ControlOptions).
  double freq_hz = controller::ControlOptions{}.frequency_hz;
  std::string filter = controller::smoothing_kind_name(controller::ControlOptions{}.smoothing);
  std::size_t samples = controller::ControlOptions{}.samples;
  double cutoff_hz = controller::ControlOptions{}.cutoff_hz;
  bool published_pid = false;
  std::string objective = "mse";
  double max_overshoot = 0.0;
  int seeds = 4;
  std::string algorithm = "direct-l";
  std::string local = "bobyqa";
  int global_evals = 100;
  int local_evals = 50;
  int threads = 0;
  bool no_noise = false;
  bool anti_windup = false;
  bool schedule = false;
  bool feedforward = false;
  double feedforward_window = 0.5;
  bool two_dof = false;
  bool integral_band = false;
  bool braking_curve = false;
  bool across_periods = false;
  double command_latency_s = 0.0;
  double sensor_lag_s = 0.0;
  std::string out;
  std::string plot;
  // The experiment as the objective (tuning/task.h) and robustness (tuning/variants.h).
  std::string task = "step";
  std::vector<double> forces;  // empty: slide 1 mN, wedge-grid the published five
  double slide_velocity = 5.0;
  std::vector<double> velocities{0.01, 0.05, 0.25, 1.0, 5.0};
  double max_reach = 0.0;
  std::string weights;
  std::string setup;
  int variants = 0;
  std::string variant_ranges;
  std::string variants_from;
  std::string robust = "mean";
  std::int64_t variant_seed = 1;
  // Sweeps beyond one machine (tuning/shard.h).
  int starts = 0;
  std::string evaluate;
  std::string shard;
  std::vector<std::string> merge;
  std::string given;  // the options as given, in declaration order (fingerprint, header)
  std::string json;
};

// " --name value…" for every option given on the command line but those in `skip`.
std::string given_options(const CLI::App& cmd, const std::vector<std::string>& skip) {
  std::string out;
  for (const CLI::Option* opt : cmd.get_options()) {
    const std::string name = opt->get_name();
    if (opt->count() == 0 || std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    out += " " + name;
    if (opt->get_expected_min() == 0) continue;  // a flag
    for (const std::string& v : opt->results()) out += " " + v;
  }
  return out;
}

// The tuning result document (docs/file_formats.md#json, schema ipamacs.tune).
nlohmann::json tune_json(const tuning::TuneResult& r) {
  auto evaluation = [&](const tuning::Evaluation& e) {
    nlohmann::json runs = nlohmann::json::array();
    for (const tuning::TaskRunMetrics& m : e.task_runs) {
      runs.push_back({{"label", m.label},
                      {"reach_s", json_number(m.reach_s)},
                      {"overshoot_pct", m.overshoot_pct},
                      {"hold_error_pct", m.hold_error_pct},
                      {"offset_pct", m.offset_pct},
                      {"rms_pct", m.rms_pct},
                      {"tripped", m.tripped}});
    }
    return nlohmann::json{{"gains", json_gains(e.gains)},
                          {"cost", e.cost},
                          {"unstable_runs", e.unstable_runs},
                          {"variant_costs", e.variant_costs},
                          {"task_runs", runs}};
  };
  nlohmann::json j = json_document("tune");
  j["task"] = r.task;
  j["evaluated"] = r.evaluated;
  j["algorithm"] = r.algorithm;
  j["seeds"] = r.seeds;
  j["evaluations"] = r.evaluations;
  j["wall_s"] = r.wall_s;
  j["robust"] = r.robust;
  j["variants"] = r.variant_names;
  j["variant_about"] = r.variant_about;
  j[r.evaluated ? "given" : "tuned"] = evaluation(r.best);
  j["published"] = evaluation(r.published);
  return j;
}

void merge_shards(const TuneCliOptions& o) {
  if (!o.out.empty()) check_outputs({{"--out", "gains file", o.out}}, {});
  const tuning::MergedResult m = tuning::merge_partial_results(o.merge);
  std::printf("tune --merge: %zu shard files of one %s (options:%s)\n", o.merge.size(),
              m.result.evaluated ? "evaluation" : "multi-start search", m.fingerprint.c_str());
  std::fputs(m.result.report().c_str(), stdout);
  if (!o.json.empty()) {
    write_json(o.json, tune_json(m.result));
    std::printf("  json:      %s\n", o.json.c_str());
  }
  if (!o.out.empty()) {
    if (m.result.evaluated) {
      throw std::invalid_argument("--out " + o.out +
                                  ": an evaluation (--evaluate) has no new gains to write");
    }
    write_text_atomically(o.out,
                          metadata_header({{"merged_shards", std::to_string(o.merge.size())}}) +
                              tuning::gains_file_text(m.result, m.problem));
    std::printf("  gains:     %s (ipamacs run --gains %s)\n", o.out.c_str(), o.out.c_str());
  }
}

// One line per unit of a partial evaluation (the merge reports the whole).
std::string sweep_units_text(const tuning::TuneResult& r) {
  std::string out;
  for (const tuning::SweepUnit& u : r.sweep) {
    const std::string variant = r.variant_names.empty() ? "nominal" : r.variant_names[u.variant];
    out += core::format("  unit %-4zu %-8s %-16s given cost %-10.4g%s published %-10.4g%s\n",
                        u.index, variant.c_str(),
                        u.gains.run.label.empty() ? "step" : u.gains.run.label.c_str(),
                        u.gains.cost, u.gains.tripped ? " TRIPS" : "", u.published.cost,
                        u.published.tripped ? " TRIPS" : "");
  }
  return out;
}

tuning::TaskWeights parse_weights(const std::string& spec) {
  tuning::TaskWeights w;
  std::size_t from = 0;
  while (from < spec.size()) {
    std::size_t comma = spec.find(',', from);
    if (comma == std::string::npos) comma = spec.size();
    const std::string item = spec.substr(from, comma - from);
    const std::size_t eq = item.find('=');
    double* target = nullptr;
    const std::string name = item.substr(0, eq);
    if (name == "rms") target = &w.rms;
    if (name == "offset") target = &w.offset;
    if (name == "hold") target = &w.hold;
    if (name == "reach") target = &w.reach;
    std::size_t used = 0;
    double v = NAN;
    if (eq != std::string::npos) {
      try {
        v = std::stod(item.substr(eq + 1), &used);
      } catch (const std::exception&) {
        used = 0;
      }
    }
    if (!target || used == 0 || used != item.size() - eq - 1 || !(v >= 0.0)) {
      throw std::invalid_argument("--weights " + spec +
                                  ": expected NAME=VALUE,... with NAME one "
                                  "of rms, offset, hold, reach and VALUE ≥ 0 (got '" +
                                  item + "')");
    }
    *target = v;
    from = comma + 1;
  }
  return w;
}

void plot_steps(const std::string& png, const tuning::ForceStepProblem& p,
                const tuning::TuneResult& r) {
  const tuning::ForceStepResponse a = tuning::run_force_step(p, r.best.gains, 1);
  const tuning::ForceStepResponse b = tuning::run_force_step(p, r.published.gains, 1);
  const std::string data = png + ".tsv";
  std::ofstream f(data);
  if (!f) throw std::runtime_error(data + ": cannot open for writing");
  f << "# time_s\ttuned_mn\tpublished_mn\treference_mn\n";
  const std::size_t n = std::min(a.t_s.size(), b.t_s.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double ref = a.t_s[k] < a.step_time_s ? p.preload_mn : p.reference_mn;
    f << a.t_s[k] << '\t' << a.force_mn[k] << '\t' << b.force_mn[k] << '\t' << ref << '\n';
  }
  f.close();
  // Zoomed on the transient: from just before the step to past the later of the two settling
  // times; the metrics marked.
  const double settle =
      std::max(r.best.metrics.settling_time_s, r.published.metrics.settling_time_s);
  PlotSpec spec{
      png,
      core::format("force step %.3g -> %.3g mN at %g Hz (seed 1)", p.preload_mn, p.reference_mn,
                   p.control.frequency_hz),
      data,
      "time [s]",
      "pressing force [mN]",
      "",
      {{2, "tuned gains", false}, {3, "published gains", false}, {4, "reference", false}}};
  spec.x_range = core::format("[%g:%g]", a.step_time_s - 0.2,
                              a.step_time_s + std::min(p.step_s, std::max(1.0, 2.0 * settle)));
  spec.key = "bottom right";
  spec.labels = {
      {0.35, 0.45,
       core::format("tuned: G %.4g, Ti %.4g x 20 ms, Td %.4g s; rise %.3f s, settle %.3f s, "
                    "overshoot %.1f %%",
                    r.best.gains.g, r.best.gains.ti, r.best.gains.td, r.best.metrics.rise_time_s,
                    r.best.metrics.settling_time_s, r.best.metrics.overshoot_pct)},
      {0.35, 0.39,
       core::format("published: rise %.3f s, settle %.3f s, overshoot %.1f %%",
                    r.published.metrics.rise_time_s, r.published.metrics.settling_time_s,
                    r.published.metrics.overshoot_pct)}};
  plot_log(spec);
  std::printf("  plot:      %s (data %s)\n", png.c_str(), data.c_str());
}

void run_tune(const TuneCliOptions& o) {
  if (!o.merge.empty()) {
    merge_shards(o);
    return;
  }
  if (!o.shard.empty() && o.out.empty()) {
    throw std::invalid_argument("--shard " + o.shard +
                                ": needs --out PART.toml, the partial result file that "
                                "`tune --merge` combines");
  }
  if (!o.evaluate.empty() && !o.out.empty() && o.shard.empty()) {
    throw std::invalid_argument("--out " + o.out +
                                ": --evaluate writes no gains file (with --shard, --out is the "
                                "partial result)");
  }
  check_outputs({{"--out", o.shard.empty() ? "gains file" : "partial result file", o.out},
                 {"--plot", "plot", o.plot},
                 {"--json", "JSON", o.json}},
                {{"--rig", "rig file", o.rig}, {"--calib", "calibration file", o.calib}});
  if (o.axis != "z") {
    throw std::runtime_error("--axis " + o.axis +
                             ": only the Z axis has a contact environment for a force step");
  }
  tuning::ForceStepProblem p =
      tuning::make_force_step_problem(o.rig, controller::load_calibration_file(o.calib));
  // A task's rig: slide and wedge-grid run on the wedge protocol's overlay of --rig (its
  // wedge setup selected where it has one, as experiment reproduce does); a pattern file on
  // --rig itself (with --setup NAME selected).
  tuning::TuneTask task;
  task.kind = tuning::parse_task_kind(o.task);
  toml::table rig_table;
  std::string rig_source = o.rig;
  if (task.kind == tuning::TaskKind::kSlide || task.kind == tuning::TaskKind::kWedgeGrid ||
      !o.setup.empty()) {
    const bool wedge = task.kind != tuning::TaskKind::kPattern;
    const std::string setup = o.setup.empty() ? "wedge" : o.setup;
    rig_source = o.rig + " (" + (wedge ? "the wedge protocol" : "setup " + setup) + ")";
    const std::string text = model::protocol_overlay_text(
        o.rig, wedge ? "wedge" : setup, setup, wedge ? model::kWedgeEnvironmentToml : "");
    if (!o.setup.empty()) {
      const auto names = model::rig_setup_names(o.rig);
      if (std::find(names.begin(), names.end(), o.setup) == names.end()) {
        throw std::invalid_argument("--setup " + o.setup + ": " + o.rig + " has no [setups." +
                                    o.setup + "]");
      }
    }
    rig_table = model::resolve_rig_base(model::parse_rig_toml(text, rig_source), rig_source);
  } else {
    rig_table = model::load_rig_toml(o.rig);
  }
  if (task.kind != tuning::TaskKind::kStep)
    p.rig = model::rig_params_from_table(rig_table, rig_source);
  if (task.kind == tuning::TaskKind::kSlide) {
    task.forces_mn = o.forces.empty() ? std::vector<double>{1.0} : o.forces;
    task.velocities_mm_s = {o.slide_velocity};
  } else if (task.kind == tuning::TaskKind::kWedgeGrid) {
    task.forces_mn = o.forces.empty() ? std::vector<double>{10, 5, 1, 0.5, 0.2} : o.forces;
    task.velocities_mm_s = o.velocities;
  } else if (task.kind == tuning::TaskKind::kPattern) {
    task.pattern_name = o.task;
    try {
      task.pattern_text = core::read_input_file(o.task, {1 << 20, "pattern file"});
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument("--task " + o.task +
                                  ": not step, slide or wedge-grid, and not a pattern file that "
                                  "can be read (" +
                                  e.what() + ")");
    }
  }
  if (!o.weights.empty()) task.weights = parse_weights(o.weights);
  task.max_overshoot_pct = o.max_overshoot;
  task.max_reach_s = o.max_reach;
  task.validate();
  p.environment =
      o.env == "plane" ? tuning::StepEnvironment::kPlane : tuning::StepEnvironment::kWedge;
  p.reference_mn = o.step_mn;
  p.preload_mn = o.preload_mn;
  p.step_s = o.step_s;
  p.approach_s = o.approach_s;
  p.noise = !o.no_noise;
  p.control.frequency_hz = o.freq_hz;
  p.control.smoothing = controller::parse_smoothing_kind(o.filter);
  p.control.samples = o.samples;
  p.control.cutoff_hz = o.cutoff_hz;
  p.control.command_latency_s = o.command_latency_s;
  p.control.sensor_lag_s = o.sensor_lag_s;
  p.control.smoothing_across_periods = o.across_periods;
  if (o.published_pid) p.control.pid_form = controller::PidForm::kPublished;
  p.validate();
  // The simulated rig knows its command path; a host that plans without it brakes late.
  if (p.rig.command_path.latency_s > 0 && o.command_latency_s == 0) {
    std::fprintf(stderr,
                 "tune: note: the rig's command path delays every command by %.4g ms; give "
                 "--command-latency %.9g so the controller plans with it (velocity correction, "
                 "position tracking, the braking curve)\n",
                 1e3 * p.rig.command_path.latency_s, p.rig.command_path.latency_s);
  }
  // Likewise its Z bridge amplifier: the braking curve brakes late by the filter's delay.
  const double amplifier_lag =
      model::group_delay_s(p.rig.sensor.z.amplifier_cutoff_hz, p.rig.sensor.z.amplifier_order);
  if (amplifier_lag > 0 && o.sensor_lag_s == 0) {
    std::fprintf(stderr,
                 "tune: note: the rig's Z bridge amplifier (%.4g Hz, order %d) delays the force "
                 "by %.4g ms; give --sensor-lag %.6g so the braking curve makes it up\n",
                 p.rig.sensor.z.amplifier_cutoff_hz, p.rig.sensor.z.amplifier_order,
                 1e3 * amplifier_lag, amplifier_lag);
  }
  // A rig file whose stages are on GCS controllers: the twin's host sees those axes as the
  // hardware host will, through the replica of the commands it sent (velocity correction
  // starts from that v_act; hw/gcs/sent_replica_axis.h). Nothing is connected.
  p.sent_replica = hw::sent_replica_axes(hw::hardware_config_from(model::load_rig_file(o.rig)));
  std::string replica_axes;
  for (int a = 0; a < 3; ++a) {
    if (p.sent_replica[static_cast<std::size_t>(a)]) replica_axes += "XYZ"[a];
  }
  if (!replica_axes.empty()) {
    std::fprintf(stderr,
                 "tune: note: %s puts axes %s on GCS controllers: the simulated host reads "
                 "their profile as the replica of the commands it sent, as the hardware host "
                 "does\n",
                 o.rig.c_str(), replica_axes.c_str());
  }

  tuning::TuneOptions t;
  t.task = task;
  t.variants =
      tuning::variants_from_files(rig_table, rig_source, o.variants, o.variant_ranges,
                                  o.variants_from, static_cast<std::uint64_t>(o.variant_seed));
  t.robust = tuning::parse_robust(o.robust);
  t.objective = tuning::parse_objective(o.objective);
  t.max_overshoot_pct = o.max_overshoot;
  t.seeds = o.seeds;
  t.algorithm = o.algorithm;
  t.local = o.local;
  t.global_evaluations = o.global_evals;
  t.local_evaluations = o.local_evals;
  t.threads = o.threads;
  t.anti_windup = o.anti_windup;
  t.schedule = o.schedule;
  t.feedforward = o.feedforward;
  t.feedforward_window_s = o.feedforward_window;
  t.two_dof = o.two_dof;
  t.integral_band = o.integral_band;
  t.braking_curve = o.braking_curve;
  t.starts = o.starts;
  if (!o.shard.empty()) t.shard = tuning::parse_shard(o.shard);
  controller::ForcePidGains given;
  if (!o.evaluate.empty()) {
    const controller::GainsFile g = controller::load_gains_file(o.evaluate);
    given = g.gains[2];
    p.control.pid_form = g.form;
    if (o.starts > 0) throw std::invalid_argument("--evaluate and --starts: evaluate or search");
    if (!o.plot.empty()) throw std::invalid_argument("--plot: not with --evaluate");
  }
  const bool tty = isatty(fileno(stderr));
  t.progress = [tty](const tuning::TuneProgress& s) {
    if (s.evaluations % 10 != 0) return;
    std::fprintf(stderr, "%s  %s: %ld evaluations, best cost %.6g (G %.4g, Ti %.4g, Td %.4g)%s",
                 tty ? "\r" : "", s.stage, s.evaluations, s.best_cost, s.best.g, s.best.ti,
                 s.best.td, tty ? "   " : "\n");
  };
  t.validate();
  if (task.kind == tuning::TaskKind::kStep) {
    std::printf(
        "tuning the Z force PID: step %.4g -> %.4g mN on the %s, %g Hz, %s of %zu, "
        "noise %s, %d seeds\n",
        p.preload_mn, p.reference_mn, o.env.c_str(), o.freq_hz, o.filter.c_str(), o.samples,
        p.noise ? "on" : "off", t.seeds);
  } else {
    std::printf(
        "tuning the Z force PID on the task %s, rig %s, %g Hz, %s of %zu, %d seed%s%s\n",
        task.label().c_str(), rig_source.c_str(), o.freq_hz, o.filter.c_str(), o.samples, t.seeds,
        t.seeds == 1 ? "" : "s",
        t.variants.empty()
            ? ""
            : (", " + std::to_string(t.variants.size()) + " variants (" + o.robust + ")").c_str());
  }
  if (!o.shard.empty()) std::printf("  shard %s: this process runs its share\n", o.shard.c_str());
  std::fflush(stdout);
  const tuning::TuneResult r =
      o.evaluate.empty() ? tuning::tune(p, t) : tuning::evaluate_sweep(p, given, t);
  if (tty) std::fprintf(stderr, "\r%100s\r", "");
  if (!o.shard.empty()) {
    // The sweep's identity: the options as given (but where this share goes) and digests of
    // what the files resolved to, so shards of different inputs do not merge.
    std::ostringstream rig_text;
    rig_text << rig_table;
    std::string variants;
    for (const tuning::PlantVariant& v : t.variants) variants += v.name + ":" + v.about + "\n";
    const std::string fingerprint =
        o.given + " [rig " + text_digest(rig_text.str()) + ", calibration " + file_digest(o.calib) +
        ", variants " + text_digest(variants) + ", task " + text_digest(task.pattern_text) + "]";
    std::fputs((r.evaluated && !t.shard.whole() ? sweep_units_text(r) : r.report()).c_str(),
               stdout);
    write_text_atomically(
        o.out, tuning::partial_result_text(r, p, fingerprint,
                                           "ipamacs tune" + o.given + " --shard " + o.shard));
    std::printf("  partial:   %s (shard %s; combine all with ipamacs tune --merge)\n",
                o.out.c_str(), o.shard.c_str());
    return;
  }
  std::fputs(r.report().c_str(), stdout);
  if (!o.json.empty()) {
    write_json(o.json, tune_json(r));
    std::printf("  json:      %s\n", o.json.c_str());
  }
  if (!o.out.empty()) {
    write_text_atomically(o.out, metadata_header({{"rig", o.rig},
                                                  {"rig_digest", file_digest(o.rig)},
                                                  {"calibration", o.calib},
                                                  {"task", task.label()}}) +
                                     tuning::gains_file_text(r, p));
    std::printf("  gains:     %s (ipamacs run --gains %s)\n", o.out.c_str(), o.out.c_str());
  }
  if (!o.plot.empty()) {
    if (task.kind != tuning::TaskKind::kStep) {
      throw std::invalid_argument(
          "--plot: the step responses are drawn for --task step; for a "
          "task, run the tuned gains with `experiment wedge-grid --gains`");
    }
    plot_steps(o.plot, p, r);
  }
}

}  // namespace

void add_tune(CLI::App& app) {
  auto o = std::make_shared<TuneCliOptions>();
  auto* cmd = app.add_subcommand(
      "tune",
      "Find the force controller's G, Ti, Td (docs/control_laws.md#force-pid) from simulated step "
      "responses\n"
      "(docs/protocols.md#tuning): every evaluation runs the real control program on the simulated "
      "rig —\n"
      "the sensor pressing on the environment with a preload, then a step of the\n"
      "reference force — for each noise seed, and NLopt minimises the average objective\n"
      "(a global stage, then a local polish). The result is a gains file for\n"
      "'ipamacs run --gains'. With --task slide, wedge-grid or a pattern file the candidates\n"
      "run that experiment instead and are scored on the true force (reach, overshoot, hold,\n"
      "sliding offset, RMS); --variants N --variant-ranges FILE tunes over plant variants.\n"
      "Example: ipamacs tune --step 1 --seeds 4 --out gains.toml --plot tune.png\n"
      "Example: ipamacs tune --task slide --rig data/rig/published.toml --calib "
      "data/calibration/published_needle.calib \\\n"
      "           --variants 8 --variant-ranges data/variants/published_30pct.toml --robust worst "
      "--feedforward --out robust.toml");
  cmd->add_option("--rig", o->rig, "Rig description file (stages, sensor, noise)")
      ->capture_default_str();
  cmd->add_option("--calib", o->calib,
                  "Calibration-coefficient file (docs/file_formats.md#calibration)")
      ->capture_default_str();
  cmd->add_option("--axis", o->axis, "Axis of the force loop (z: normal force)")
      ->capture_default_str();
  cmd->add_option("--step", o->step_mn, "Reference force after the step [mN, pressing]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--preload", o->preload_mn, "Force before the step [mN]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--duration", o->step_s, "Simulated time after the step [s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--approach", o->approach_s, "Approach and preload time before the step [s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--env", o->env,
                  "Surface under the sensor: wedge (5°, docs/protocols.md#wedge) or plane")
      ->check(CLI::IsMember({"wedge", "plane"}))
      ->capture_default_str();
  cmd->add_option("--freq", o->freq_hz, "Operation frequency [Hz]")
      ->check(in_range(1.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--command-latency", o->command_latency_s,
                  "The host's estimate of how late a command acts on the card [s] (run "
                  "--command-latency; on a twin its [command_path] latency_s): velocity "
                  "correction and position tracking start from the velocity the stage will have "
                  "then")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--sensor-lag", o->sensor_lag_s,
                  "The host's estimate of how late the force signal is before the DAQ [s] (run "
                  "--sensor-lag; a bridge amplifier's one pole at f_c: 1/(2*pi*f_c)): the "
                  "braking curve's lead makes it up")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--filter", o->filter, "Force smoothing: mean, median or lowpass")
      ->check(CLI::IsMember({"mean", "median", "lowpass"}))
      ->capture_default_str();
  cmd->add_option("--samples", o->samples, "Smoothing over the last N samples")
      ->capture_default_str();
  cmd->add_flag("--across-periods", o->across_periods,
                "The --samples window spans period boundaries: the newest N samples (the same N ms "
                "at any rate) instead of the period's own (one per period at 1 kHz)");
  cmd->add_option("--cutoff", o->cutoff_hz, "Low-pass cut-off [Hz]")->capture_default_str();
  cmd->add_flag("--published-pid", o->published_pid, "Tune the literal period-bound law");
  cmd->add_option("--objective", o->objective,
                  "mse (published: mean square error to the ideal step), itae, or spec "
                  "(settling + rise time with overshoot/steady-error penalties)")
      ->check(CLI::IsMember({"mse", "itae", "spec"}))
      ->capture_default_str();
  cmd->add_option("--max-overshoot", o->max_overshoot,
                  "Penalise overshoot above this [%] (0: none; spec default 10)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Noise seeds averaged per evaluation")
      ->check(in_range(1, 64))
      ->capture_default_str();
  cmd->add_option("--algorithm", o->algorithm, "Global stage: direct-l, crs2, mlsl or isres")
      ->check(CLI::IsMember({"direct-l", "crs2", "mlsl", "isres"}))
      ->capture_default_str();
  cmd->add_option("--local", o->local, "Local polish: bobyqa, sbplx or none")
      ->check(CLI::IsMember({"bobyqa", "sbplx", "none"}))
      ->capture_default_str();
  cmd->add_option("--global-evals", o->global_evals, "Evaluation budget of the global stage")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--local-evals", o->local_evals, "Evaluation budget of the local stage")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads for the seeds' runs (0: one per core)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_flag("--no-noise", o->no_noise, "Switch the sensor noise off");
  cmd->add_flag("--anti-windup", o->anti_windup,
                "Conditional integration at the velocity limit for every candidate");
  cmd->add_flag("--schedule", o->schedule,
                "Also tune a gain schedule: G x factor far from the reference, G near it "
                "(5 parameters)");
  cmd->add_option("--task", o->task,
                  "What each candidate runs (tuning/task.h): step (the force step), slide (the "
                  "wedge protocol at --forces and --slide-velocity), wedge-grid (forces × "
                  "velocities), or a PATTERN_FILE whose F() patterns are scored; tasks are "
                  "scored on the true force")
      ->capture_default_str();
  cmd->add_option("--forces", o->forces,
                  "slide, wedge-grid: reference forces [mN] (default: 1; the grid: 10 5 1 0.5 0.2)")
      ->delimiter(',');
  cmd->add_option("--slide-velocity", o->slide_velocity, "slide: sliding velocity [mm/s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--velocities", o->velocities, "wedge-grid: sliding velocities [mm/s]")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--max-reach", o->max_reach,
                  "Tasks: penalise a time to reach above this [s] (+10 % cost per 10 % beyond; 0: "
                  "none)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--weights", o->weights,
                  "Tasks: the cost's weights, rms=1,offset=1,hold=1,reach=10 (per %, per s)");
  cmd->add_option("--setup", o->setup,
                  "Select the rig's [setups.NAME] (slide and wedge-grid select 'wedge' where "
                  "the rig has it)");
  cmd->add_option("--variants", o->variants,
                  "Robust tuning: N plant variants (a Latin hypercube over --variant-ranges); "
                  "every candidate runs every variant × seed")
      ->check(in_range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--variant-ranges", o->variant_ranges,
                  "TOML: rig key = [low, high] per varied key (tuning/variants.h)");
  cmd->add_option("--variants-from", o->variants_from,
                  "A fitted rig file (fit motor/fit rig --out): the variants are drawn from its "
                  "[fit] uncertainty, N(values, covariance)");
  cmd->add_option("--variant-seed", o->variant_seed, "Seed of the variants' sampling")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--robust", o->robust,
                  "How the variants' costs combine: mean, worst, or cvar:ALPHA (the mean of "
                  "the worst ALPHA fraction)")
      ->capture_default_str();
  cmd->add_flag("--feedforward", o->feedforward,
                "Surface feedforward on Z for every candidate (version-2 gains file), its gain "
                "searched in [0, 1.5] (docs/control_laws.md#surface-feedforward)");
  cmd->add_option("--feedforward-window", o->feedforward_window,
                  "The feedforward's slope-estimate forgetting time [s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_flag("--two-dof", o->two_dof,
                "2-DOF form for every candidate: derivative on the measurement, set-point weight "
                "b searched in [0, 1] (version-2 gains file)");
  cmd->add_flag("--integral-band", o->integral_band,
                "Integral separation for every candidate: integrate only while |error| <= "
                "beta x |F_ref|, beta searched in [0.02, 1] (version-2 gains file; "
                "docs/control_laws.md#integral-separation)");
  cmd->add_flag("--braking-curve", o->braking_curve,
                "The approach's braking curve for every candidate: towards the reference no "
                "faster than the stage can still stop by (1 + m) x |F_ref|, and that fast far "
                "below it; m in [0, 0.3] and the band in [0.05, 1] searched (version-2 gains "
                "file; docs/control_laws.md#braking-curve; give --command-latency)");
  cmd->add_option("--starts", o->starts,
                  "Multi-start global stage instead of --algorithm: M independent local searches "
                  "(--local, --local-evals each) from the published gains and M - 1 Halton "
                  "points of the box; shardable")
      ->check(in_range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--evaluate", o->evaluate,
                  "No search: evaluate this gains file and the published gains on the task over "
                  "every variant x cell (the wedge grid's runs), with the same report; shardable");
  cmd->add_option("--shard", o->shard,
                  "K/N: run share K of N of the independent units (--starts, --evaluate) and "
                  "write a partial result to --out (docs/protocols.md#shards)");
  cmd->add_option("--merge", o->merge,
                  "Combine the partial results of every shard (FILES...) into the one-process "
                  "result; --out writes the gains file")
      ->expected(1, -1);
  cmd->add_option("--out", o->out,
                  "Write the gains file (TOML); with --shard the partial result file");
  cmd->add_option("--json", o->json,
                  "Write the result as JSON (docs/file_formats.md#json: tuned and published "
                  "gains, costs per variant, task metrics)");
  cmd->add_option("--plot", o->plot, "Draw tuned vs published step responses (PNG)");
  cmd->callback([o, cmd]() {
    o->given =
        given_options(*cmd, {"--shard", "--out", "--threads", "--merge", "--plot", "--json"});
    run_tune(*o);
  });
}

}  // namespace ipamacs::app
