// ipamacs calibrate: the force-transducer calibration (docs/protocols.md#sensor-calibration) from
// weight and spring logs, written as a calibration-coefficient file
// (docs/file_formats.md#calibration) that `ipamacs run --calib` reads.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/json_out.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "controller/calibration_file.h"
#include "core/number_format.h"
#include "identification/log_table.h"
#include "identification/sensor_calibration.h"

namespace ipamacs::app {
namespace {

using identification::ForceChannel;
using identification::SensorCalibrationResult;

struct CalibrateOptions {
  std::vector<std::string> weights;  ///< MASS=LOG
  std::string spring;
  int order = 2;
  std::string channel = "z";
  std::string base = default_calibration_file();
  std::string l_ofs;           ///< empty: the base file's; "fit": from part 1; else mm
  double max_error_pct = 5.0;  ///< the read-back gate
  bool force = false;
  std::string json;
  double probe_stiffness_mn_per_mm = 0.0;
  double settle_s = 3.0;
  double gravity_m_s2 = 9.81;
  std::string out;
  std::string report;
  std::string plot;
};

// "43mg=run43.tsv", "0.1 g=run.tsv" → mass [mg] and path.
identification::WeightRun parse_weight(const std::string& arg) {
  const std::size_t eq = arg.find('=');
  const std::string usage = "--weight '" + arg +
                            "': expected MASS=LOG with MASS in mg or g, "
                            "e.g. 43mg=run43.tsv";
  if (eq == std::string::npos || eq + 1 >= arg.size()) throw std::invalid_argument(usage);
  std::string mass = arg.substr(0, eq);
  mass.erase(std::remove(mass.begin(), mass.end(), ' '), mass.end());
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(mass.c_str(), &end);
  const std::string unit = end ? std::string(end) : "";
  double scale = 0;
  if (unit == "mg") scale = 1.0;
  if (unit == "g") scale = 1000.0;
  if (end == mass.c_str() || scale == 0 || errno != 0 || !std::isfinite(value) || !(value > 0)) {
    throw std::invalid_argument(usage);
  }
  return {value * scale, identification::load_log_table(arg.substr(eq + 1))};
}

std::string percent_change(double value, double base) {
  if (base == 0) return "";
  return core::format("%+.2f %%", 100.0 * (value / base - 1.0));
}

void write_plot(const CalibrateOptions& o, const SensorCalibrationResult& r) {
  const model::ChannelCalibration& c = r.calibration;
  // Measured points: k per lever arm; U/F as the mean over the weights at each lever arm.
  struct Arm {
    double y, k = NAN, uf_sum = 0;
    int uf_n = 0;
  };
  std::vector<Arm> arms;
  auto arm_at = [&](double y) -> Arm& {
    for (Arm& a : arms) {
      if (std::fabs(a.y - y) < 0.01) return a;
    }
    arms.push_back({y});
    return arms.back();
  };
  for (const auto& s : r.spring) arm_at(s.lever_arm_mm).k = s.k_v_per_mm;
  for (const auto& p : r.points) {
    Arm& a = arm_at(p.lever_arm_mm);
    a.uf_sum += p.volts_per_mn;
    ++a.uf_n;
  }
  double lo = arms[0].y, hi = arms[0].y;
  for (const Arm& a : arms) {
    lo = std::min(lo, a.y);
    hi = std::max(hi, a.y);
  }
  lo -= 1.0;
  hi += 1.0;
  struct Row {
    double y;
    const Arm* arm;
  };
  std::vector<Row> rows;
  for (int k = 0; k <= 80; ++k) rows.push_back({lo + (hi - lo) * k / 80.0, nullptr});
  for (const Arm& a : arms) rows.push_back({a.y, &a});
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.y < b.y; });
  const std::string data = o.plot + ".tsv";
  std::ofstream f(data);
  if (!f) throw std::runtime_error(data + ": cannot open for writing");
  f.precision(9);
  f << "# lever_arm_mm\tk_u_fit_v_per_mm\tk_u_measured_v_per_mm\tu_per_f_fit_v_per_mn\t"
       "u_per_f_measured_v_per_mn\n";
  for (const Row& row : rows) {
    f << row.y << '\t' << r.spring_constant(row.y) << '\t';
    if (row.arm && std::isfinite(row.arm->k)) f << row.arm->k;
    f << '\t' << c.volts_per_mn(row.y) << '\t';
    if (row.arm && row.arm->uf_n > 0) f << row.arm->uf_sum / row.arm->uf_n;
    f << '\n';
  }
  f.close();
  if (!f) throw std::runtime_error(data + ": write failed");
  plot_log({o.plot,
            std::string("calibration, channel ") + o.channel + ": k_U and U/F vs lever arm",
            data,
            "lever arm y [mm]",
            "k_U [V/mm]",
            "U/F [V/mN]",
            {{2, "k_U, fitted polynomial (order " + std::to_string(r.order) + ")", false},
             {3, "k_U measured per lever arm", false, true},
             {4, "U/F fitted line", true},
             {5, "U/F measured, mean over the weights", true, true}}});
}

