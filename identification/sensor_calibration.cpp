#include "identification/sensor_calibration.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/number_format.h"
#include "core/r_squared.h"
#include "identification/calibration_format.h"
#include "identification/calibration_segmentation.h"

namespace ipamacs::identification {
namespace {

using calibration_format::fmt;
using calibration_format::num;

// 1 mg · 1 m/s² = 1e-6 N = 1e-3 mN.
constexpr double kMnPerMgMs2 = 1e-3;

}  // namespace

const char* force_channel_name(ForceChannel channel) {
  return channel == ForceChannel::kX ? "x" : "z";
}

void SensorCalibrationOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("calibration option ") + name + " must be > 0");
    }
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("calibration option ") + name + " must be >= 0");
    }
  };
  if (order < 0 || order > 6) {
    throw std::invalid_argument(
        "calibration option order must be 0 … 6 (docs/protocols.md#sensor-calibration: 2)");
  }
  if (l_ofs_mm && !std::isfinite(*l_ofs_mm)) {
    throw std::invalid_argument("calibration option l_ofs_mm must be finite");
  }
  positive(gravity_m_s2, "gravity_m_s2");
  positive(position_tolerance_mm, "position_tolerance_mm");
  positive(min_hold_s, "min_hold_s");
  non_negative(settle_s, "settle_s");
  non_negative(tare_settle_s, "tare_settle_s");
  non_negative(deflection_settle_s, "deflection_settle_s");
  non_negative(end_margin_s, "end_margin_s");
  positive(min_window_s, "min_window_s");
  positive(settle_std_factor, "settle_std_factor");
  positive(lever_arm_tolerance_mm, "lever_arm_tolerance_mm");
  non_negative(probe_stiffness_mn_per_mm, "probe_stiffness_mn_per_mm");
  positive(max_step_spread, "max_step_spread");
}

double SensorCalibrationResult::max_relative_error() const {
  double m = 0;
  for (const WeightEvaluation& e : evaluation) m = std::max(m, std::fabs(e.relative_error));
  return m;
}

