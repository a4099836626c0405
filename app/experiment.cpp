// ipamacs experiment …: the published experiments on the simulated rig (docs/protocols.md#arx,
// docs/protocols.md#experiments).
//   experiment tg-study   the trajectory-generator ARX study of docs/protocols.md#arx
//   experiment wedge-grid the force-feedback robustness grid of docs/protocols.md#wedge
//   experiment filter-study force smoothing and loop stability (docs/control_laws.md#smoothing)
//   experiment tracking   R² of position formulas per law, rate and correction (issue 14)
//   experiment reproduce  every published result vs the simulated rig (docs/protocols.md#reproduce)
#include <algorithm>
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
#include "app/json_out.h"
#include "app/plot.h"
#include "controller/control_program.h"
#include "controller/smoothing.h"
#include "core/number_format.h"
#include "core/text_file.h"
#include "experiments/filter_study.h"
#include "experiments/reproduce.h"
#include "experiments/tg_study.h"
#include "experiments/tracking_study.h"
#include "experiments/wedge_grid.h"

namespace ipamacs::app {
namespace {

struct TgStudyCliOptions {
  experiments::TgStudyOptions study;
  std::string axis = "x";
  std::string out_dir = "tg_study";
  std::string plot;
  std::string json;
};

// Files of one frequency: <base>.tsv (the log) and <base>.txt (the pattern that ran).
std::string file_base(double frequency_hz) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "tg_sine_%gHz", frequency_hz);
  return buf;
}

void run_tg_study(TgStudyCliOptions o) {
  o.study.axis = o.axis == "x" ? 0 : o.axis == "y" ? 1 : 2;
  o.study.validate();
  const std::filesystem::path dir(o.out_dir);
  const identification::ArxOrders& orders = o.study.orders;
  std::printf(
      "TG study (docs/protocols.md#arx): velocity sines A·sin(2πft), A = %g mm/s, %g s each, on "
      "axis %s, commands at %g Hz; ARX %s from commanded velocity to TG commanded "
      "position\n",
      o.study.amplitude_mm_s, o.study.duration_s, o.axis.c_str(), o.study.command_hz,
      orders.text().c_str());
  std::printf(
      "  R² is given for the one-step prediction (ŷ from the measured past position) "
      "and for the free-run simulation (ŷ from the commanded velocity only)\n");
  const experiments::TgStudySummary s =
      experiments::run_tg_study(o.study, [&](const experiments::TgFrequencyResult& r) {
        std::printf("  %g Hz: %ld rows%s;", r.frequency_hz, r.model.rows,
                    r.model.rank_deficient() ? " (RANK DEFICIENT)" : "");
        for (int i = 0; i < orders.na; ++i) {
          std::printf(" a%d = %+.8g ± %.2g", i + 1, r.model.a[i], r.model.a_se[i]);
        }
        for (int j = 0; j < orders.nb; ++j) {
          std::printf(" b%d = %+.8g ± %.2g", j + 1, r.model.b[j], r.model.b_se[j]);
        }
        std::printf("; R² one-step prediction %s, free-run simulation %s\n",
                    experiments::r2_text(r.r2_prediction).c_str(),
                    experiments::r2_text(r.r2_simulation).c_str());
        std::fflush(stdout);
      });
  std::filesystem::create_directories(dir);  // only once every frequency has run
  if (!o.json.empty()) {
    nlohmann::json j = json_document("experiment_tg_study");
    j["axis"] = o.axis;
    j["amplitude_mm_s"] = o.study.amplitude_mm_s;
    j["command_hz"] = o.study.command_hz;
    j["orders"] = {{"na", orders.na}, {"nb", orders.nb}, {"nk", orders.nk}};
    nlohmann::json freqs = nlohmann::json::array();
    for (const experiments::TgFrequencyResult& r : s.results) {
      freqs.push_back({{"frequency_hz", r.frequency_hz},
                       {"a", r.model.a},
                       {"a_se", r.model.a_se},
                       {"b", r.model.b},
                       {"b_se", r.model.b_se},
                       {"r2_prediction", json_number(r.r2_prediction)},
                       {"r2_simulation", json_number(r.r2_simulation)},
                       {"r2_integrator", json_number(r.r2_integrator)},
                       {"largest_pole", r.largest_pole}});
    }
    j["frequencies"] = freqs;
    write_json(o.json, j);
  }
  for (const experiments::TgLog& log : s.logs) {
    const std::string base = file_base(log.frequency_hz);
    log.write_tsv((dir / (base + ".tsv")).string(),
                  metadata_header({{"rig", o.study.rig_file},
                                   {"rig_digest", file_digest(o.study.rig_file)},
                                   {"axis", o.axis},
                                   {"frequency_hz", core::format("%g", log.frequency_hz)}}));
    core::write_text_file(dir / (base + ".txt"),
                          experiments::tg_sine_pattern(o.study, log.frequency_hz));
  }
  const std::string tables = metadata_header(
      {{"rig", o.study.rig_file}, {"rig_digest", file_digest(o.study.rig_file)}, {"axis", o.axis}});
  core::write_text_file(dir / "tg_study.md", core::markdown_metadata(tables) + s.table_markdown());
  core::write_text_file(dir / "tg_study.csv", tables + s.table_csv());
  std::printf("\n%s\n", s.table_markdown().c_str());
  std::printf("%s\n\n", s.report().c_str());
  std::printf(
      "  logs:      %s/tg_sine_<f>Hz.tsv (pattern run: tg_sine_<f>Hz.txt); re-fit one "
      "with\n             ipamacs fit arx %s --input commanded_velocity_mm_s --output "
      "tg_position_mm --na %d --nb %d --nk %d\n",
      o.out_dir.c_str(), (dir / (file_base(s.logs.front().frequency_hz) + ".tsv")).c_str(),
      orders.na, orders.nb, orders.nk);
  std::printf("  table:     %s, %s\n", (dir / "tg_study.md").c_str(),
              (dir / "tg_study.csv").c_str());
  if (!o.plot.empty()) {
    const std::string data = (dir / "tg_study_r2.tsv").string();
    std::ofstream f(data);
    f << "# frequency_hz\tr2_prediction\tr2_simulation\tr2_integrator\n";
    f.precision(10);
    // R² axis from 1 down past the lowest value ≥ 0, to 1 − 10^k (the values differ in the
    // 3rd…6th decimal); a diverging free run (R² < 0) is off scale and named in the title.
    double lowest = 1.0;
    std::string off_scale;
    for (const auto& r : s.results) {
      f << r.frequency_hz << '\t' << r.r2_prediction << '\t' << r.r2_simulation << '\t'
        << r.r2_integrator << '\n';
      const double values[3] = {r.r2_prediction, r.r2_simulation, r.r2_integrator};
      const char* names[3] = {"one-step", "free run", "ideal integrator"};
      for (int k = 0; k < 3; ++k) {
        if (values[k] >= 0.0) {
          lowest = std::min(lowest, values[k]);
        } else {
          char buf[96];
          std::snprintf(buf, sizeof buf, "%s%s at %g Hz: R² %s", off_scale.empty() ? "" : ", ",
                        names[k], r.frequency_hz, experiments::r2_text(values[k]).c_str());
          off_scale += buf;
        }
      }
    }
    f.close();
    if (!f) throw std::runtime_error(data + ": write failed");
    PlotSpec spec{o.plot,
                  "TG study: ARX " + orders.text() + ", commanded velocity -> TG position" +
                      (off_scale.empty() ? "" : " (off scale: " + off_scale + ")"),
                  data,
                  "velocity sine frequency [Hz]",
                  "R²",
                  "",
                  {{2, "fitted model, one-step prediction", false},
                   {3, "fitted model, free-run simulation", false},
                   {4, "ideal integrator b1 = T, free run", false}}};
    spec.log_x = true;
    spec.points = true;
    char range[64];
    const double span = std::pow(10.0, std::ceil(std::log10(std::max(1.0 - lowest, 1e-6))));
    std::snprintf(range, sizeof range, "[%.10g:1]", std::max(0.0, 1.0 - span));
    spec.y_range = range;
    plot_log(spec);
    std::printf("  plot:      %s (data %s)\n", o.plot.c_str(), data.c_str());
  }
}

