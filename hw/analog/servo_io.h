#pragma once
// The I/O of one analog servo axis: a quadrature encoder counter in, an amplifier command
// voltage out. The analog stage drive (hw/analog/analog_axis.h) runs our trajectory
// generator and servo-filter replica on the host and talks to the amplifier only through
// this; the comedi backend implements it on a counter subdevice (quadrature mode) and an
// AO channel, the tests on the model's drive.
//
//   std::int64_t counts = io.read_encoder_counts();
//   io.write_command_v(2.5);

#include <cstdint>

namespace ipamacs::hw {

class ServoIo {
 public:
  virtual ~ServoIo() = default;
  /// The encoder count now (quadrature, ×4 decoded, signed; extended past the counter's
  /// width by the implementation). Throws std::runtime_error on a device error.
  virtual std::int64_t read_encoder_counts() = 0;
  /// Sets the amplifier command [V]; the implementation clips to ±command_limit_v() and
  /// converts with the board's range. Throws std::runtime_error on a device error.
  virtual void write_command_v(double volts) = 0;
  /// Largest |command| the output can give [V] (the AO range, e.g. 10 V).
  virtual double command_limit_v() const = 0;
  /// Sets the command to 0 V; never throws (the safe state on any error path).
  virtual void safe_off() noexcept = 0;
};

}  // namespace ipamacs::hw
