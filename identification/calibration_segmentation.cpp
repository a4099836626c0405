#include "identification/calibration_segmentation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "identification/calibration_format.h"

namespace ipamacs::identification {
namespace {

using calibration_format::fmt;
using calibration_format::num;

// The columns a calibration uses, by header name or (headerless logs) docs/file_formats.md#log
// number.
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

}  // namespace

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

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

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

}  // namespace ipamacs::identification