struct WedgeGridCliOptions {
  experiments::WedgeGridOptions grid;
  std::vector<std::string> gains;
  bool no_published = false;
  // Defaults of the control program's options as everywhere (controller::ControlOptions).
  std::string filter = controller::smoothing_kind_name(controller::ControlOptions{}.smoothing);
  bool no_correction = !controller::ControlOptions{}.velocity_correction;
  std::int64_t seed = -1;
  std::string out_dir = "wedge_grid";
  std::string plot;
  std::string json;
};

// The `ipamacs run` command that reproduces one logged run of the grid.
std::string wedge_rerun_command(const WedgeGridCliOptions& o, const experiments::WedgeGainsSet& g,
                                const std::filesystem::path& dir, const std::string& name) {
  const controller::ControlOptions& c = o.grid.control;
  char freq[160];
  std::snprintf(freq, sizeof freq, " --freq %g --filter %s --samples %zu --cutoff %g%s",
                c.frequency_hz, o.filter.c_str(), c.samples, c.cutoff_hz,
                c.smoothing_across_periods ? " --across-periods" : "");
  return "ipamacs run " + (dir / (name + ".txt")).string() + " --rig " + o.grid.rig_file +
         " --calib " + o.grid.calibration_file + (g.file.empty() ? "" : " --gains " + g.file) +
         freq + (o.no_correction ? " --no-velocity-correction" : "") +
         (c.command_latency_s > 0 ? core::format(" --command-latency %.17g", c.command_latency_s)
                                  : std::string()) +
         (c.sensor_lag_s > 0 ? core::format(" --sensor-lag %.17g", c.sensor_lag_s)
                             : std::string()) +
         (o.seed >= 0 ? " --seed " + std::to_string(o.seed) : "") + " --log-header --log " +
         (dir / g.label / (name + "_rerun.tsv")).string();
}

