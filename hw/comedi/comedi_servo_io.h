#pragma once
// The I/O of one analog servo axis on a comedi board (hw::ServoIo): the quadrature encoder on
// a counter subdevice, the amplifier command on an analog-output channel.
//
// Encoder: the counter is set up for quadrature ×4 at construction (count 0) and armed. Its
// register is `counter_bits` wide (24 on NI E-series GPCTs and the 660x); every read takes the
// signed difference to the previous reading modulo 2^bits and adds it to a 64-bit count, so the
// count is continuous across register wrap-around as long as the encoder moves less than
// 2^(bits−1) counts between two reads (8.4 million: never at servo rates).
// Output: volts → raw through the board's from-physical converter of the bipolar range
// ±range_v (E-series AO: ±10 V, 12 bit), after clipping at ±range_v. safe_off() writes 0 V and
// never throws; the destructor calls it and disarms the counter.
//
//   ComediServoIo io(*device, ComediServoIoConfig{});   // GPCT1, AO 0, ±10 V
//   AnalogAxis x(io, AnalogAxisOptions::for_stage(stage, counts_per_mm));

#include <cstdint>

#include "hw/analog/servo_io.h"
#include "hw/comedi/comedi_device.h"

namespace ipamacs::hw {

struct ComediServoIoConfig {
  unsigned counter_subdevice = 12;  ///< GPCT1 on an E-series board (GPCT0 = 11: the camera)
  unsigned ao_subdevice = 1;
  unsigned ao_channel = 0;
  double range_v = 10.0;  ///< the AO range ±range_v (must exist on the channel)
  unsigned counter_bits = 24;
};

class ComediServoIo final : public ServoIo {
 public:
  /// Configures and arms the counter, writes 0 V. Throws ComediError / std::invalid_argument
  /// (no such range, not a counter, not an AO subdevice).
  ComediServoIo(ComediDevice& device, const ComediServoIoConfig& config);
  ~ComediServoIo() override;
  ComediServoIo(const ComediServoIo&) = delete;
  ComediServoIo& operator=(const ComediServoIo&) = delete;

  std::int64_t read_encoder_counts() override;
  void write_command_v(double volts) override;
  double command_limit_v() const override { return config_.range_v; }
  void safe_off() noexcept override;

 private:
  ComediDevice& device_;
  ComediServoIoConfig config_;
  unsigned range_ = 0;
  std::uint32_t maxdata_ = 0;
  ComediPolynomial from_volts_;
  std::uint32_t last_register_ = 0;
  std::int64_t count_ = 0;
};

}  // namespace ipamacs::hw
