#include "model/command_path.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ipamacs::model {

CommandPath::CommandPath(const CommandPathParams& p) : params_(p), rng_(p.seed) {
  if (!(p.latency_s >= 0.0) || !std::isfinite(p.latency_s)) {
    throw std::invalid_argument("command_path.latency_s must be >= 0 s and finite");
  }
  if (!(p.jitter_s >= 0.0) || !std::isfinite(p.jitter_s)) {
    throw std::invalid_argument("command_path.jitter_s must be >= 0 s and finite");
  }
  if (!(p.cycle_s > 0.0) || !std::isfinite(p.cycle_s)) {
    throw std::invalid_argument("the servo cycle must be > 0 s and finite");
  }
}

bool CommandPath::immediate() const {
  return params_.latency_s == 0.0 && params_.jitter_s == 0.0 && hold_until_s_ < 0.0;
}

double CommandPath::schedule(double t, bool exempt) {
  if (!std::isfinite(t)) throw std::invalid_argument("command issue time must be finite");
  double a = t + params_.latency_s;
  if (params_.jitter_s > 0.0) {
    // Our own uniform from the top 53 bits: std::uniform_real_distribution is
    // implementation-defined, this is the same on every standard library.
    const double xi = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    a += params_.jitter_s * xi;
  }
  a = std::max(a, last_arrival_s_);
  last_arrival_s_ = a;
  if (!exempt && t < hold_until_s_) a = std::max(a, hold_until_s_);
  // The first cycle start at or after a; a time already on a cycle start (within rounding of
  // the cycle count) stays there.
  const double c = params_.cycle_s;
  const double n = std::ceil(a / c - 1e-9);
  return n * c;
}

}  // namespace ipamacs::model
