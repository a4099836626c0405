#include "model/backlash.h"

#include <cmath>
#include <stdexcept>

namespace ipamacs::model {

PlayOperator::PlayOperator(double width, double initial_output)
    : half_width_(0.5 * width), output_(initial_output) {
  if (!(width >= 0.0) || !std::isfinite(width)) {
    throw std::invalid_argument("backlash width must be finite and >= 0");
  }
}

}  // namespace ipamacs::model