void run_calibrate(const CalibrateOptions& o) {
  {
    std::vector<NamedPath> in = {{"--base", "base calibration file", o.base},
                                 {"--spring", "spring log", o.spring}};
    for (const std::string& w : o.weights) {
      const std::size_t eq = w.find('=');
      if (eq != std::string::npos) in.push_back({"--weight", "weight log", w.substr(eq + 1)});
    }
    check_outputs({{"--out", "calibration file", o.out},
                   {"--report", "report", o.report},
                   {"--plot", "plot", o.plot},
                   {"--json", "JSON", o.json},
                   {"--plot", "plot data", o.plot.empty() ? "" : o.plot + ".tsv"}},
                  in);
  }
  if (o.order < 0 || o.order > 2) {
    throw std::invalid_argument(
        "--order must be 0, 1 or 2: the calibration file (docs/file_formats.md#calibration) "
        "holds a spring-constant polynomial of order 2 at most");
  }
  const ForceChannel channel = o.channel == "x" ? ForceChannel::kX : ForceChannel::kZ;
  const controller::CalibrationFile base = controller::load_calibration_file(o.base);
  const std::optional<controller::ChannelCoefficients>& base_same =
      channel == ForceChannel::kX ? base.x : base.z;
  const std::optional<controller::ChannelCoefficients>& base_other =
      channel == ForceChannel::kX ? base.z : base.x;

  identification::SensorCalibrationOptions opt;
  opt.channel = channel;
  opt.order = o.order;
  opt.gravity_m_s2 = o.gravity_m_s2;
  opt.settle_s = o.settle_s;
  opt.probe_stiffness_mn_per_mm = o.probe_stiffness_mn_per_mm;
  std::string l_ofs_source;
  if (o.l_ofs == "fit") {
    opt.l_ofs_mm.reset();
    l_ofs_source = "from part 1 (U/F = 0 at the support)";
  } else if (!o.l_ofs.empty()) {
    char* end = nullptr;
    opt.l_ofs_mm = std::strtod(o.l_ofs.c_str(), &end);
    if (end == o.l_ofs.c_str() || *end != '\0' || !std::isfinite(*opt.l_ofs_mm)) {
      throw std::invalid_argument("--l-ofs '" + o.l_ofs + "': expected a number [mm] or 'fit'");
    }
    l_ofs_source = "given (--l-ofs)";
  } else if (base_same) {
    opt.l_ofs_mm = base_same->l_ofs_mm;
    l_ofs_source = "from the base file " + o.base;
  } else {
    throw std::invalid_argument(o.base + " has no " + o.channel +
                                "-koef entry to take l_ofs from: give --l-ofs MM or --l-ofs fit");
  }

  std::vector<identification::WeightRun> weights;
  for (const std::string& w : o.weights) weights.push_back(parse_weight(w));
  const identification::LogTable spring = identification::load_log_table(o.spring);
  const SensorCalibrationResult r = identification::calibrate_sensor(weights, spring, opt);
  const model::ChannelCalibration& c = r.calibration;

  // The file: the fitted channel (reserved terms and crosstalk kept from the base), the
  // other channel copied from the base.
  controller::CalibrationFile file;
  file.source = o.out;
  controller::ChannelCoefficients fitted = base_same.value_or(controller::ChannelCoefficients{});
  const double base_crosstalk = fitted.crosstalk;  // not measured here: kept from the base
  static_cast<core::ChannelCalibration&>(fitted) = c;
  fitted.crosstalk = base_crosstalk;
  fitted.line = fitted.column = 0;
  (channel == ForceChannel::kX ? file.x : file.z) = fitted;
  (channel == ForceChannel::kX ? file.z : file.x) = base_other;
  std::string masses;
  for (const auto& w : weights) {
    masses += core::format("%s%g mg", masses.empty() ? "" : ", ", w.mass_mg);
  }
  const std::string eval =
      core::format("largest evaluation error %.3f %%", 100.0 * r.max_relative_error());
  std::string comment =
      "Force-transducer calibration written by 'ipamacs calibrate' "
      "(docs/protocols.md#sensor-calibration).\n";
  comment += o.channel + "-koef fitted from the weights " + masses +
             " (F = m*g, g = " + core::format("%g", o.gravity_m_s2) +
             " m/s^2) and the spring log " + o.spring + "; " + eval + ".\n";
  comment += "l_ofs " + l_ofs_source + "; crosstalk and the reserved terms kept from the base.\n";
  if (base_other) {
    comment += std::string(channel == ForceChannel::kX ? "z" : "x") +
               "-koef copied unchanged from " + o.base + ".\n";
  }
  comment += "Format and meaning of the coefficients: data/calibration/reference.calib.";
  const std::string text =
      metadata_header({{"spring_log", o.spring}, {"channel", o.channel}, {"base", o.base}}) +
      controller::format_calibration_file(file, comment);
  controller::parse_calibration_file(text, o.out);  // reads back, or throws before writing

  // Report on stdout.
  std::printf("calibrate: channel %s from %zu weight log%s (%s) and %s; F = m·g, g = %g m/s²\n",
              o.channel.c_str(), weights.size(), weights.size() == 1 ? "" : "s", masses.c_str(),
              o.spring.c_str(), o.gravity_m_s2);
  std::size_t loaded = 0, unloaded = 0, deflection = 0;
  for (const auto& w : r.windows) {
    loaded += w.role == identification::WindowRole::kLoaded;
    unloaded += w.role == identification::WindowRole::kUnloaded;
    deflection += w.role == identification::WindowRole::kDeflection;
  }
  std::printf(
      "  windows:    %zu loaded holds (settle %g s), %zu unloaded for the tare, %zu "
      "deflection holds at %zu lever arms\n",
      loaded, o.settle_s, unloaded, deflection, r.spring.size());
  std::printf("  part 1:     U/F = %.6g·y + %.6g V/mN (R² %.5f); U/F = 0 at Y = %.4g mm\n",
              c.slope_v_per_mn_mm, c.offset_v_per_mn, r.voltage_per_force.r_squared,
              -r.l_ofs_fit_mm);
  std::printf("  part 2:     k_U(y) = %.6g·y² %s %.6g·y %s %.6g V/mm (order %d%s)\n", c.a2,
              c.a1 < 0 ? "−" : "+", std::fabs(c.a1), c.a0 < 0 ? "−" : "+", std::fabs(c.a0), o.order,
              o.probe_stiffness_mn_per_mm > 0 ? ", probe compliance corrected" : "");
  std::printf("  lever arm:  y = |l_ofs| + Y, l_ofs = %.6g mm %s\n", c.l_ofs_mm,
              l_ofs_source.c_str());
  std::printf("  %-12s %14s %14s %10s\n", "coefficient", "fitted", "base", "change");
  auto row = [&](const char* name, double v, std::optional<double> b) {
    const std::string base_text = b ? core::format("%.6g", *b) : "–";
    std::printf("  %-12s %14.6g %14s %10s\n", name, v, base_text.c_str(),
                b ? percent_change(v, *b).c_str() : "");
  };
  auto base_value = [&](double core::ChannelCalibration::*m) -> std::optional<double> {
    if (!base_same) return std::nullopt;
    return (*base_same).*m;
  };
  row("a (a2)", c.a2, base_value(&core::ChannelCalibration::a2));
  row("b (a1)", c.a1, base_value(&core::ChannelCalibration::a1));
  row("c (a0)", c.a0, base_value(&core::ChannelCalibration::a0));
  row("l_ofs", c.l_ofs_mm, base_value(&core::ChannelCalibration::l_ofs_mm));
  row("slope", c.slope_v_per_mn_mm, base_value(&core::ChannelCalibration::slope_v_per_mn_mm));
  row("offset", c.offset_v_per_mn, base_value(&core::ChannelCalibration::offset_v_per_mn));
  std::printf("  k_F at the lever arms [mN/mm]:");
  for (const auto& s : r.spring) {
    std::printf(" %.4g (Y %.3g)", c.stiffness_mn_per_mm(s.lever_arm_mm), s.y_stage_mm);
  }
  std::printf("\n  evaluation (weights read back with the fitted U/F):\n");
  std::printf("    %10s %10s %10s %9s %9s\n", "mass [mg]", "m·g [mN]", "mean [mN]", "error",
              "SD [mN]");
  for (const auto& e : r.evaluation) {
    std::printf("    %10g %10.5f %10.5f %+8.3f%% %9.5f\n", e.mass_mg, e.force_true_mn, e.mean_mn,
                100.0 * e.relative_error, e.sd_mn);
  }
  for (const std::string& n : r.notes) std::printf("  note:       %s\n", n.c_str());

  // The gate (identification/fit_gates.h): a calibration that reads its own weights back
  // wrong is not written (a weight mislabelled, a hold misfound), unless --force.
  std::vector<std::string> refused;
  for (const auto& e : r.evaluation) {
    if (std::fabs(e.relative_error) > 0.01 * o.max_error_pct) {
      refused.push_back(core::format(
          "the %g mg weight reads back %+.2f %% off m·g, more than --max-error %g %%: is it "
          "labelled right, and are its holds found (--settle)?",
          e.mass_mg, 100.0 * e.relative_error, o.max_error_pct));
    }
  }
  enforce_gates(refused, o.force, "weight(s) read back off");

  // Outputs, the calibration file last: nothing is written unless everything succeeded.
  if (!o.plot.empty()) write_plot(o, r);
  if (!o.report.empty()) write_text_atomically(o.report, r.report());
  write_text_atomically(o.out, text);
  if (!o.json.empty()) {
    nlohmann::json j = json_document("calibrate");
    j["channel"] = o.channel;
    j["out"] = o.out;
    j["spring_log"] = o.spring;
    j["gravity_m_s2"] = o.gravity_m_s2;
    j["coefficients"] = {{"a2", c.a2},
                         {"a1", c.a1},
                         {"a0", c.a0},
                         {"l_ofs_mm", c.l_ofs_mm},
                         {"slope_v_per_mn_mm", c.slope_v_per_mn_mm},
                         {"offset_v_per_mn", c.offset_v_per_mn}};
    nlohmann::json evaluation = nlohmann::json::array();
    for (const auto& e : r.evaluation) {
      evaluation.push_back({{"mass_mg", e.mass_mg},
                            {"force_true_mn", e.force_true_mn},
                            {"mean_mn", e.mean_mn},
                            {"relative_error", e.relative_error},
                            {"sd_mn", e.sd_mn}});
    }
    j["evaluation"] = evaluation;
    j["findings"] = refused;
    j["forced"] = !refused.empty();
    write_json(o.json, j);
    std::printf("  json:       %s\n", o.json.c_str());
  }
  const std::string other = channel == ForceChannel::kX ? "z" : "x";
  std::printf("  wrote:      %s (%s-koef fitted; %s)\n", o.out.c_str(), o.channel.c_str(),
              base_other ? (other + "-koef copied from the base").c_str()
                         : "the base has no other channel");
  if (!o.report.empty()) std::printf("  report:     %s\n", o.report.c_str());
  if (!o.plot.empty())
    std::printf("  plot:       %s (data %s.tsv)\n", o.plot.c_str(), o.plot.c_str());
}

}  // namespace

