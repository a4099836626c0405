#pragma once
// Step-response metrics (step_info style) and the tuning objectives of docs/protocols.md#tuning on
// a sampled response y(t) to a reference step y₀ → r at t₀ (any sign; "towards r" is
// the step's direction s = sign(r − y₀)):
//
//   rise time       t(90 %) − t(10 %): first crossings of y₀ + 0.1·(r − y₀) and
//                   y₀ + 0.9·(r − y₀) after t₀ (NaN if never reached)
//   settling time   from t₀ to the last sample outside r ± band·|r − y₀| (band 2 %),
//                   judged on the centred moving mean of y over `settle_mean_s` (so
//                   that sensor noise alone, σ ≈ band on a 1 mN step, is not taken for
//                   an unsettled loop; 0 uses y itself); 0 if never outside, the
//                   window length if outside at the end
//   overshoot       max(0, max s·(y − r)) / |r − y₀| · 100 %
//   steady error    r − mean(y) over the last 20 % of the window
//   time to reach   first t − t₀ with s·(y − r) ≥ −band·|r − y₀| (NaN if never)
//   MSE             (1/n)·Σ (y − r)²            (the published objective: the mean
//                   square error against the ideal step, which is r from t₀ on)
//   ITAE            Σ (t − t₀)·|y − r|·Δt
//
// Samples before t₀ are ignored. Throws std::invalid_argument if fewer than 3 samples
// are at or after t₀, the sizes differ, or r = y₀.
//
//   StepMetrics m = step_metrics(t, y, 3.0, -0.2, -1.0);
//   std::printf("%.3f s rise, %.1f %% overshoot\n", m.rise_time_s, m.overshoot_pct);

#include <string>
#include <vector>

namespace ipamacs::tuning {

struct StepMetrics {
  double rise_time_s = 0.0;
  double settling_time_s = 0.0;
  double overshoot_pct = 0.0;
  double steady_state_error = 0.0;  ///< in the response's unit
  double time_to_reach_s = 0.0;
  double mse = 0.0;   ///< unit²
  double itae = 0.0;  ///< unit·s²
  long samples = 0;
  std::string text() const;  ///< one line, e.g. for a report
};

StepMetrics step_metrics(const std::vector<double>& t_s, const std::vector<double>& y,
                         double step_time_s, double initial, double reference,
                         double settle_band = 0.02, double settle_mean_s = 0.2);

}  // namespace ipamacs::tuning
