#include "tuning/step_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace ipamacs::tuning {

std::string StepMetrics::text() const {
  char line[256];
  std::snprintf(line, sizeof line,
                "rise %.3f s, settling (2 %%) %.3f s, overshoot %.1f %%, steady error %+.4f, "
                "reach %.3f s, MSE %.5g, ITAE %.5g",
                rise_time_s, settling_time_s, overshoot_pct, steady_state_error, time_to_reach_s,
                mse, itae);
  return line;
}

StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& y, double t0,
                         double y0, double r, double band, double mean_s) {
  if (t.size() != y.size()) throw std::invalid_argument("step metrics: t and y differ in size");
  if (!(r != y0)) throw std::invalid_argument("step metrics: the step has no height");
  std::size_t first = 0;
  while (first < t.size() && t[first] < t0) ++first;
  if (t.size() - first < 3) throw std::invalid_argument("step metrics: fewer than 3 samples");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double h = r - y0, s = h > 0 ? 1.0 : -1.0, ah = std::fabs(h);
  StepMetrics m;
  m.samples = static_cast<long>(t.size() - first);
  double t10 = nan, t90 = nan, reach = nan, last_out = -1.0, peak = -1e300;
  double sq = 0.0, itae = 0.0;
  // Centred moving mean over ±mean_s/2 (samples after t₀ only), for the settling test.
  std::vector<double> smoothed(t.size() - first);
  {
    std::size_t lo = first, hi = first;
    double sum = 0.0;
    for (std::size_t k = first; k < t.size(); ++k) {
      while (hi < t.size() && t[hi] <= t[k] + 0.5 * mean_s) sum += y[hi++];
      while (lo < k && t[lo] < t[k] - 0.5 * mean_s) sum -= y[lo++];
      smoothed[k - first] = sum / static_cast<double>(hi - lo);
    }
  }
  for (std::size_t k = first; k < t.size(); ++k) {
    const double progress = s * (y[k] - y0) / ah;  // 0 at y₀, 1 at r
    if (std::isnan(t10) && progress >= 0.1) t10 = t[k];
    if (std::isnan(t90) && progress >= 0.9) t90 = t[k];
    const double e = y[k] - r;
    if (std::isnan(reach) && s * e >= -band * ah) reach = t[k] - t0;
    if (std::fabs(smoothed[k - first] - r) > band * ah) last_out = t[k];
    peak = std::max(peak, s * e);
    sq += e * e;
    const double dt = k + 1 < t.size() ? t[k + 1] - t[k] : t[k] - t[k - 1];
    itae += (t[k] - t0) * std::fabs(e) * dt;
  }
  m.rise_time_s = t90 - t10;
  m.time_to_reach_s = reach;
  if (last_out < 0.0) {
    m.settling_time_s = 0.0;
  } else if (last_out >= t.back()) {
    m.settling_time_s = t.back() - t0;
  } else {
    // The sample after the last one outside the band is the first that stays inside.
    const auto it = std::upper_bound(t.begin() + static_cast<long>(first), t.end(), last_out);
    m.settling_time_s = *it - t0;
  }
  m.overshoot_pct = std::max(0.0, peak) / ah * 100.0;
  m.mse = sq / static_cast<double>(m.samples);
  m.itae = itae;
  const std::size_t tail = std::max<std::size_t>(1, (t.size() - first) / 5);
  double mean = 0.0;
  for (std::size_t k = t.size() - tail; k < t.size(); ++k) mean += y[k];
  m.steady_state_error = r - mean / static_cast<double>(tail);
  return m;
}

}  // namespace ipamacs::tuning
