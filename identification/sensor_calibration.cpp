#include "identification/sensor_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/number_format.h"
#include "core/r_squared.h"

namespace ipamacs::identification {
namespace {

// 1 mg · 1 m/s² = 1e-6 N = 1e-3 mN.
constexpr double kMnPerMgMs2 = 1e-3;

std::string fmt(const char* format, double v) { return core::format(format, v); }

std::string num(double v) { return fmt("%.6g", v); }

// The columns a calibration uses, by header name or (headerless logs) SPEC §7.3 number.
struct Columns {
  const std::vector<double>* t = nullptr;
  const std::vector<double>* y = nullptr;
  const std::vector<double>* z = nullptr;
  const std::vector<double>* u = nullptr;
  std::size_t rows() const { return t->size(); }
};

Columns columns_of(const LogTable& log, ForceChannel channel) {
  const bool named = !log.names.empty();
  struct Want {
    const char* name;
    const char* number;
    const std::vector<double>** into;
  };
  Columns c;
  const Want wants[] = {
      {"time_s", "1", &c.t},
      {"y_mm", "4", &c.y},
      {"z_mm", "5", &c.z},
      {channel == ForceChannel::kX ? "voltage_x_v" : "voltage_z_v",
       channel == ForceChannel::kX ? "8" : "9", &c.u},
  };
  for (const Want& w : wants) {
    const std::size_t index = log.find(named ? w.name : w.number);  // throws LogError
    const std::vector<double>& col = log.column(index);
    for (std::size_t k = 0; k < col.size(); ++k) {
      if (!std::isfinite(col[k])) {
        throw LogError(log.where(k) + ": column '" + w.name + "' is not finite");
      }
    }
    *w.into = &col;
  }
  if (c.rows() < 2) throw LogError(log.source + ": too few rows for a calibration");
  log.require_increasing(log.find(named ? "time_s" : "1"));
  return c;
}

struct Stats {
  double mean = 0, sd = 0;
  std::size_t n = 0;
};

// Over rows [begin, end) with t in [t_from, t_to] (t increases).
Stats stats(const std::vector<double>& v, const std::vector<double>& t, std::size_t begin,
            std::size_t end, double t_from, double t_to) {
  const auto first = t.begin() + static_cast<long>(begin),
             last = t.begin() + static_cast<long>(end);
  const std::size_t lo =
      static_cast<std::size_t>(std::lower_bound(first, last, t_from) - t.begin());
  const std::size_t hi = static_cast<std::size_t>(std::upper_bound(first, last, t_to) - t.begin());
  Stats s;
  if (hi <= lo) return s;
  s.n = hi - lo;
  double sum = 0;
  for (std::size_t k = lo; k < hi; ++k) sum += v[k];
  s.mean = sum / static_cast<double>(s.n);
  double ss = 0;
  for (std::size_t k = lo; k < hi; ++k) ss += (v[k] - s.mean) * (v[k] - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / static_cast<double>(s.n - 1)) : 0.0;
  return s;
}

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

std::string hold_text(const Columns& c, const Hold& h) {
  return "hold at t = " + fmt("%.3f", (*c.t)[h.begin]) + " … " + fmt("%.3f", (*c.t)[h.end - 1]) +
         " s (Y = " + fmt("%.4f", (*c.y)[h.begin]) + " mm, Z = " + fmt("%.4f", (*c.z)[h.begin]) +
         " mm)";
}

// The averaged window of a hold: after `settle_s` and after the last ringing block, up to
// end_margin_s before its end. Returns nullopt if too short (the caller decides).
std::optional<PlateauWindow> window_of(const LogTable& log, const Columns& c, const Hold& h,
                                       double settle_s, WindowRole role,
                                       const SensorCalibrationOptions& o) {
  const std::vector<double>& t = *c.t;
  const std::vector<double>& u = *c.u;
  PlateauWindow w;
  w.log = log.source;
  w.role = role;
  w.hold_start_s = t[h.begin];
  w.hold_end_s = t[h.end - 1];
  const double t0 = w.hold_start_s, t1 = w.hold_end_s;
  const Stats settled = stats(u, t, h.begin, h.end, t0 + 0.5 * (t1 - t0), t1);
  const double threshold = std::max(o.settle_std_factor * settled.sd, kRingingFloorV);
  // Ringing follows the start of a hold: only whole blocks in its first half are judged
  // (a short block at the end would give a noisy SD).
  w.ringing_until_s = t0;
  const double half = t0 + 0.5 * (t1 - t0);
  for (double b0 = t0; b0 + kSettleBlockS <= half + 1e-9; b0 += kSettleBlockS) {
    const Stats block = stats(u, t, h.begin, h.end, b0, b0 + kSettleBlockS);
    if (block.n >= 3 && block.sd > threshold) w.ringing_until_s = b0 + kSettleBlockS;
  }
  w.start_s = std::max(t0 + settle_s, w.ringing_until_s);
  w.end_s = t1 - o.end_margin_s;
  if (w.end_s - w.start_s < o.min_window_s) return std::nullopt;
  const Stats v = stats(u, t, h.begin, h.end, w.start_s, w.end_s);
  if (v.n == 0) return std::nullopt;
  w.volts = v.mean;
  w.volts_sd = v.sd;
  w.rows = v.n;
  w.y_mm = stats(*c.y, t, h.begin, h.end, w.start_s, w.end_s).mean;
  w.z_mm = stats(*c.z, t, h.begin, h.end, w.start_s, w.end_s).mean;
  return w;
}

PlateauWindow required_window(const LogTable& log, const Columns& c, const Hold& h, double settle_s,
                              WindowRole role, const SensorCalibrationOptions& o) {
  std::optional<PlateauWindow> w = window_of(log, c, h, settle_s, role, o);
  if (!w) {
    const double t0 = (*c.t)[h.begin], t1 = (*c.t)[h.end - 1];
    const std::optional<PlateauWindow> probe =
        window_of(log, c, h, 0.0, role, SensorCalibrationOptions{});
    const double ringing = probe ? probe->ringing_until_s : t0;
    throw LogError(log.source + ": " + hold_text(c, h) + ": less than " + num(o.min_window_s) +
                   " s left to average after settling (" + num(settle_s) +
                   " s settle time, ringing until " + fmt("%.3f", ringing) + " s, " +
                   num(o.end_margin_s) + " s end margin; the hold lasts " + fmt("%.3f", t1 - t0) +
                   " s)");
  }
  return *w;
}

double mean_z(const Columns& c, const Hold& h) {
  double s = 0;
  for (std::size_t k = h.begin; k < h.end; ++k) s += (*c.z)[k];
  return s / static_cast<double>(h.end - h.begin);
}

double range_of(const std::vector<double>& v, const Hold& h) {
  const auto [lo, hi] = std::minmax_element(v.begin() + static_cast<long>(h.begin),
                                            v.begin() + static_cast<long>(h.end));
  return *hi - *lo;
}

// The windows a weight log contributes, in time order: the loaded ones and the unloaded
// ones used as tare.
struct WeightWindows {
  std::vector<PlateauWindow> windows;
  std::vector<std::size_t> loaded;  ///< indices into windows
  std::vector<double> tare;         ///< per loaded window
};

WeightWindows segment_weight_log(const LogTable& log, const SensorCalibrationOptions& o) {
  const Columns c = columns_of(log, o.channel);
  const std::vector<Hold> holds =
      find_holds(*c.t, *c.z, nullptr, o.position_tolerance_mm, o.min_hold_s);
  if (holds.empty()) {
    throw LogError(log.source + ": no holds (Z still within " + num(o.position_tolerance_mm) +
                   " mm for at least " + num(o.min_hold_s) +
                   " s): not a weight-calibration log? (data/patterns/calibration_weight.txt)");
  }
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (const Hold& h : holds) {
    z_lo = std::min(z_lo, mean_z(c, h));
    z_hi = std::max(z_hi, mean_z(c, h));
  }
  if (z_hi - z_lo < 10.0 * o.position_tolerance_mm) {
    throw LogError(log.source + ": every hold is at Z = " + fmt("%.4f", z_lo) +
                   " mm: no pick-up (the weight is carried at a higher Z than the unloaded "
                   "holds)");
  }
  const double z_mid = 0.5 * (z_lo + z_hi);
  struct Item {
    Hold hold;
    bool loaded;
    std::optional<PlateauWindow> window;
  };
  std::vector<Item> items;
  for (const Hold& h : holds) {
    Item it{h, mean_z(c, h) > z_mid, std::nullopt};
    if (it.loaded) {
      if (range_of(*c.y, h) > o.position_tolerance_mm) {
        throw LogError(log.source + ": Y moves by " + fmt("%.4f", range_of(*c.y, h)) +
                       " mm while the weight is carried (" + hold_text(c, h) +
                       "): the lever arm must be constant");
      }
      it.window = required_window(log, c, h, o.settle_s, WindowRole::kLoaded, o);
    } else {
      it.window = window_of(log, c, h, o.tare_settle_s, WindowRole::kUnloaded, o);
    }
    items.push_back(it);
  }
  WeightWindows out;
  std::vector<bool> used(items.size(), false);
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (!items[k].loaded) continue;
    const PlateauWindow& w = *items[k].window;
    const PlateauWindow* before = nullptr;
    const PlateauWindow* after = nullptr;
    std::size_t ib = 0, ia = 0;
    for (std::size_t j = k; j-- > 0;) {
      if (!items[j].loaded && items[j].window) {
        before = &*items[j].window;
        ib = j;
        break;
      }
    }
    for (std::size_t j = k + 1; j < items.size(); ++j) {
      if (!items[j].loaded && items[j].window) {
        after = &*items[j].window;
        ia = j;
        break;
      }
    }
    if (!before && !after) {
      throw LogError(log.source + ": no unloaded hold (Z at the lower level for at least " +
                     num(o.tare_settle_s + o.min_window_s + o.end_margin_s) +
                     " s) before or after the " + hold_text(c, items[k].hold) +
                     ": nothing to tare against");
    }
    const double tm = 0.5 * (w.start_s + w.end_s);
    double tare = 0;
    if (before && after) {
      const double tb = 0.5 * (before->start_s + before->end_s);
      const double ta = 0.5 * (after->start_s + after->end_s);
      tare = before->volts + (after->volts - before->volts) * (tm - tb) / (ta - tb);
    } else {
      tare = before ? before->volts : after->volts;
    }
    if (before) used[ib] = true;
    if (after) used[ia] = true;
    // Ten standard errors of the window's mean (generous for coloured noise): a 5 mg
    // weight still passes at reference noise, a weight left on its rod does not.
    const double signal = std::fabs(w.volts - tare);
    const double se = w.volts_sd / std::sqrt(static_cast<double>(w.rows));
    if (!(signal > std::max(10.0 * se, kRingingFloorV))) {
      throw LogError(log.source + ": the " + hold_text(c, items[k].hold) + " reads " +
                     fmt("%.6f", w.volts) + " V, like the unloaded " + fmt("%.6f", tare) +
                     " V (SD " + fmt("%.2g", w.volts_sd) + " V): the weight was not picked up?" +
                     (o.channel == ForceChannel::kX
                          ? " (for the lateral channel the transducer must be turned so that "
                            "the weight pulls on the X cantilever)"
                          : ""));
    }
    out.tare.push_back(tare);
  }
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (!items[k].loaded && !used[k]) continue;
    if (items[k].loaded) out.loaded.push_back(out.windows.size());
    out.windows.push_back(*items[k].window);
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Spring series (voltage per deflection) from the spring log; lever arms not yet applied.
std::vector<SpringSeries> segment_spring_log(const LogTable& log, const SensorCalibrationOptions& o,
                                             std::vector<PlateauWindow>& windows,
                                             std::vector<std::string>& notes) {
  const Columns c = columns_of(log, o.channel);
  const std::vector<Hold> holds =
      find_holds(*c.t, *c.z, c.y, o.position_tolerance_mm, o.min_hold_s);
  if (holds.empty()) {
    throw LogError(log.source + ": no holds (Y and Z still within " + num(o.position_tolerance_mm) +
                   " mm for at least " + num(o.min_hold_s) +
                   " s): the Z stage must stop at each deflection. An abs() move takes its "
                   "whole entry, so follow each one with a hold entry (fz(t)=0), as "
                   "data/patterns/calibration_spring.txt does");
  }
  std::vector<std::vector<PlateauWindow>> groups;
  for (const Hold& h : holds) {
    PlateauWindow w = required_window(log, c, h, o.deflection_settle_s, WindowRole::kDeflection, o);
    if (groups.empty() ||
        std::fabs(w.y_mm - groups.back().back().y_mm) > o.lever_arm_tolerance_mm) {
      groups.emplace_back();
    }
    groups.back().push_back(w);
  }
  std::vector<SpringSeries> out;
  for (const std::vector<PlateauWindow>& g : groups) {
    if (g.size() < 2) {
      notes.push_back(log.source + ": a single hold at Y = " + fmt("%.4f", g[0].y_mm) +
                      " mm (t = " + fmt("%.3f", g[0].hold_start_s) +
                      " s) has no deflection step; ignored");
      continue;
    }
    SpringSeries s;
    double ysum = 0;
    for (const PlateauWindow& w : g) {
      windows.push_back(w);
      s.d_mm.push_back(w.z_mm - g[0].z_mm);
      s.volts.push_back(w.volts);
      ysum += w.y_mm;
    }
    s.y_stage_mm = ysum / static_cast<double>(g.size());
    for (std::size_t j = 1; j < g.size(); ++j) {
      const double dd = s.d_mm[j] - s.d_mm[j - 1];
      if (std::fabs(dd) < 10.0 * o.position_tolerance_mm) {
        throw LogError(log.source + ": holds at t = " + fmt("%.3f", g[j - 1].hold_start_s) +
                       " and " + fmt("%.3f", g[j].hold_start_s) + " s are at the same Z (" +
                       fmt("%.4f", g[j].z_mm) + " mm): no deflection step");
      }
      s.step_v_per_mm.push_back((s.volts[j] - s.volts[j - 1]) / dd);
    }
    const double med = median(s.step_v_per_mm);
    for (std::size_t j = 0; j < s.step_v_per_mm.size(); ++j) {
      if (std::fabs(s.step_v_per_mm[j] - med) > o.max_step_spread * std::fabs(med)) {
        throw LogError(log.source + ": at Y = " + fmt("%.4f", s.y_stage_mm) + " mm the step " +
                       fmt("%.4f", s.d_mm[j]) + " → " + fmt("%.4f", s.d_mm[j + 1]) + " mm gives " +
                       fmt("%.5g", s.step_v_per_mm[j]) + " V/mm, far from the series' median " +
                       fmt("%.5g", med) +
                       " V/mm: is the first hold (d = 0) in contact with the probe?");
      }
    }
    double sum = 0;
    for (double q : s.step_v_per_mm) sum += q;
    const double m = static_cast<double>(s.step_v_per_mm.size());
    s.k_measured_v_per_mm = sum / m;
    double ss = 0;
    for (double q : s.step_v_per_mm)
      ss += (q - s.k_measured_v_per_mm) * (q - s.k_measured_v_per_mm);
    s.k_se_v_per_mm = m > 1 ? std::sqrt(ss / (m - 1)) / std::sqrt(m) : 0.0;
    out.push_back(s);
  }
  if (out.empty()) {
    throw LogError(log.source + ": no lever arm with two or more holds (d₀ and a deflection)");
  }
  return out;
}

std::string pct(double rel) { return fmt("%+.3f %%", 100.0 * rel); }

// " + 0.1·y" / " − 0.1·y": a signed term of a written-out polynomial.
std::string term(double v, const char* tail) {
  return std::string(v < 0 ? " − " : " + ") + num(std::fabs(v)) + tail;
}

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
    throw std::invalid_argument("calibration option order must be 0 … 6 (SPEC: 2)");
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

double PolynomialFit::operator()(double x) const {
  double v = 0;
  for (std::size_t k = coefficients.size(); k-- > 0;) v = v * x + coefficients[k];
  return v;
}

PolynomialFit fit_polynomial(const std::vector<double>& x, const std::vector<double>& y,
                             int order) {
  if (order < 0) throw std::invalid_argument("polynomial order must be >= 0");
  if (x.size() != y.size()) throw std::invalid_argument("polynomial fit: x and y differ in size");
  const std::size_t n = x.size();
  const std::size_t p = static_cast<std::size_t>(order) + 1;
  std::vector<double> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  double scale = 0;
  for (double v : x) scale = std::max(scale, std::fabs(v));
  std::size_t distinct = n > 0 ? 1 : 0;
  for (std::size_t k = 1; k < n; ++k) {
    if (sorted[k] - sorted[k - 1] > 1e-9 * std::max(scale, 1.0)) ++distinct;
  }
  if (distinct < p) {
    throw LogError("a polynomial of order " + std::to_string(order) + " needs at least " +
                   std::to_string(p) + " distinct lever arms, found " + std::to_string(distinct));
  }
  double c = 0;
  for (double v : x) c += v;
  c /= static_cast<double>(n);
  double s = 0;
  for (double v : x) s = std::max(s, std::fabs(v - c));
  if (!(s > 0)) s = 1;
  Eigen::MatrixXd V(n, p);
  Eigen::VectorXd Y(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (x[i] - c) / s;
    double pw = 1;
    for (std::size_t k = 0; k < p; ++k, pw *= u) V(i, k) = pw;
    Y(i) = y[i];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(V);
  const Eigen::VectorXd q = qr.solve(Y);
  const double rss = (V * q - Y).squaredNorm();
  const double dof = static_cast<double>(n) - static_cast<double>(p);
  const double sigma2 = dof > 0 ? rss / dof : 0.0;
  // (VᵀV)⁻¹ = P·R⁻¹·R⁻ᵀ·Pᵀ with V·P = Q·R.
  const Eigen::MatrixXd R =
      qr.matrixR().topLeftCorner(p, p).template triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv = R.inverse();
  const Eigen::MatrixXd P = qr.colsPermutation();
  const Eigen::MatrixXd cov_u = sigma2 * (P * Rinv * Rinv.transpose() * P.transpose());
  // Σ_k q_k·((x − c)/s)^k = Σ_m (T·q)_m·x^m with T(m, k) = C(k, m)·(−c)^(k−m)·s^(−k).
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(p, p);
  for (std::size_t k = 0; k < p; ++k) {
    double binom = 1;  // C(k, m), built up over m
    for (std::size_t m = 0; m <= k; ++m) {
      if (m > 0) binom = binom * static_cast<double>(k - m + 1) / static_cast<double>(m);
      T(m, k) =
          binom * std::pow(-c, static_cast<double>(k - m)) / std::pow(s, static_cast<double>(k));
    }
  }
  const Eigen::VectorXd coef = T * q;
  const Eigen::MatrixXd cov = T * cov_u * T.transpose();
  PolynomialFit f;
  f.points = n;
  for (std::size_t k = 0; k < p; ++k) {
    f.coefficients.push_back(coef(k));
    f.standard_errors.push_back(std::sqrt(std::max(cov(k, k), 0.0)));
  }
  const Eigen::VectorXd fitted = V * q;
  f.r_squared = core::r_squared(std::vector<double>(Y.data(), Y.data() + Y.size()),
                                std::vector<double>(fitted.data(), fitted.data() + fitted.size()));
  return f;
}

std::vector<Hold> find_holds(const std::vector<double>& t, const std::vector<double>& z,
                             const std::vector<double>* y, double tolerance_mm, double min_hold_s) {
  std::vector<Hold> out;
  const std::size_t n = t.size();
  std::size_t k = 0;
  while (k < n) {
    double zlo = z[k], zhi = z[k], ylo = y ? (*y)[k] : 0, yhi = ylo;
    std::size_t j = k + 1;
    for (; j < n; ++j) {
      zlo = std::min(zlo, z[j]);
      zhi = std::max(zhi, z[j]);
      if (y) {
        ylo = std::min(ylo, (*y)[j]);
        yhi = std::max(yhi, (*y)[j]);
      }
      if (zhi - zlo > tolerance_mm || yhi - ylo > tolerance_mm) break;
    }
    if (t[j - 1] - t[k] >= min_hold_s) {
      out.push_back({k, j});
      k = j;
    } else {
      ++k;
    }
  }
  return out;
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

  // Fit in Y first (y = Y): the zero of U/F gives SPEC §8.3's support offset.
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
                      ": the calibration file (SPEC §7.2) holds a₂, a₁, a₀ only; the higher "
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
       " mm (SPEC §8.3 support offset: l_ofs = " + fmt("%.4g", l_ofs_fit_mm) +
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