void run_wedge_grid_cli(WedgeGridCliOptions o) {
  experiments::WedgeGridOptions& grid = o.grid;
  grid.control.smoothing = controller::parse_smoothing_kind(o.filter);
  grid.control.velocity_correction = !o.no_correction;
  if (o.seed >= 0) grid.seed = static_cast<std::uint64_t>(o.seed);
  grid.gains_sets.clear();
  if (!o.no_published) grid.gains_sets.push_back(experiments::published_gains_set());
  for (const std::string& spec : o.gains)
    grid.gains_sets.push_back(experiments::load_gains_set(spec));
  grid.log_metadata =
      metadata_header({{"rig", grid.rig_file}, {"rig_digest", file_digest(grid.rig_file)}});
  grid.validate();
  const std::filesystem::path dir(o.out_dir);
  std::printf(
      "Wedge grid (docs/protocols.md#wedge): %zu forces × %zu velocities on %s, control program at "
      "%g Hz "
      "(%s, %zu samples), %zu gains set(s):\n",
      grid.forces_mn.size(), grid.velocities_mm_s.size(), grid.rig_file.c_str(),
      grid.control.frequency_hz, o.filter.c_str(), grid.control.samples, grid.gains_sets.size());
  for (const auto& g : grid.gains_sets) {
    std::printf("  %-12s %s%s%s\n", g.label.c_str(), g.text().c_str(),
                g.file.empty() ? "" : "  <- ", g.file.c_str());
  }
  std::fflush(stdout);
  const experiments::WedgeGridSummary s =
      experiments::run_wedge_grid(grid, [&](const experiments::WedgeRun& r, int done, int total) {
        const experiments::WedgeMetrics& m = r.metrics;
        std::fprintf(stderr,
                     "  [%2d/%d] %-10s %5g mN %5g mm/s: reach %.2f s, overshoot %.1f %%, "
                     "offset up %+.2f %%, down %+.2f %%%s\n",
                     done, total, grid.gains_sets[r.gains_index].label.c_str(), r.force_mn,
                     r.velocity_mm_s, m.time_to_reach_s, m.overshoot_pct, m.offset_up_pct,
                     m.offset_down_pct, r.summary.aborted ? " (ABORTED)" : "");
      });
  s.write_files(dir.string());
  std::printf("\n%s\n", s.table_markdown().c_str());
  std::printf("%s\n\n", s.report().c_str());
  std::printf("  patterns:  %s/wedge_<F>mN_<v>mm_s.txt (%zu files)\n", o.out_dir.c_str(),
              grid.forces_mn.size() * grid.velocities_mm_s.size());
  std::printf("  logs:      %s/<gains>/wedge_<F>mN_<v>mm_s.tsv; re-run one with\n",
              o.out_dir.c_str());
  const std::string example =
      experiments::wedge_run_name(grid.forces_mn[grid.forces_mn.size() / 2],
                                  grid.velocities_mm_s[grid.velocities_mm_s.size() / 2]);
  for (const auto& g : grid.gains_sets) {
    std::printf("             %s\n", wedge_rerun_command(o, g, dir, example).c_str());
  }
  std::printf("  table:     %s, %s\n", (dir / "wedge_grid.md").c_str(),
              (dir / "wedge_grid.csv").c_str());
  std::printf("  wall time: %.2f s for %zu runs on %d thread(s)\n", s.wall_s, s.runs.size(),
              s.threads);
  if (!o.json.empty()) {
    nlohmann::json j = json_document("experiment_wedge_grid");
    j["rig_file"] = grid.rig_file;
    j["frequency_hz"] = grid.control.frequency_hz;
    nlohmann::json sets = nlohmann::json::array();
    for (const auto& g : grid.gains_sets) sets.push_back({{"label", g.label}, {"gains", g.text()}});
    j["gains_sets"] = sets;
    nlohmann::json runs = nlohmann::json::array();
    for (const experiments::WedgeRun& r : s.runs) {
      const experiments::WedgeMetrics& m = r.metrics;
      runs.push_back({{"gains", grid.gains_sets[r.gains_index].label},
                      {"force_mn", r.force_mn},
                      {"velocity_mm_s", r.velocity_mm_s},
                      {"name", r.name},
                      {"aborted", r.summary.aborted},
                      {"time_to_reach_s", json_number(m.time_to_reach_s)},
                      {"overshoot_pct", json_number(m.overshoot_pct)},
                      {"settling_time_s", json_number(m.settling_time_s)},
                      {"hold_offset_pct", json_number(m.hold_offset_pct)},
                      {"hold_noise_pct", json_number(m.hold_noise_pct)},
                      {"offset_up_pct", json_number(m.offset_up_pct)},
                      {"offset_down_pct", json_number(m.offset_down_pct)}});
    }
    j["runs"] = runs;
    j["wall_s"] = s.wall_s;
    write_json(o.json, j);
    std::printf("  json:      %s\n", o.json.c_str());
  }
  if (!o.plot.empty()) {
    // One panel per reference force (rows) and gains set (columns): the pressing force of
    // every sliding velocity against time, the reference dashed by its own line.
    std::vector<PlotSpec> panels;
    for (std::size_t f = 0; f < grid.forces_mn.size(); ++f) {
      for (std::size_t g = 0; g < grid.gains_sets.size(); ++g) {
        char title[160];
        std::snprintf(title, sizeof title, "F_ref = %g mN, %s (%s)", grid.forces_mn[f],
                      grid.gains_sets[g].label.c_str(), grid.gains_sets[g].text().c_str());
        PlotSpec p{"", title, s.trace_path(dir.string(), g, f), "time [s]", "pressing force [mN]",
                   "", {}};
        for (std::size_t v = 0; v < grid.velocities_mm_s.size(); ++v) {
          char label[48];
          std::snprintf(label, sizeof label, "%g mm/s", grid.velocities_mm_s[v]);
          p.series.push_back({static_cast<int>(v) + 2, label, false});
        }
        p.series.push_back({static_cast<int>(grid.velocities_mm_s.size()) + 2, "reference", false});
        p.key = "top right";
        panels.push_back(p);
      }
    }
    plot_panels(o.plot,
                "Force feedback on the 5° wedge: approach, hold, slide up at +v from 7 s, down "
                "from 9 s (" +
                    o.filter + " smoothing, " +
                    std::to_string(static_cast<int>(grid.control.frequency_hz)) + " Hz)",
                panels, static_cast<int>(grid.gains_sets.size()));
    std::printf("  plot:      %s (data %s/<gains>/trace_<F>mN.tsv)\n", o.plot.c_str(),
                o.out_dir.c_str());
  }
  long aborted = 0;
  for (const auto& r : s.runs) aborted += r.summary.aborted ? 1 : 0;
  if (aborted > 0) {
    throw std::runtime_error(std::to_string(aborted) + " of " + std::to_string(s.runs.size()) +
                             " runs were aborted (see the table)");
  }
}

