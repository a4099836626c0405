// PMD motion-processor units: counts, servo cycles and 16.16 fixed point (docs/model.md#tg,
// docs/model.md#reference-values).
#ifndef IPAMACS_PMD_UNITS_H_
#define IPAMACS_PMD_UNITS_H_

#include <cmath>
#include <cstdint>

namespace ipamacs::pmd {

/// Scale between user units (mm, s) and the chip's integer units (counts, servo cycles).
/// The defaults are the reference rig: 4000 counts/rev × 2 rev/mm = 8000 counts/mm, and a
/// 409.6 µs servo cycle with four axes enabled. Both fields must be > 0 (not checked here).
struct PmdUnits {
  double counts_per_mm = 8000.0;
  double cycle_s = 409.6e-6;
};

/// 16.16 fixed point held in 64 bits: raw = real · 65536. Positions use it as 48.16 (1/65536
/// count), velocities as counts/cycle and accelerations as counts/cycle².
using Fixed16 = std::int64_t;
constexpr std::int64_t kFixedOne = 65536;

// Conversions round to the nearest representable value (halves away from zero). Example:
//   PmdUnits u;  Fixed16 v = velocity_to_fixed(15.0, u);  // 49.152 counts/cycle = 3221225
//   double mm_s = fixed_to_velocity(v, u);                  // 15.0 (to within 1/65536 count)

/// Position [mm] → counts: round(mm · counts_per_mm).
inline std::int64_t mm_to_counts(double mm, const PmdUnits& u) {
  return std::llround(mm * u.counts_per_mm);
}

/// Counts → position [mm].
inline double counts_to_mm(std::int64_t counts, const PmdUnits& u) {
  return static_cast<double>(counts) / u.counts_per_mm;
}

/// Velocity [mm/s] → Fixed16 counts/cycle: round(v · counts_per_mm · cycle_s · 65536).
inline Fixed16 velocity_to_fixed(double mm_per_s, const PmdUnits& u) {
  return std::llround(mm_per_s * u.counts_per_mm * u.cycle_s * kFixedOne);
}

/// Fixed16 counts/cycle → velocity [mm/s].
inline double fixed_to_velocity(Fixed16 v, const PmdUnits& u) {
  return static_cast<double>(v) / kFixedOne / (u.counts_per_mm * u.cycle_s);
}

/// Acceleration [mm/s²] → Fixed16 counts/cycle²: round(a · counts_per_mm · cycle_s² · 65536).
inline Fixed16 accel_to_fixed(double mm_per_s2, const PmdUnits& u) {
  return std::llround(mm_per_s2 * u.counts_per_mm * u.cycle_s * u.cycle_s * kFixedOne);
}

/// Fixed16 counts/cycle² → acceleration [mm/s²].
inline double fixed_to_accel(Fixed16 a, const PmdUnits& u) {
  return static_cast<double>(a) / kFixedOne / (u.counts_per_mm * u.cycle_s * u.cycle_s);
}

}  // namespace ipamacs::pmd

#endif  // IPAMACS_PMD_UNITS_H_
