// Incremental motor-shaft encoder of a leadscrew stage (docs/model.md#rig,
// docs/model.md#reference-values).
#ifndef IPAMACS_PMD_ENCODER_H_
#define IPAMACS_PMD_ENCODER_H_

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace ipamacs::pmd {

/// Quadrature encoder on the motor shaft, counting from the angle at which it was zeroed:
///   counts = ⌊θ / 2π · counts_per_rev⌋   (θ: motor angle [rad], floor: a count is registered
///                                         only once its edge has been passed)
///   x [mm] = counts / (counts_per_rev · pitch_rev_per_mm)
/// Reference rig: 4000 counts/rev and 2 rev/mm give 8000 counts/mm = 0.125 µm per count.
/// Both parameters must be > 0 (the constructor throws std::invalid_argument otherwise).
///
/// Example:
///   Encoder enc;                                // 4000 counts/rev, 2 rev/mm
///   double x_mm = enc.counts_to_mm(enc.counts(theta_rad));
class Encoder {
 public:
  explicit Encoder(std::int32_t counts_per_rev = 4000, double pitch_rev_per_mm = 2.0)
      : counts_per_rev_(counts_per_rev), pitch_rev_per_mm_(pitch_rev_per_mm) {
    if (counts_per_rev <= 0) throw std::invalid_argument("Encoder: counts_per_rev must be > 0");
    if (!(pitch_rev_per_mm > 0.0) || !std::isfinite(pitch_rev_per_mm)) {
      throw std::invalid_argument("Encoder: pitch_rev_per_mm must be finite and > 0");
    }
  }

  /// Count reading at motor angle theta_rad.
  std::int64_t counts(double theta_rad) const {
    return static_cast<std::int64_t>(std::floor(theta_rad * counts_per_rev_ / kTwoPi));
  }

  /// Carriage travel [mm] of a count reading (motor side, i.e. without backlash).
  double counts_to_mm(std::int64_t counts) const {
    return static_cast<double>(counts) / counts_per_mm();
  }

  double counts_per_mm() const { return counts_per_rev_ * pitch_rev_per_mm_; }
  double mm_per_count() const { return 1.0 / counts_per_mm(); }
  std::int32_t counts_per_rev() const { return counts_per_rev_; }
  double pitch_rev_per_mm() const { return pitch_rev_per_mm_; }

 private:
  static constexpr double kTwoPi = 6.283185307179586476925286766559;

  std::int32_t counts_per_rev_;
  double pitch_rev_per_mm_;
};

}  // namespace ipamacs::pmd

#endif  // IPAMACS_PMD_ENCODER_H_