struct FilterStudyCliOptions {
  experiments::FilterStudyOptions study;
  std::vector<std::string> gains;
  bool no_published = false;
  std::vector<std::string> filters = {"mean", "lowpass"};
  std::size_t samples = controller::ControlOptions{}.samples;
  double cutoff_hz = controller::ControlOptions{}.cutoff_hz;
  bool no_correction = !controller::ControlOptions{}.velocity_correction;
  std::string out_dir = "filter_study";
  std::string plot;
  std::string json;
  // Given on the command line only (CLI11 fills these; the callback moves them to `study`).
  double command_delay_periods = 0.0, amplifier_cutoff_hz = 0.0;
  int amplifier_order = 2;
  bool command_delay_given = false, amplifier_cutoff_given = false, amplifier_order_given = false;
};

void run_filter_study_cli(FilterStudyCliOptions o) {
  experiments::FilterStudyOptions& study = o.study;
  if (o.command_delay_given) study.command_delay_periods = o.command_delay_periods;
  if (o.amplifier_cutoff_given) study.amplifier_cutoff_hz = o.amplifier_cutoff_hz;
  if (o.amplifier_order_given) study.amplifier_order = o.amplifier_order;
  study.velocity_correction = !o.no_correction;
  study.gains_sets.clear();
  if (!o.no_published) study.gains_sets.push_back(experiments::published_gains_set());
  for (const std::string& spec : o.gains)
    study.gains_sets.push_back(experiments::load_gains_set(spec));
  study.cases.clear();
  for (const std::string& f : o.filters) {
    study.cases.push_back(experiments::parse_smoothing_case(f, o.samples, o.cutoff_hz));
  }
  study.validate();
  std::printf(
      "Filter study (docs/control_laws.md#smoothing): force step %g -> %g mN at %g s on the "
      "simulated 5° wedge, %g Hz, "
      "%zu gains set(s) × %zu smoothing case(s), 1 noise-free run + %d noise seeds each\n",
      study.preload_mn, study.reference_mn, study.approach_s, study.frequency_hz,
      study.gains_sets.size(), study.cases.size(), study.seeds);
  std::fflush(stdout);
  const experiments::FilterStudySummary s = experiments::run_filter_study(study);
  s.write_files(o.out_dir, metadata_header({{"rig", study.rig_file},
                                            {"rig_digest", file_digest(study.rig_file)},
                                            {"calibration", study.calibration_file}}));
  std::printf("\n%s\n%s\n%s\n\n", s.table_markdown().c_str(), s.margin_grid_markdown().c_str(),
              s.report().c_str());
  if (!o.json.empty()) {
    auto metrics = [](const tuning::StepMetrics& m) {
      return nlohmann::json{{"rise_time_s", json_number(m.rise_time_s)},
                            {"settling_time_s", json_number(m.settling_time_s)},
                            {"overshoot_pct", json_number(m.overshoot_pct)},
                            {"steady_state_error_mn", json_number(m.steady_state_error)},
                            {"mse", json_number(m.mse)}};
    };
    nlohmann::json j = json_document("experiment_filter_study");
    j["preload_mn"] = study.preload_mn;
    j["reference_mn"] = study.reference_mn;
    j["frequency_hz"] = study.frequency_hz;
    j["seeds"] = study.seeds;
    nlohmann::json cases = nlohmann::json::array();
    for (const experiments::FilterCaseResult& c : s.results) {
      cases.push_back({{"gains", study.gains_sets[c.gains_index].label},
                       {"smoothing", c.smoothing.text()},
                       {"noise_free", metrics(c.clean)},
                       {"noisy", metrics(c.noisy)},
                       {"noise_free_crossings", c.clean_crossings},
                       {"noise_free_late_p2p_mn", c.clean_late_p2p_mn},
                       {"noisy_late_rms_mn", c.noisy_late_rms_mn},
                       {"aborted_runs", c.aborted_runs},
                       {"linear_vs_sim_rms_mn", c.linear_vs_sim_rms_mn}});
    }
    j["cases"] = cases;
    write_json(o.json, j);
    std::printf("  json:      %s\n", o.json.c_str());
  }
  const std::filesystem::path dir(o.out_dir);
  std::printf("  table:     %s, %s\n", (dir / "filter_study.md").c_str(),
              (dir / "filter_study.csv").c_str());
  std::printf("  traces:    %s\n", s.traces_path(o.out_dir).c_str());
  if (!o.plot.empty()) {
    char range[64];
    std::snprintf(range, sizeof range, "[%g:%g]", s.step_time_s - 0.5, s.step_time_s + 4.0);
    PlotSpec clean{
        "",
        "noise-free: simulation (control program on the simulated rig) and the linearised loop",
        s.traces_path(o.out_dir),
        "time [s]",
        "pressing force [mN]",
        "",
        {}};
    PlotSpec noisy{"",         "with sensor noise (seed 1)", s.traces_path(o.out_dir),
                   "time [s]", "pressing force [mN]",        "",
                   {}};
    clean.x_range = noisy.x_range = range;
    clean.key = noisy.key = "bottom right";
    for (std::size_t k = 0; k < s.results.size(); ++k) {
      clean.series.push_back({s.trace_column(k, 0), s.case_label(k), false});
      clean.series.push_back({s.trace_column(k, 2), s.case_label(k) + ", linear model", false});
      noisy.series.push_back({s.trace_column(k, 1), s.case_label(k), false});
    }
    const int ref = s.trace_column(s.results.size(), 0);
    clean.series.push_back({ref, "reference", false});
    noisy.series.push_back({ref, "reference", false});
    plot_panels(o.plot, "Force step with the force smoothing of docs/control_laws.md#smoothing",
                {clean, noisy});
    std::printf("  plot:      %s\n", o.plot.c_str());
  }
}

