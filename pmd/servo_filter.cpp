#include "pmd/servo_filter.h"

#include <limits>
#include <stdexcept>
#include <string>

namespace ipamacs::pmd {
namespace {

__extension__ typedef __int128 Int128;  // GCC/Clang extension; wide enough for every product

void check_range(std::int64_t value, std::int64_t lo, std::int64_t hi, const char* name) {
  if (value < lo || value > hi) {
    throw std::invalid_argument(std::string("ServoGains: ") + name + " = " + std::to_string(value) +
                                " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                "]");
  }
}

Int128 clamp_abs(Int128 x, Int128 limit) { return x > limit ? limit : x < -limit ? -limit : x; }

}  // namespace

void ServoGains::validate() const {
  constexpr std::int64_t kMaxGain = std::numeric_limits<std::int32_t>::max();
  check_range(kp, 0, kMaxGain, "kp");
  check_range(ki, 0, kMaxGain, "ki");
  check_range(kd, 0, kMaxGain, "kd");
  check_range(kvff, 0, kMaxGain, "kvff");
  check_range(kaff, 0, kMaxGain, "kaff");
  check_range(kout, 0, kFixedOne, "kout");
  check_range(bias, -kMaxMotorCommand, kMaxMotorCommand, "bias");
  check_range(integration_limit, 0, std::numeric_limits<std::int64_t>::max(), "integration_limit");
  check_range(output_limit, 0, kMaxMotorCommand, "output_limit");
}

ServoFilter::ServoFilter(const ServoGains& gains) : gains_(gains) { gains_.validate(); }

void ServoFilter::set_gains(const ServoGains& gains) {
  gains.validate();
  gains_ = gains;
  integral_ = static_cast<std::int64_t>(clamp_abs(integral_, gains_.integration_limit));
}

void ServoFilter::reset() { integral_ = previous_error_ = last_output_raw_ = 0; }

std::int16_t ServoFilter::update(std::int64_t error_counts, Fixed16 commanded_velocity,
                                 Fixed16 commanded_accel) {
  const Int128 e = error_counts;
  integral_ = static_cast<std::int64_t>(clamp_abs(integral_ + e, gains_.integration_limit));
  Int128 m = gains_.kp * e + gains_.kd * (e - previous_error_) +
             gains_.ki * Int128{integral_} / 256 +
             gains_.kvff * Int128{commanded_velocity} / (4 * kFixedOne) +
             gains_.kaff * Int128{commanded_accel} / (8 * kFixedOne);
  m = m * gains_.kout / kFixedOne + gains_.bias;
  previous_error_ = error_counts;
  constexpr std::int64_t kMax64 = std::numeric_limits<std::int64_t>::max();
  last_output_raw_ = static_cast<std::int64_t>(clamp_abs(m, kMax64));
  return static_cast<std::int16_t>(clamp_abs(m, gains_.output_limit));
}

}  // namespace ipamacs::pmd
