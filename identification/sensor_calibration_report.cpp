#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "identification/calibration_format.h"
#include "identification/sensor_calibration.h"

// SensorCalibrationResult::report(): the calibration written out as Markdown.
namespace ipamacs::identification {
namespace {

using calibration_format::fmt;
using calibration_format::num;

const char* role_name(WindowRole r) {
  switch (r) {
    case WindowRole::kLoaded:
      return "loaded";
    case WindowRole::kUnloaded:
      return "unloaded";
    case WindowRole::kDeflection:
      return "deflection";
  }
  return "?";
}

std::string pct(double rel) { return fmt("%+.3f %%", 100.0 * rel); }

// " + 0.1·y" / " − 0.1·y": a signed term of a written-out polynomial.
std::string term(double v, const char* tail) {
  return std::string(v < 0 ? " − " : " + ") + num(std::fabs(v)) + tail;
}

}  // namespace

std::string SensorCalibrationResult::report() const {
  const model::ChannelCalibration& c = calibration;
  const double slope = c.slope_v_per_mn_mm, offset = c.offset_v_per_mn;
  std::string s;
  s += std::string("# Force-sensor calibration, channel ") + force_channel_name(channel) + "\n\n";
  std::string masses;
  for (const WeightEvaluation& e : evaluation) {
    masses += (masses.empty() ? "" : ", ") + num(e.mass_mg);
  }
  std::size_t steps = 0;
  for (const SpringSeries& sp : spring) steps += sp.step_v_per_mm.size();
  s += "Calibrated from " + std::to_string(evaluation.size()) + " weight log" +
       (evaluation.size() == 1 ? "" : "s") + " (" + masses + " mg; " +
       std::to_string(points.size()) + " loaded holds; F = m·g with g = " + num(gravity_m_s2) +
       " m/s²) and the spring log " + spring_log + " (" + std::to_string(spring.size()) +
       " lever arms, " + std::to_string(steps) + " deflection steps). U/F = " + num(slope) + "·y" +
       term(offset, "") + " V/mN (R² " + fmt("%.5f", voltage_per_force.r_squared) +
       "); k_U(y) = " + num(c.a2) + "·y²" + term(c.a1, "·y") + term(c.a0, "") + " V/mm (order " +
       std::to_string(order) + "), y = |l_ofs| + Y. l_ofs = " + num(c.l_ofs_mm) + " mm" +
       (l_ofs_from_fit ? " from part 1" : " (given)") +
       "; part 1 puts U/F = 0 at Y = " + fmt("%.4g", -l_ofs_fit_mm) +
       " mm (docs/protocols.md#sensor-calibration support offset: l_ofs = " +
       fmt("%.4g", l_ofs_fit_mm) +
       " mm with offset 0; L_offset = −offset/slope = " + fmt("%.4g", l_offset_mm) +
       " mm in y). Both forms give the same U/F and k_F at every Y. Largest evaluation "
       "error " +
       fmt("%.3f", 100.0 * max_relative_error()) + " %.\n\n";

  s += "## Coefficients\n\n| coefficient | value | standard error | unit |\n|---|---|---|---|\n";
  const char* names[] = {"a0 (c)", "a1 (b)", "a2 (a)", "a3", "a4", "a5", "a6"};
  const char* units[] = {"V/mm", "V/mm²", "V/mm³", "V/mm⁴", "V/mm⁵", "V/mm⁶", "V/mm⁷"};
  for (std::size_t k = spring_constant.coefficients.size(); k-- > 0;) {
    s += std::string("| ") + names[k] + " | " + num(spring_constant.coefficients[k]) + " | " +
         (spring_constant.points > spring_constant.coefficients.size()
              ? num(spring_constant.standard_errors[k])
              : std::string("– (no residual dof)")) +
         " | " + units[k] + " |\n";
  }
  s += "| l_ofs | " + num(c.l_ofs_mm) + " | " + (l_ofs_from_fit ? "from part 1" : "given") +
       " | mm |\n";
  s += "| slope | " + num(slope) + " | " + num(voltage_per_force.standard_errors[1]) +
       " | V/(mN·mm) |\n";
  s += "| offset | " + num(offset) + " | " +
       (l_ofs_from_fit ? std::string("0 by construction")
                       : num(voltage_per_force.standard_errors[0])) +
       " | V/mN |\n\n";

  s += "## Part 1: voltage per force, U/F = slope·y + offset\n\n";
  s += "| weight [mg] | F [mN] | Y [mm] | y [mm] | U₀ (tare) [V] | U − U₀ [V] | U/F [V/mN] | "
       "fit [V/mN] | residual |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const ForcePoint& p : points) {
    const double fit = slope * p.lever_arm_mm + offset;
    s += "| " + num(evaluation[p.weight].mass_mg) + " | " + fmt("%.5f", p.force_mn) + " | " +
         fmt("%.4f", p.y_stage_mm) + " | " + fmt("%.4f", p.lever_arm_mm) + " | " +
         fmt("%.6f", p.tare_volts) + " | " + fmt("%.6f", p.volts) + " | " +
         fmt("%.6f", p.volts_per_mn) + " | " + fmt("%.6f", fit) + " | " +
         pct(p.volts_per_mn / fit - 1.0) + " |\n";
  }
  s += "\n## Part 2: spring constant k_U (voltage per deflection)\n\n";
  if (probe_stiffness_mn_per_mm > 0) {
    s += "Corrected for a probe of stiffness " + num(probe_stiffness_mn_per_mm) +
         " mN/mm in series with the beam.\n\n";
  }
  s += "| Y [mm] | y [mm] | deflections d [mm] | k per step [V/mm] | k measured [V/mm] | ± | "
       "k used [V/mm] | fit [V/mm] | k_F fit [mN/mm] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const SpringSeries& sp : spring) {
    std::string ds, qs;
    for (double d : sp.d_mm) ds += (ds.empty() ? "" : ", ") + fmt("%.4f", d);
    for (double q : sp.step_v_per_mm) qs += (qs.empty() ? "" : ", ") + fmt("%.5f", q);
    s += "| " + fmt("%.4f", sp.y_stage_mm) + " | " + fmt("%.4f", sp.lever_arm_mm) + " | " + ds +
         " | " + qs + " | " + fmt("%.5f", sp.k_measured_v_per_mm) + " | " +
         fmt("%.2g", sp.k_se_v_per_mm) + " | " + fmt("%.5f", sp.k_v_per_mm) + " | " +
         fmt("%.5f", sp.k_fitted_v_per_mm) + " | " +
         fmt("%.4f", sp.k_fitted_v_per_mm / (slope * sp.lever_arm_mm + offset)) + " |\n";
  }
  s += "\n## Evaluation: the weights read back with the fitted U/F\n\n";
  std::vector<double> arm_ys;
  for (const WeightEvaluation& e : evaluation) {
    for (double y : e.y_stage_mm) {
      bool seen = false;
      for (double v : arm_ys) seen = seen || std::fabs(v - y) < 0.01;
      if (!seen) arm_ys.push_back(y);
    }
  }
  std::sort(arm_ys.begin(), arm_ys.end(), std::greater<double>());
  s += "| weight [mg] | m·g [mN] |";
  std::string rule = "|---|---|";
  for (double y : arm_ys) {
    s += " F at Y = " + fmt("%.4g", y) + " [mN] |";
    rule += "---|";
  }
  s += " mean [mN] | error | SD [mN] |\n" + rule + "---|---|---|\n";
  for (const WeightEvaluation& e : evaluation) {
    s += "| " + num(e.mass_mg) + " | " + fmt("%.5f", e.force_true_mn) + " |";
    for (double y : arm_ys) {
      std::string cell = " – |";
      for (std::size_t k = 0; k < e.y_stage_mm.size(); ++k) {
        if (std::fabs(e.y_stage_mm[k] - y) < 0.01) cell = " " + fmt("%.5f", e.force_mn[k]) + " |";
      }
      s += cell;
    }
    s += " " + fmt("%.5f", e.mean_mn) + " | " + pct(e.relative_error) + " | " +
         fmt("%.5f", e.sd_mn) + " |\n";
  }
  s += "\n## Windows averaged\n\n| log | role | hold [s] | window [s] | ringing until [s] | Y [mm] "
       "| "
       "Z [mm] | U [V] | SD [V] | rows |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PlateauWindow& w : windows) {
    s += "| " + w.log + " | " + role_name(w.role) + " | " + fmt("%.3f", w.hold_start_s) + " … " +
         fmt("%.3f", w.hold_end_s) + " | " + fmt("%.3f", w.start_s) + " … " + fmt("%.3f", w.end_s) +
         " | " + fmt("%.3f", w.ringing_until_s) + " | " + fmt("%.4f", w.y_mm) + " | " +
         fmt("%.4f", w.z_mm) + " | " + fmt("%.6f", w.volts) + " | " + fmt("%.2g", w.volts_sd) +
         " | " + std::to_string(w.rows) + " |\n";
  }
  if (!notes.empty()) {
    s += "\n## Notes\n\n";
    for (const std::string& n : notes) s += "- " + n + "\n";
  }
  return s;
}

}  // namespace ipamacs::identification