SensorCalibrationResult calibrate_sensor(const std::vector<WeightRun>& weights,
                                         const LogTable& spring_log,
                                         const SensorCalibrationOptions& o) {
  o.validate();
  if (weights.empty()) throw std::invalid_argument("calibration needs at least one weight log");
  SensorCalibrationResult r;
  r.channel = o.channel;
  r.gravity_m_s2 = o.gravity_m_s2;
  r.order = o.order;
  r.probe_stiffness_mn_per_mm = o.probe_stiffness_mn_per_mm;
  r.spring_log = spring_log.source;

  // Part 1 data: every loaded window of every weight, tared.
  for (std::size_t j = 0; j < weights.size(); ++j) {
    const WeightRun& run = weights[j];
    if (!(run.mass_mg > 0) || !std::isfinite(run.mass_mg)) {
      throw std::invalid_argument(run.log.source + ": the weight's mass must be > 0 mg");
    }
    r.weight_logs.push_back(run.log.source);
    const WeightWindows ww = segment_weight_log(run.log, o);
    const double force = run.mass_mg * o.gravity_m_s2 * kMnPerMgMs2;
    const std::size_t base = r.windows.size();
    r.windows.insert(r.windows.end(), ww.windows.begin(), ww.windows.end());
    for (std::size_t i = 0; i < ww.loaded.size(); ++i) {
      const PlateauWindow& w = ww.windows[ww.loaded[i]];
      ForcePoint p;
      p.weight = j;
      p.y_stage_mm = w.y_mm;
      p.tare_volts = ww.tare[i];
      p.volts = w.volts - ww.tare[i];
      p.force_mn = force;
      p.volts_per_mn = p.volts / force;
      p.window = base + ww.loaded[i];
      r.points.push_back(p);
    }
  }

  // Fit in Y first (y = Y): the zero of U/F gives docs/protocols.md#sensor-calibration's support
  // offset.
  std::vector<double> ys, ufs;
  for (const ForcePoint& p : r.points) {
    ys.push_back(p.y_stage_mm);
    ufs.push_back(p.volts_per_mn);
  }
  const PolynomialFit in_y_stage = fit_polynomial(ys, ufs, 1);
  if (!(in_y_stage.coefficients[1] != 0.0)) {
    throw LogError(
        "voltage per force does not change with the lever arm (slope 0): the weight "
        "logs must hold the weight at two or more Y positions");
  }
  r.l_ofs_fit_mm = in_y_stage.coefficients[0] / in_y_stage.coefficients[1];
  r.l_ofs_from_fit = !o.l_ofs_mm.has_value();
  const double l_ofs = r.l_ofs_from_fit ? r.l_ofs_fit_mm : std::fabs(*o.l_ofs_mm);
  if (r.l_ofs_from_fit && !(l_ofs > 0)) {
    throw LogError("part 1 puts the zero of U/F at Y = " + fmt("%.4g", -l_ofs) +
                   " mm, not behind the contact: l_ofs from the fit would be " +
                   fmt("%.4g", l_ofs) + " mm; give l_ofs instead");
  }
  for (ForcePoint& p : r.points) p.lever_arm_mm = l_ofs + p.y_stage_mm;
  ys.clear();
  for (const ForcePoint& p : r.points) ys.push_back(p.lever_arm_mm);
  r.voltage_per_force = fit_polynomial(ys, ufs, 1);
  if (r.l_ofs_from_fit) r.voltage_per_force.coefficients[0] = 0.0;  // by construction
  const double slope = r.voltage_per_force.coefficients[1];
  const double offset = r.voltage_per_force.coefficients[0];
  r.l_offset_mm = -offset / slope;

  // Part 2.
  r.spring = segment_spring_log(spring_log, o, r.windows, r.notes);
  std::vector<double> arms, ks;
  for (SpringSeries& s : r.spring) {
    s.lever_arm_mm = l_ofs + s.y_stage_mm;
    s.k_v_per_mm = s.k_measured_v_per_mm;
    if (o.probe_stiffness_mn_per_mm > 0) {
      const double K = o.probe_stiffness_mn_per_mm;
      const double uf = slope * s.lever_arm_mm + offset;
      if (!(K * uf > s.k_measured_v_per_mm)) {
        throw LogError(spring_log.source + ": the probe stiffness " + num(K) +
                       " mN/mm is too soft for the measured " + num(s.k_measured_v_per_mm) +
                       " V/mm at Y = " + fmt("%.4f", s.y_stage_mm) + " mm");
      }
      const double k_f = s.k_measured_v_per_mm * K / (K * uf - s.k_measured_v_per_mm);
      s.k_v_per_mm = k_f * uf;
    }
    arms.push_back(s.lever_arm_mm);
    ks.push_back(s.k_v_per_mm);
  }
  r.spring_constant = fit_polynomial(arms, ks, o.order);
  for (SpringSeries& s : r.spring) s.k_fitted_v_per_mm = r.spring_constant(s.lever_arm_mm);

  // Evaluation: each weight read back at each of its lever arms.
  for (std::size_t j = 0; j < weights.size(); ++j) {
    WeightEvaluation e;
    e.mass_mg = weights[j].mass_mg;
    e.force_true_mn = e.mass_mg * o.gravity_m_s2 * kMnPerMgMs2;
    for (const ForcePoint& p : r.points) {
      if (p.weight != j) continue;
      e.y_stage_mm.push_back(p.y_stage_mm);
      e.force_mn.push_back(p.volts / (slope * p.lever_arm_mm + offset));
    }
    double sum = 0;
    for (double f : e.force_mn) sum += f;
    e.mean_mn = sum / static_cast<double>(e.force_mn.size());
    double ss = 0;
    for (double f : e.force_mn) ss += (f - e.mean_mn) * (f - e.mean_mn);
    e.sd_mn =
        e.force_mn.size() > 1 ? std::sqrt(ss / static_cast<double>(e.force_mn.size() - 1)) : 0.0;
    e.relative_error = (e.mean_mn - e.force_true_mn) / e.force_true_mn;
    r.evaluation.push_back(e);
  }

  model::ChannelCalibration& cal = r.calibration;
  const std::vector<double>& a = r.spring_constant.coefficients;
  cal.a0 = a.size() > 0 ? a[0] : 0.0;
  cal.a1 = a.size() > 1 ? a[1] : 0.0;
  cal.a2 = a.size() > 2 ? a[2] : 0.0;
  cal.l_ofs_mm = l_ofs;
  cal.slope_v_per_mn_mm = slope;
  cal.offset_v_per_mn = offset;
  cal.crosstalk = 0.0;
  if (o.order > 2) {
    r.notes.push_back("order " + std::to_string(o.order) +
                      ": the calibration file (docs/file_formats.md#calibration) holds a₂, a₁, a₀ "
                      "only; the higher "
                      "coefficients are in the report but not in `calibration`");
  }
  try {
    cal.validate();
  } catch (const std::invalid_argument& e) {
    throw LogError(std::string("the fitted calibration is not usable: ") + e.what() +
                   " (k_U = " + num(cal.a2) + "·y² + " + num(cal.a1) + "·y + " + num(cal.a0) +
                   " V/mm, U/F = " + num(slope) + "·y + " + num(offset) + " V/mN)");
  }
  return r;
}

}  // namespace ipamacs::identification
