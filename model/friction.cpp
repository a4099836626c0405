#include "model/friction.h"

#include <cmath>
#include <stdexcept>

namespace ipamacs::model {

void FrictionParams::validate() const {
  if (!(viscous_nm_s_per_rad >= 0.0) || !(coulomb_nm >= 0.0) || !(static_nm >= 0.0) ||
      !std::isfinite(viscous_nm_s_per_rad + coulomb_nm + static_nm)) {
    throw std::invalid_argument("friction coefficients must be finite and >= 0");
  }
  if (static_nm < coulomb_nm) {
    throw std::invalid_argument("static friction must be >= Coulomb friction");
  }
}

}  // namespace ipamacs::model
