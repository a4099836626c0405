#include "model/dead_zone.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {

void DeadZone::validate() const {
  if (!std::isfinite(upper_v) || !std::isfinite(lower_v) || upper_v < 0.0 || lower_v > 0.0) {
    throw std::invalid_argument(
        "dead zone needs U- <= 0 <= U+ (got U+ = " + std::to_string(upper_v) +
        " V, U- = " + std::to_string(lower_v) + " V)");
  }
}

}  // namespace ipamacs::model
