#include "tuning/validation.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "core/number_format.h"

namespace ipamacs::tuning {
namespace {

// Student's t quantile t_{0.995, df} (two-sided 99 %), tabulated; between entries the smaller
// df's (the wider: conservative).
double t995(std::size_t df) {
  struct Entry {
    std::size_t df;
    double t;
  };
  static const Entry table[] = {{1, 63.657}, {2, 9.925},  {3, 5.841},  {4, 4.604},
                                {5, 4.032},  {6, 3.707},  {7, 3.499},  {8, 3.355},
                                {9, 3.250},  {10, 3.169}, {12, 3.055}, {15, 2.947},
                                {20, 2.845}, {30, 2.750}, {60, 2.660}, {120, 2.617}};
  double t = 2.576;  // df → ∞
  for (auto it = std::rbegin(table); it != std::rend(table); ++it) {
    if (df >= it->df) return it == std::rbegin(table) && df > 120 ? t : it->t;
  }
  return table[0].t;
}

}  // namespace

std::vector<ValidationRow> validation_rows(const std::vector<TaskRunMetrics>& predicted,
                                           const std::vector<TaskRunMetrics>& nominal,
                                           const TaskRunMetrics& measured, double period_s) {
  struct Metric {
    const char* name;
    double TaskRunMetrics::*field;
  };
  const Metric metrics[] = {{"reach_s", &TaskRunMetrics::reach_s},
                            {"overshoot_pct", &TaskRunMetrics::overshoot_pct},
                            {"hold_error_pct", &TaskRunMetrics::hold_error_pct},
                            {"offset_pct", &TaskRunMetrics::offset_pct},
                            {"rms_pct", &TaskRunMetrics::rms_pct}};
  std::vector<ValidationRow> out;
  for (const Metric& m : metrics) {
    ValidationRow r;
    r.metric = m.name;
    r.predicted_min = HUGE_VAL, r.predicted_max = -HUGE_VAL;
    bool finite = !predicted.empty();
    double sum = 0;
    for (const TaskRunMetrics& p : predicted) {
      const double v = p.*m.field;
      finite = finite && std::isfinite(v);
      r.predicted_min = std::min(r.predicted_min, v),
      r.predicted_max = std::max(r.predicted_max, v);
      sum += v;
    }
    r.predicted_mean = predicted.empty() ? NAN : sum / static_cast<double>(predicted.size());
    double mean = 0, var = 0;
    for (const TaskRunMetrics& n : nominal)
      mean += n.*m.field / static_cast<double>(nominal.size());
    for (const TaskRunMetrics& n : nominal) var += std::pow(n.*m.field - mean, 2);
    const std::size_t k = nominal.size();
    const double sd = k > 1 ? std::sqrt(var / static_cast<double>(k - 1)) : 0;
    // A 99 % prediction interval's half-width for one more noisy run of the nominal plant.
    const double noise =
        k > 1 ? t995(k - 1) * sd * std::sqrt(1.0 + 1.0 / static_cast<double>(k)) : 0.0;
    r.widening = noise + (m.field == &TaskRunMetrics::reach_s ? period_s : 0.0);
    r.measured = measured.*m.field;
    if (!finite || !std::isfinite(r.measured)) {
      r.consistent = !finite && !std::isfinite(r.measured);
      if (!finite) r.predicted_min = r.predicted_max = r.predicted_mean = NAN;
    } else {
      r.consistent =
          r.measured >= r.predicted_min - r.widening && r.measured <= r.predicted_max + r.widening;
    }
    out.push_back(r);
  }
  return out;
}

std::string validation_table(const std::vector<ValidationRow>& rows) {
  std::string s =
      "| metric | twin mean [min, max] | ± noise | measured | verdict "
      "|\n|---|---:|---:|---:|---|\n";
  for (const ValidationRow& r : rows) {
    s += core::format("| %s | %.4g [%.4g, %.4g] | %.3g | %.4g | %s |\n", r.metric.c_str(),
                      r.predicted_mean, r.predicted_min, r.predicted_max, r.widening, r.measured,
                      r.consistent ? "consistent" : "inconsistent");
  }
  return s;
}

}  // namespace ipamacs::tuning
