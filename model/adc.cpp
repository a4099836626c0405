#include "model/adc.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {

void AdcParams::validate() const {
  if (bits < 1 || bits > 32) {
    throw std::invalid_argument("AdcParams.bits must be in [1, 32] (got " + std::to_string(bits) +
                                ")");
  }
  if (!std::isfinite(range_v) || !(range_v > 0.0)) {
    throw std::invalid_argument("AdcParams.range_v must be finite and > 0 (got " +
                                std::to_string(range_v) + ")");
  }
}

double AdcParams::lsb_v() const { return std::ldexp(2.0 * range_v, -bits); }

std::int32_t AdcParams::min_code() const {
  return static_cast<std::int32_t>(-std::ldexp(1.0, bits - 1));
}

std::int32_t AdcParams::max_code() const {
  return static_cast<std::int32_t>(std::ldexp(1.0, bits - 1) - 1.0);
}

AdcSample quantise(double volts, const AdcParams& adc) noexcept {
  const double lsb = adc.lsb_v();
  const double lo = -std::ldexp(1.0, adc.bits - 1);
  const double hi = std::ldexp(1.0, adc.bits - 1) - 1.0;
  const double ideal = std::floor(volts / lsb + 0.5);  // compared as double: no overflowing cast
  AdcSample s;
  if (std::isnan(ideal)) {
    s.code = 0;
    s.saturated = true;
  } else if (ideal < lo) {
    s.code = static_cast<std::int32_t>(lo);
    s.saturated = true;
  } else if (ideal > hi) {
    s.code = static_cast<std::int32_t>(hi);
    s.saturated = true;
  } else {
    s.code = static_cast<std::int32_t>(ideal);
  }
  s.volts = s.code * lsb;
  return s;
}

}  // namespace ipamacs::model
