#include "identification/fit_gates.h"

#include <algorithm>
#include <cmath>

#include "core/number_format.h"
#include "core/r_squared.h"

namespace ipamacs::identification {

using core::format;

double validation_r2(const model::StageParams& fitted, const SineLog& log) {
  log.validate();
  return core::r_squared(log.position_mm, simulate_log(fitted, log));
}

std::vector<FitFinding> motor_fit_findings(const MotorFitResult& r,
                                           const std::vector<SineLog>& logs,
                                           const model::StageParams& stage, model::Axis axis,
                                           const FitGateOptions& o) {
  std::vector<FitFinding> out;
  for (const LogFitQuality& q : r.logs) {
    if (!(q.r2_position >= o.min_r2)) {
      out.push_back({"r2", format("%s: R² of the position %.4g is below %.4g (--min-r2): the "
                                  "model does not follow this log; check its columns and axis, "
                                  "or free more parameters",
                                  q.name.c_str(), q.r2_position, o.min_r2)});
    }
  }
  for (const FittedValue& v : r.values) {
    if (v.at_bound || v.near_bound) {
      out.push_back(
          {"bound", format("%s = %.6g %s %s: the logs do not determine it; fix it in "
                           "the rig file (leave it out of --free) or check the logs "
                           "and the fixed parameters",
                           parameter_name(v.parameter), v.value, parameter_unit(v.parameter),
                           v.at_bound ? "sits at a bound of its range"
                                      : "is within one standard error of a bound "
                                        "of its range")});
    }
  }
  if (!r.covariance_ok) {
    out.push_back({"covariance", format("no covariance: the Jacobian is rank deficient, so the "
                                        "logs do not determine all %zu free parameters; free "
                                        "fewer (--free) or add logs at other amplitudes",
                                        r.values.size())});
  }
  const std::size_t p = r.values.size();
  if (r.correlation.size() == p * p) {
    for (std::size_t i = 0; i < p; ++i) {
      for (std::size_t j = i + 1; j < p; ++j) {
        const double rho = r.correlation[i * p + j];
        if (std::fabs(rho) > o.max_correlation) {
          out.push_back({"correlated",
                         format("%s and %s are correlated (ρ = %+.3f, above %.3g): the logs do "
                                "not tell them apart; fix one, or add logs at other amplitudes "
                                "and frequencies",
                                parameter_name(r.values[i].parameter),
                                parameter_name(r.values[j].parameter), rho, o.max_correlation)});
        }
      }
    }
  }
  const double count_mm = 1.0 / stage.counts_per_mm();
  for (const SineLog& log : logs) {
    const auto [lo, hi] = std::minmax_element(log.position_mm.begin(), log.position_mm.end());
    const double span = log.position_mm.empty() ? 0.0 : *hi - *lo;
    if (span > stage.travel_mm) {
      out.push_back(
          {"travel", format("%s: the positions span %.6g mm, more than the %.4g mm "
                            "travel of axis %c: is the position column in mm?",
                            log.name.c_str(), span, stage.travel_mm, model::axis_name(axis))});
    }
    if (!log.axis.empty() && log.axis != std::string(1, model::axis_name(axis))) {
      out.push_back({"axis", format("%s: the log says it drove axis %s ('# axis: %s'), the fit "
                                    "is for --axis %c",
                                    log.name.c_str(), log.axis.c_str(), log.axis.c_str(),
                                    model::axis_name(axis))});
    }
    if (log.time_s.size() >= 3) {
      double peak = 0.0;
      for (std::size_t k = 2; k < log.time_s.size(); ++k) {
        peak = std::max(peak, std::fabs(log.position_mm[k] - log.position_mm[k - 2]) /
                                  (log.time_s[k] - log.time_s[k - 2]));
      }
      const double moved = std::fabs(log.position_mm[2] - log.position_mm[0]);
      const double v0 = moved / (log.time_s[2] - log.time_s[0]);
      if (moved >= 2.0 * count_mm && v0 > 0.05 * peak) {
        out.push_back({"moving", format("%s: the stage moves at %.4g mm/s at the start (%.0f %% "
                                        "of its peak speed); the model starts at rest: log "
                                        "from before the voltage starts",
                                        log.where(0).c_str(), v0, 100.0 * v0 / peak)});
      }
    }
  }
  return out;
}

}  // namespace ipamacs::identification
