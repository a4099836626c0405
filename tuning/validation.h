#pragma once
// Predicted against measured (`ipamacs validate`, docs/protocols.md#validate): one pattern run
// with given gains on a twin (its plant variants × noise seeds, tuning/variants.h) and on
// another rig (the hardware, through the same control program), the force metrics of both
// from the logged normal force (tuning/task.h's score_force_run), and a verdict per metric.
//
// Verdict: the measured value is *consistent* when it lies within the twin's range over its
// variants and seeds, widened by what noise alone moves one more run by — the half-width of a
// 99 % prediction interval from the nominal twin's k seeds, w = t_{0.995, k−1}·s·√(1 + 1/k),
// s their standard deviation (0 with one seed: then only the range counts; use ≥ 4) — and for
// the time to reach by one operation period (its resolution); else *inconsistent*. A metric the
// twin or the measurement cannot give (never reached) is *inconsistent* unless both cannot.
//
//   std::vector<ValidationRow> rows = validation_rows(predicted, nominal, measured, T);
#include <string>
#include <vector>

#include "tuning/task.h"

namespace ipamacs::tuning {

struct ValidationRow {
  std::string metric;  ///< "reach_s", "overshoot_pct", ...
  double predicted_min = 0, predicted_max = 0, predicted_mean = 0, widening = 0;
  double measured = 0;
  bool consistent = false;
};

/// `predicted`: every twin run (variants × seeds); `nominal`: the first variant's seeds (the
/// scatter); `measured`: the other rig's run; T the operation period.
std::vector<ValidationRow> validation_rows(const std::vector<TaskRunMetrics>& predicted,
                                           const std::vector<TaskRunMetrics>& nominal,
                                           const TaskRunMetrics& measured, double period_s);

/// A table, one line per metric: predicted mean [min, max] ± widening, measured, verdict.
std::string validation_table(const std::vector<ValidationRow>& rows);

}  // namespace ipamacs::tuning