struct ReproduceCliOptions {
  experiments::ReproduceOptions o;
  bool plot = false;
  std::string json;
};

void run_reproduce_cli(ReproduceCliOptions c) {
  c.o.progress = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };
  std::fprintf(stderr, "experiment reproduce: %s, %d seed(s), %d thread(s)\n", c.o.rig_file.c_str(),
               c.o.seeds, c.o.threads);
  c.o.log_metadata = metadata_header({{"rig", c.o.rig_file},
                                      {"rig_digest", file_digest(c.o.rig_file)},
                                      {"published", c.o.published_file}});
  const experiments::ReproduceReport r = experiments::run_reproduce(c.o);
  r.write_files(c.o.out_dir, c.o.log_metadata);
  std::printf("%s\n", r.markdown().c_str());
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const std::filesystem::path dir(c.o.out_dir);
  std::printf("  report:    %s, %s\n", (dir / "report.md").c_str(), (dir / "report.csv").c_str());
  std::printf("  rig files: %s/<environment>_seed<k>.toml\n", (dir / "rigs").c_str());
  std::printf("  wall time: %.1f s\n", r.wall_s);
  if (!c.json.empty()) {
    nlohmann::json j = json_document("experiment_reproduce");
    j["rig_file"] = r.rig_file;
    j["published_file"] = r.published_file;
    j["seeds"] = r.seeds;
    j["wall_s"] = r.wall_s;
    j["warnings"] = r.warnings;
    nlohmann::json metrics = nlohmann::json::array();
    for (const experiments::MetricResult& m : r.results) {
      nlohmann::json values = nlohmann::json::array();
      for (double v : m.values) values.push_back(json_number(v));
      metrics.push_back(
          {{"id", m.def.id},
           {"protocol", m.def.protocol},
           {"definition", m.def.definition},
           {"values", values},
           {"mean", json_number(m.mean)},
           {"min", json_number(m.min)},
           {"max", json_number(m.max)},
           {"published",
            m.published ? nlohmann::json{m.published->low, m.published->high} : nlohmann::json()},
           {"verdict", m.verdict}});
    }
    j["metrics"] = metrics;
    write_json(c.json, j);
    std::printf("  json:      %s\n", c.json.c_str());
  }
  if (c.plot) {
    const std::string data = (dir / "wedge.tsv").string();
    PlotSpec reach{"",
                   "time to reach the reference",
                   data,
                   "reference force [mN]",
                   "time to reach [s]",
                   "",
                   {{2, "published", false},
                    {3, "simulated (mean)", false},
                    {4, "simulated (min)", false},
                    {5, "simulated (max)", false}}};
    PlotSpec off{"",
                 "offset while sliding at 5 mm/s (larger |offset| of the two directions)",
                 data,
                 "reference force [mN]",
                 "offset [% of F_ref]",
                 "",
                 {{6, "published", false},
                  {7, "simulated (mean)", false},
                  {8, "simulated (min)", false},
                  {9, "simulated (max)", false}}};
    reach.log_x = off.log_x = true;
    reach.points = off.points = true;
    const std::string png = (dir / "wedge.png").string();
    plot_panels(png, "Force feedback on the wedge: published vs simulated (" + c.o.rig_file + ")",
                {reach, off}, 2);
    std::printf("  plot:      %s\n", png.c_str());
  }
}

}  // namespace

void run_tracking_cli(const experiments::TrackingStudyOptions& o, const std::string& json) {
  const experiments::TrackingStudyResult r = experiments::run_tracking_study(o);
  if (!json.empty()) {
    nlohmann::json j = json_document("experiment_tracking");
    j["rig_file"] = o.rig_file;
    j["acceleration_mm_s2"] = o.acceleration_mm_s2;
    nlohmann::json cases = nlohmann::json::array();
    for (const experiments::TrackingCase& c : r.cases) {
      cases.push_back({{"case", c.name},
                       {"rate_hz", c.rate_hz},
                       {"law", c.published ? "published increments" : "absolute trajectory"},
                       {"velocity_correction", c.correction},
                       {"r2", json_number(c.r2)},
                       {"r2_profile", json_number(c.r2_profile)},
                       {"following_rms_mm", json_number(c.following_rms_mm)},
                       {"uncorrectable_periods", c.uncorrectable}});
    }
    j["cases"] = cases;
    write_json(json, j);
  }
  std::printf(
      "R² of X against the ideal trajectory (docs/protocols.md#r2; the ideal at each reading's "
      "encoder "
      "latch, LogRow::read_time_s), %s%s\n",
      o.rig_file.c_str(),
      o.acceleration_mm_s2 > 0
          ? (", [stage] acceleration_mm_s2 = " + std::to_string(o.acceleration_mm_s2)).c_str()
          : "");
  std::printf("%s", r.table().c_str());
  std::printf("\ntargets (issue 14%s):\n%s", o.acceleration_mm_s2 > 0 ? ", slow card profile" : "",
              r.verdict(o.acceleration_mm_s2).c_str());
}

