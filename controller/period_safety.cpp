#include "controller/period_safety.h"

#include <cmath>
#include <csignal>

namespace ipamacs::controller {

SafetyVerdict check_period_safety(const ControlOptions& options, const PeriodSafetyInput& in,
                                  const std::array<hw::MotionAxis*, 3>& axes) {
  SafetyVerdict v;
  const char* stop = nullptr;
  if (in.saturated) stop = "force sensor saturated (ADC at full scale)";
  if (const int sig = in.stop_signal) {
    stop = sig == SIGINT    ? "interrupted (SIGINT)"
           : sig == SIGTERM ? "terminated (SIGTERM)"
                            : "stop requested";
  }
  if (options.following_error_limit_mm > 0 && !stop) {
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(axes[a]->following_error_mm()) > options.following_error_limit_mm) {
        static constexpr const char* kWhat[3] = {"X axis: following error above its limit",
                                                 "Y axis: following error above its limit",
                                                 "Z axis: following error above its limit"};
        stop = kWhat[a];
        break;
      }
    }
  }
  if (const char* lost = in.log_failure; lost && !stop) {  // a threaded sink reports late
    stop = lost;
    v.log_failed = true;
  }
  for (int a = 0; a < 3 && !stop && options.max_tracking_error_mm > 0; ++a) {
    if (std::fabs(in.tracking_error_mm[a]) > options.max_tracking_error_mm) {  // NaN: no ref.
      static constexpr const char* kWhat[3] = {
          "X axis: tracking error above the limit (--max-tracking-error)",
          "Y axis: tracking error above the limit (--max-tracking-error)",
          "Z axis: tracking error above the limit (--max-tracking-error)"};
      stop = kWhat[a];
      v.tracking_axis = a;
      v.tracking_error_mm = in.tracking_error_mm[a];
    }
  }
  if (options.max_missed_deadlines > 0 && in.missed_streak >= options.max_missed_deadlines) {
    stop = "too many consecutive missed deadlines (the machine cannot keep the period)";
  }
  for (int c = 0; c < 2 && !stop; ++c) {
    if (in.force_required[c] && !std::isfinite(in.force_mn[c])) {
      stop = "force reading is not a number";
    } else if (std::isfinite(in.force_mn[c]) &&
               std::fabs(in.force_mn[c]) > options.force_limit_mn) {
      stop = c == 0 ? "lateral force above the force limit" : "normal force above the force limit";
    }
  }
  v.stop = stop;
  return v;
}

}  // namespace ipamacs::controller
