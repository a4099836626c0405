#pragma once
// Bipolar ADC of the DAQ card (docs/model.md#force-sensor voltage path): mid-tread quantisation of
// ±range_v to 2^bits codes and saturation at the ends.
//
//   LSB  = 2·range / 2^bits                     (16 bit, ±10 V: 305.17578125 µV)
//   code = clamp(⌊U/LSB + ½⌋, −2^(bits−1), 2^(bits−1) − 1),   volts = code·LSB
//
// Mid-tread: 0 V reads code 0 and the code edges lie at (k ± ½)·LSB, an edge belonging to the
// upper code. The codes span [−range, +range − LSB], so the unclamped conversion covers
// [−range − ½LSB, +range − ½LSB). Outside that span the code is clamped and `saturated` is
// set: an unsaturated reading is within ½ LSB of the input, a saturated one at least ½ LSB
// off. Hence +range itself (and anything from range − ½LSB up) saturates at the top code,
// while −range reads the bottom code exactly. NaN reads code 0 with `saturated` set.
//
//   AdcParams adc;                        // 16 bit, ±10 V
//   AdcSample s = quantise(1.0, adc);     // code 3277, volts 1.000061..., not saturated

#include <cstdint>

namespace ipamacs::model {

struct AdcParams {
  int bits = 16;          ///< resolution, in [1, 32]
  double range_v = 10.0;  ///< bipolar full scale: input span ±range_v [V], > 0

  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
  /// Volts per code, 2·range_v / 2^bits.
  double lsb_v() const;
  /// Lowest code, −2^(bits−1).
  std::int32_t min_code() const;
  /// Highest code, 2^(bits−1) − 1.
  std::int32_t max_code() const;
};

struct AdcSample {
  std::int32_t code = 0;   ///< signed converter code
  double volts = 0.0;      ///< code·LSB [V]
  bool saturated = false;  ///< the code was clamped (input outside the convertible span, or NaN)
};

/// One conversion of `volts` [V]. Precondition: adc.validate() passed (not checked here).
/// Never throws.
AdcSample quantise(double volts, const AdcParams& adc) noexcept;

}  // namespace ipamacs::model
