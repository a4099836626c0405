#pragma once
// Input dead zone of the armature voltage (docs/model.md#drive):
//
//   dz(U) = U − U₊  for U ≥ U₊
//           U − U₋  for U ≤ U₋        (U₋ ≤ 0 ≤ U₊)
//           0       otherwise
//
// The element is continuous with kinks at U₊ and U₋; a solver that feeds it a
// time-varying voltage stops at those edges (see LeadscrewDrive). U₊ = U₋ = 0
// turns it off.
//
//   DeadZone dz{.upper_v = 0.3, .lower_v = -0.3};
//   double u_eff = dz.apply(1.0);  // 0.7 V

namespace ipamacs::model {

struct DeadZone {
  double upper_v = 0.0;  ///< U₊ [V], ≥ 0
  double lower_v = 0.0;  ///< U₋ [V], ≤ 0

  /// Throws std::invalid_argument unless lower_v ≤ 0 ≤ upper_v (finite).
  void validate() const;
  /// dz(U) [V].
  double apply(double u_v) const {
    if (u_v >= upper_v) return u_v - upper_v;
    if (u_v <= lower_v) return u_v - lower_v;
    return 0.0;
  }
};

}  // namespace ipamacs::model