void add_calibrate(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate",
      "Calibrate a force-sensor channel (docs/protocols.md#sensor-calibration) from logged runs "
      "and write the\n"
      "calibration-coefficient file (docs/file_formats.md#calibration) that 'ipamacs run --calib' "
      "reads.\n"
      "\n"
      "Logs are 9-column 'ipamacs run' logs (docs/file_formats.md#log; best with --log-header):\n"
      "  weight logs: the Z stage lifts a known weight on a wire and holds it at each\n"
      "    lever arm (Y), putting it down in between (docs/protocols.md#calibration-runs), one log "
      "per weight:\n"
      "      ipamacs run data/patterns/calibration_weight.txt --rig W43.toml --log w43.tsv "
      "--log-header\n"
      "    where W43.toml is '[rig] base = \"<repo>/data/rig/weight.toml\"' plus\n"
      "    '[environment] weight_mass_mg = 43';\n"
      "  spring log: at each lever arm Z presses the plate onto a rigid probe in steps and\n"
      "    holds each deflection (the first hold just touching), e.g.\n"
      "      ipamacs run data/patterns/calibration_spring.txt --rig data/rig/probe.toml "
      "--log spring.tsv --log-header\n"
      "Holds are found from the logged Y and Z positions; each is averaged after the\n"
      "ringing has died out (a weight hold after --settle s), and the weight holds are\n"
      "tared with the unloaded holds around them. Part 1 fits U/F = slope·y + offset over\n"
      "all weights and lever arms y = |l_ofs| + Y; part 2 averages the voltage per\n"
      "deflection step at each lever arm and fits k_U(y) = a·y² + b·y + c. The weights are\n"
      "read back for the evaluation table. The other channel's entry is copied from --base.\n"
      "Example: ipamacs calibrate --weight 43mg=w43.tsv --weight 100mg=w100.tsv "
      "--spring spring.tsv --out sensor.calib");
  cmd->add_option("--weight", o->weights,
                  "MASS=LOG: a weight log and its mass with unit (43mg=w43.tsv, 0.1g=w100.tsv); "
                  "repeat per weight")
      ->required();
  cmd->add_option("--spring", o->spring, "Spring-constant log (deflection holds on the probe)")
      ->required();
  cmd->add_option("--out", o->out, "Calibration file to write (docs/file_formats.md#calibration)")
      ->required();
  cmd->add_option("--channel", o->channel, "Force channel calibrated: z (normal) or x (lateral)")
      ->check(CLI::IsMember({"x", "z"}))
      ->capture_default_str();
  cmd->add_option("--order", o->order, "Order of the spring-constant polynomial (0…2)")
      ->capture_default_str();
  cmd->add_option("--base", o->base,
                  "Calibration file the other channel (and l_ofs, crosstalk) are taken from")
      ->capture_default_str();
  cmd->add_option("--l-ofs", o->l_ofs,
                  "Support offset l_ofs [mm] of y = |l_ofs| + Y, or 'fit' for "
                  "docs/protocols.md#sensor-calibration's zero "
                  "of U/F (then offset = 0); default: the base file's (l_ofs cannot be told "
                  "apart from the offsets by the logs)");
  cmd->add_option("--probe-stiffness", o->probe_stiffness_mn_per_mm,
                  "Stiffness of the probe [mN/mm] to correct the spring constant for; 0: rigid")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--settle", o->settle_s,
                  "Seconds skipped after each pick-up before averaging "
                  "(docs/protocols.md#calibration-runs waits 3 s)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--gravity", o->gravity_m_s2, "g [m/s²] for the weights' force m·g")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--max-error", o->max_error_pct,
                  "Refuse the calibration when a weight reads back further than this off m·g [%]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_flag("--force", o->force, "Write the calibration although a weight reads back off");
  cmd->add_option("--json", o->json,
                  "Write the coefficients and the read-back table as JSON "
                  "(docs/file_formats.md#json)");
  cmd->add_option("--report", o->report, "Write the full report (Markdown: tables, windows)");
  cmd->add_option("--plot", o->plot, "Draw k_U and U/F against the lever arm (PNG, gnuplot)");
  cmd->callback([o]() { run_calibrate(*o); });
}

}  // namespace ipamacs::app
