// ipamacs experiment …: the published experiments on the simulated rig (SPEC §8.1, §10).
//   experiment tg-study   the trajectory-generator ARX study of SPEC §8.1
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/plot.h"
#include "experiments/tg_study.h"

namespace ipamacs::app {
namespace {

struct TgStudyCliOptions {
  experiments::TgStudyOptions study;
  std::string axis = "x";
  std::string out_dir = "tg_study";
  std::string plot;
};

// Files of one frequency: <base>.tsv (the log) and <base>.txt (the pattern that ran).
std::string file_base(double frequency_hz) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "tg_sine_%gHz", frequency_hz);
  return buf;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path.string() + ": cannot open for writing");
  f << text;
  f.close();
  if (!f) throw std::runtime_error(path.string() + ": write failed");
}

void run_tg_study(TgStudyCliOptions o) {
  o.study.axis = o.axis == "x" ? 0 : o.axis == "y" ? 1 : 2;
  o.study.validate();
  const std::filesystem::path dir(o.out_dir);
  const identification::ArxOrders& orders = o.study.orders;
  std::printf(
      "TG study (SPEC §8.1): velocity sines A·sin(2πft), A = %g mm/s, %g s each, on "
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
  for (const experiments::TgLog& log : s.logs) {
    const std::string base = file_base(log.frequency_hz);
    log.write_tsv((dir / (base + ".tsv")).string());
    write_text(dir / (base + ".txt"), experiments::tg_sine_pattern(o.study, log.frequency_hz));
  }
  write_text(dir / "tg_study.md", s.table_markdown());
  write_text(dir / "tg_study.csv", s.table_csv());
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

}  // namespace

void add_experiment(CLI::App& app) {
  auto* exp = app.add_subcommand("experiment", "Run a published experiment on the simulated rig");
  exp->require_subcommand(1);

  auto o = std::make_shared<TgStudyCliOptions>();
  o->study.rig_file = IPAMACS_DEFAULT_RIG;
  o->study.calibration_file = IPAMACS_DEFAULT_CALIB;
  auto* tg = exp->add_subcommand(
      "tg-study",
      "Trajectory-generator study (SPEC §8.1): the control program commands velocity sines\n"
      "to the motion card; per frequency the commanded velocity and the TG's commanded\n"
      "position are logged at every command instant, an ARX model is fitted, and R² of the\n"
      "one-step prediction and of the free-run simulation is reported (table, plot).\n"
      "Example: ipamacs experiment tg-study --out-dir out/tg --plot out/tg/r2.png");
  tg->add_option("--rig", o->study.rig_file, "Rig description file (simulated backend)")
      ->capture_default_str();
  tg->add_option("--calib", o->study.calibration_file,
                 "Calibration-coefficient file of the force channels (SPEC §7.2)")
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
      ->check(CLI::IsMember({"x", "y", "z"}))
      ->capture_default_str();
  tg->add_flag("--velocity-correction", o->study.velocity_correction,
               "Command type-II corrected velocities (SPEC §6.5) instead of the sine itself");
  tg->add_option("--na", o->study.orders.na, "Order of A")->capture_default_str();
  tg->add_option("--nb", o->study.orders.nb, "Order of B")->capture_default_str();
  tg->add_option("--nk", o->study.orders.nk, "Input delay [samples]")->capture_default_str();
  tg->add_option("--out-dir", o->out_dir, "Directory for the logs, patterns and tables")
      ->capture_default_str();
  tg->add_option("--plot", o->plot, "Plot R² vs frequency (PNG, log x axis; needs gnuplot)");
  tg->callback([o]() { run_tg_study(*o); });
}

}  // namespace ipamacs::app