void add_experiment(CLI::App& app) {
  auto* exp = app.add_subcommand("experiment", "Run a published experiment on the simulated rig");
  exp->require_subcommand(1);

  auto o = std::make_shared<TgStudyCliOptions>();
  o->study.rig_file = default_rig_file();
  o->study.calibration_file = default_calibration_file();
  auto* tg = exp->add_subcommand(
      "tg-study",
      "Trajectory-generator study (docs/protocols.md#arx): the control program commands velocity "
      "sines\n"
      "to the motion card; per frequency the commanded velocity and the TG's commanded\n"
      "position are logged at every command instant, an ARX model is fitted, and R² of the\n"
      "one-step prediction and of the free-run simulation is reported (table, plot).\n"
      "Example: ipamacs experiment tg-study --out-dir out/tg --plot out/tg/r2.png");
  tg->add_option("--rig", o->study.rig_file, "Rig description file (simulated backend)")
      ->capture_default_str();
  tg->add_option(
        "--calib", o->study.calibration_file,
        "Calibration-coefficient file of the force channels (docs/file_formats.md#calibration)")
      ->capture_default_str();
  tg->add_option("--freqs", o->study.frequencies_hz, "Velocity-sine frequencies [Hz]")
      ->delimiter(',')
      ->capture_default_str();
  tg->add_option("--amplitude", o->study.amplitude_mm_s, "Velocity amplitude A [mm/s]")
      ->capture_default_str();
  tg->add_option("--duration", o->study.duration_s, "Duration of each sine [s]")
      ->capture_default_str();
  tg->add_option("--freq", o->study.command_hz,
                 "Operation frequency of the control program [Hz] (published: 50)")
      ->capture_default_str();
  tg->add_option("--axis", o->axis, "Axis: x, y or z")
      ->transform(axis_name())
      ->capture_default_str();
  tg->add_flag("--velocity-correction", o->study.velocity_correction,
               "Command type-II corrected velocities (docs/control_laws.md#velocity-correction) "
               "instead of the sine itself");
  tg->add_option("--na", o->study.orders.na, "Order of A")->capture_default_str();
  tg->add_option("--nb", o->study.orders.nb, "Order of B")->capture_default_str();
  tg->add_option("--nk", o->study.orders.nk, "Input delay [samples]")->capture_default_str();
  tg->add_option("--json", o->json,
                 "Write the ARX model per frequency as JSON (docs/file_formats.md#json)");
  tg->add_option("--out-dir", o->out_dir, "Directory for the logs, patterns and tables")
      ->capture_default_str();
  tg->add_option("--plot", o->plot, "Plot R² vs frequency (PNG, log x axis; needs gnuplot)");
  tg->callback([o]() { run_tg_study(*o); });

  auto w = std::make_shared<WedgeGridCliOptions>();
  w->grid.rig_file = data_file("data/rig/wedge.toml");
  w->grid.calibration_file = default_calibration_file();
  auto* wg = exp->add_subcommand(
      "wedge-grid",
      "Force-feedback robustness grid (docs/protocols.md#wedge): reference forces × sliding "
      "velocities on\n"
      "the simulated 5° wedge, each run a pattern file (written to --out) run by the control\n"
      "program as `ipamacs run` does; per run the time to reach the reference, the overshoot\n"
      "and the offsets while sliding up and down (table, CSV, figure), per gains set.\n"
      "Example: ipamacs experiment wedge-grid --gains tuned.toml --out out/grid --plot "
      "out/grid/grid.png");
  wg->add_option("--gains", w->gains,
                 "Gains file(s) to compare, FILE or LABEL=FILE (TOML, as `run --gains` reads)");
  wg->add_flag("--no-published", w->no_published, "Leave out the published gains");
  wg->add_option("--json", w->json,
                 "Write every run's metrics as JSON (docs/file_formats.md#json)");
  wg->add_option("--rig", w->grid.rig_file, "Rig description file (the wedge)")
      ->capture_default_str();
  wg->add_option(
        "--calib", w->grid.calibration_file,
        "Calibration-coefficient file of the force channels (docs/file_formats.md#calibration)")
      ->capture_default_str();
  wg->add_option("--freq", w->grid.control.frequency_hz, "Operation frequency [Hz] (published: 50)")
      ->check(in_range(0.1, 10000.0))
      ->capture_default_str();
  wg->add_option("--filter", w->filter, "Force smoothing per period: mean, median or lowpass")
      ->check(CLI::IsMember({"mean", "median", "lowpass"}))
      ->capture_default_str();
  wg->add_option("--samples", w->grid.control.samples,
                 "Use the last N samples of each period (0: all)")
      ->capture_default_str();
  wg->add_flag("--across-periods", w->grid.control.smoothing_across_periods,
               "The --samples window spans period boundaries: the newest N samples (the same N ms "
               "at any rate) instead of the period's own (one per period at 1 kHz)");
  wg->add_option("--cutoff", w->grid.control.cutoff_hz, "Low-pass cut-off [Hz]")
      ->check(positive_number())
      ->capture_default_str();
  wg->add_option("--command-latency", w->grid.control.command_latency_s,
                 "The host's command-latency estimate [s] (run --command-latency)")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  wg->add_option("--sensor-lag", w->grid.control.sensor_lag_s,
                 "The host's estimate of the force path's lag before the DAQ [s] (run "
                 "--sensor-lag)")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  wg->add_flag(
      "--no-velocity-correction", w->no_correction,
      "Send the intended velocities uncorrected (docs/control_laws.md#velocity-correction)");
  wg->add_option("--forces", w->grid.forces_mn, "Reference forces [mN, pressing]")
      ->delimiter(',')
      ->capture_default_str();
  wg->add_option("--velocities", w->grid.velocities_mm_s, "Sliding velocities [mm/s]")
      ->delimiter(',')
      ->capture_default_str();
  wg->add_option("--hold", w->grid.hold_s, "Approach and hold before sliding [s]")
      ->capture_default_str();
  wg->add_option("--slide", w->grid.slide_s, "Duration of each sliding direction [s]")
      ->capture_default_str();
  wg->add_option("--transient", w->grid.transient_s,
                 "Skipped at the start of each sliding phase before averaging the offset [s]")
      ->capture_default_str();
  wg->add_option("--seed", w->seed, "Noise seed of every run (default: the rig file's)")
      ->check(non_negative_number());
  wg->add_option("--threads", w->grid.threads, "Runs in parallel (0: one per core)")
      ->capture_default_str();
  wg->add_option("--out,--out-dir", w->out_dir, "Directory for the patterns, logs and tables")
      ->capture_default_str();
  wg->add_option("--plot", w->plot, "Force traces per reference force and gains set (PNG)");
  wg->callback([w]() { run_wedge_grid_cli(*w); });

  auto ts = std::make_shared<experiments::TrackingStudyOptions>();
  ts->rig_file = default_rig_file();
  ts->calibration_file = default_calibration_file();
  auto* tr = exp->add_subcommand(
      "tracking",
      "Position formulas (docs/control_laws.md#modes, docs/protocols.md#interface-timing, "
      "docs/protocols.md#tracking): R² of X against the ideal trajectory for\n"
      "sine1 = 0.5·sin(3t), sine2 = 0.25·sin(10t), sine3 = 0.1·sin(30t) (10 s each) and the\n"
      "±0.5 mm/s sawtooth (9 s) at each rate, with the default law (absolute trajectory) and\n"
      "the published one (--published-formula), with and without velocity correction; then\n"
      "the issue's targets, met or not.\n"
      "Example: ipamacs experiment tracking --rates 50,200,1000");
  tr->add_option("--rig", ts->rig_file, "Rig description file")->capture_default_str();
  tr->add_option("--calib", ts->calibration_file,
                 "Calibration-coefficient file (docs/file_formats.md#calibration)")
      ->capture_default_str();
  tr->add_option("--acceleration", ts->acceleration_mm_s2,
                 "Override [stage] acceleration_mm_s2 [mm/s²] (0: the rig file's)")
      ->check(non_negative_number());
  tr->add_option("--cases", ts->cases,
                 "sine1, sine2, sine3, sawtooth, sawtooth_abs (the sawtooth as absolute moves)")
      ->delimiter(',')
      ->check(CLI::IsMember({"sine1", "sine2", "sine3", "sawtooth", "sawtooth_abs"}))
      ->capture_default_str();
  tr->add_option("--rates", ts->rates_hz, "Command rates [Hz]")
      ->delimiter(',')
      ->check(in_range(0.1, 10000.0))
      ->capture_default_str();
  tr->add_option("--threads", ts->threads, "Runs in parallel (0: one per core)");
  auto ts_json = std::make_shared<std::string>();
  tr->add_option("--json", *ts_json, "Write every case's R² as JSON (docs/file_formats.md#json)");
  tr->callback([ts, ts_json]() { run_tracking_cli(*ts, *ts_json); });

  auto fs = std::make_shared<FilterStudyCliOptions>();
  fs->study.rig_file = default_rig_file();
  fs->study.calibration_file = default_calibration_file();
  auto* fc = exp->add_subcommand(
      "filter-study",
      "Force smoothing and loop stability (docs/control_laws.md#smoothing): the tuner's force step "
      "on the simulated\n"
      "5° wedge with the same gains and each smoothing (default: the published 10-sample mean\n"
      "and the 10 Hz low-pass), noise-free and noisy; step metrics, oscillation measures and\n"
      "the linearised sampled loop's margins and closed-loop damping per case.\n"
      "Example: ipamacs experiment filter-study --filters mean,lowpass,lowpass:2 --plot fs.png");
  fc->add_option("--gains", fs->gains, "Gains file(s), FILE or LABEL=FILE (besides the published)");
  fc->add_flag("--no-published", fs->no_published, "Leave out the published gains");
  fc->add_option("--filters", fs->filters,
                 "Smoothing cases: mean, median, lowpass (at --cutoff) or lowpass:<Hz>")
      ->delimiter(',')
      ->capture_default_str();
  fc->add_option("--samples", fs->samples, "Use the last N samples of each period (0: all)")
      ->capture_default_str();
  fc->add_option("--cutoff", fs->cutoff_hz, "Cut-off of a plain 'lowpass' [Hz]")
      ->check(positive_number())
      ->capture_default_str();
  fc->add_option("--rig", fs->study.rig_file, "Rig description file (stages, sensor, noise)")
      ->capture_default_str();
  fc->add_option("--calib", fs->study.calibration_file,
                 "Calibration-coefficient file (docs/file_formats.md#calibration)")
      ->capture_default_str();
  fc->add_option("--freq", fs->study.frequency_hz, "Operation frequency [Hz]")
      ->check(in_range(0.1, 10000.0))
      ->capture_default_str();
  fc->add_option("--preload", fs->study.preload_mn, "Force before the step [mN, pressing]")
      ->capture_default_str();
  fc->add_option("--step", fs->study.reference_mn, "Force after the step [mN, pressing]")
      ->capture_default_str();
  fc->add_option("--approach", fs->study.approach_s, "Approach and preload time [s]")
      ->capture_default_str();
  fc->add_option("--duration", fs->study.step_s, "Simulated time after the step [s]")
      ->capture_default_str();
  fc->add_option("--seeds", fs->study.seeds, "Noisy runs per case (seeds 1…N)")
      ->capture_default_str();
  fc->add_option("--threads", fs->study.threads, "Runs in parallel (0: one per core)")
      ->capture_default_str();
  auto* delay = fc->add_option(
      "--command-delay", fs->command_delay_periods,
      "Command latency in periods of the control program, fractions allowed (e.g. 1.5); "
      "replaces the rig's [command_path] latency_s (= N/freq s) in the simulated rig and the "
      "linear model (docs/control_laws.md#loop-plant). Default: the rig's latency");
  delay->check(in_range(0.0, 8.0));
  auto* cutoff = fc->add_option("--amplifier-cutoff", fs->amplifier_cutoff_hz,
                                "Z bridge amplifier low-pass [Hz] (0: none); replaces the rig's "
                                "[sensor.z] amplifier_cutoff_hz");
  cutoff->check(non_negative_number());
  auto* order = fc->add_option("--amplifier-order", fs->amplifier_order,
                               "Z bridge amplifier Butterworth order 1…8; replaces the rig's "
                               "[sensor.z] amplifier_order");
  order->check(in_range(1, 8));
  fc->add_flag(
      "--no-velocity-correction", fs->no_correction,
      "Send the intended velocities uncorrected (docs/control_laws.md#velocity-correction)");
  fc->add_option("--json", fs->json,
                 "Write every case's step metrics as JSON (docs/file_formats.md#json)");
  fc->add_option("--out,--out-dir", fs->out_dir, "Directory for the tables and traces")
      ->capture_default_str();
  fc->add_option("--plot", fs->plot, "Step responses per case, noise-free and noisy (PNG)");
  fc->callback([fs, delay, cutoff, order]() {
    fs->command_delay_given = delay->count() > 0;
    fs->amplifier_cutoff_given = cutoff->count() > 0;
    fs->amplifier_order_given = order->count() > 0;
    run_filter_study_cli(*fs);
  });

  auto rp = std::make_shared<ReproduceCliOptions>();
  rp->o.rig_file = default_rig_file();
  rp->o.calibration_file = default_calibration_file();
  rp->o.data_dir = data_file("data");
  auto* rc = exp->add_subcommand(
      "reproduce",
      "Every published result the toolkit can simulate, on one rig, side by side with the\n"
      "published values (docs/protocols.md#reproduce): each protocol (tracking R², wedge\n"
      "reach times and sliding offsets, the filter study's ringing, camera lag, sensor noise,\n"
      "TG R², the weight calibration's read-back errors) runs through the control program on BASE "
      "with its own environment overlaid\n"
      "(rig files written to OUT/rigs/), over N noise seeds; per metric the mean and\n"
      "[min, max], and, for ids in --published, the verdict: within the range, within\n"
      "tolerance (R²: 1 − R² within ×2; times, offsets: ±25 %), or not.\n"
      "Writes OUT/report.md and OUT/report.csv (and OUT/wedge.png with --plot).\n"
      "Example: ipamacs experiment reproduce --published data/published/thesis_2008.toml "
      "--only tracking,wedge");
  rc->add_option("--rig", rp->o.rig_file, "BASE rig file (each protocol overlays its environment)")
      ->capture_default_str();
  rc->add_option("--calib", rp->o.calibration_file,
                 "Calibration-coefficient file (docs/file_formats.md#calibration)")
      ->capture_default_str();
  rc->add_option("--wedge-calib", rp->o.wedge_calibration,
                 "Calibration of the wedge setup (default: --calib)");
  rc->add_option("--published", rp->o.published_file,
                 "Published values (TOML: metric id = number or [low, high]), e.g. "
                 "data/published/thesis_2008.toml");
  rc->add_option("--out,--out-dir", rp->o.out_dir, "Directory for the report and the rig files")
      ->capture_default_str();
  rc->add_option("--seeds", rp->o.seeds, "Noise seeds 1…N per metric (published: five runs)")
      ->check(in_range(1, 100))
      ->capture_default_str();
  rc->add_option("--only", rp->o.only,
                 "Metric id prefixes to compute, e.g. tracking,wedge.1mN,camera (default: all)")
      ->delimiter(',');
  rc->add_option("--threads", rp->o.threads, "Protocol runs in parallel")
      ->check(positive_number())
      ->capture_default_str();
  rc->add_option("--command-latency", rp->o.command_latency_s,
                 "The host's command-latency estimate [s] for the default position law (run "
                 "--command-latency); on a twin its identified [command_path] latency_s")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  rc->add_flag("--plot", rp->plot, "Also write OUT/wedge.png (gnuplot)");
  rc->add_option("--json", rp->json,
                 "Write every metric as JSON (docs/file_formats.md#json: id, values per seed, "
                 "published range, verdict)");
  rc->callback([rp]() { run_reproduce_cli(*rp); });
}

}  // namespace ipamacs::app
