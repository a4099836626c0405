#include "hw/comedi/comedi_servo_io.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace ipamacs::hw {

ComediServoIo::ComediServoIo(ComediDevice& device, const ComediServoIoConfig& config)
    : device_(device), config_(config) {
  if (config_.counter_bits < 2 || config_.counter_bits > 32) {
    throw std::invalid_argument("counter_bits must be 2 … 32");
  }
  const std::string name = device_.device_name();
  if (config_.counter_subdevice >= device_.n_subdevices() ||
      device_.subdevice_type(config_.counter_subdevice) != SubdeviceType::kCounter) {
    throw std::invalid_argument(name + ": subdevice " + std::to_string(config_.counter_subdevice) +
                                " is not a counter (the encoder needs one; E-series: 11 or 12)");
  }
  if (config_.ao_subdevice >= device_.n_subdevices() ||
      device_.subdevice_type(config_.ao_subdevice) != SubdeviceType::kAnalogOutput) {
    throw std::invalid_argument(name + ": subdevice " + std::to_string(config_.ao_subdevice) +
                                " is not an analog output (E-series: 1)");
  }
  if (config_.ao_channel >= device_.n_channels(config_.ao_subdevice)) {
    throw std::invalid_argument(name + ": analog output channel " +
                                std::to_string(config_.ao_channel) + " does not exist (" +
                                std::to_string(device_.n_channels(config_.ao_subdevice)) +
                                " channels)");
  }
  if (!find_bipolar_range(device_, config_.ao_subdevice, config_.ao_channel, config_.range_v,
                          &range_)) {
    throw std::invalid_argument(name + ": analog output channel " +
                                std::to_string(config_.ao_channel) + " has no range ±" +
                                std::to_string(config_.range_v) + " V");
  }
  maxdata_ = device_.maxdata(config_.ao_subdevice, config_.ao_channel);
  from_volts_ = device_
                    .converter(config_.ao_subdevice, config_.ao_channel, range_,
                               ConversionDirection::kFromPhysical)
                    .polynomial;
  write_command_v(0.0);
  device_.configure_quadrature_encoder(config_.counter_subdevice, 0);
  device_.arm(config_.counter_subdevice);
  last_register_ = device_.read_counter(config_.counter_subdevice);
}

ComediServoIo::~ComediServoIo() {
  safe_off();
  try {
    device_.disarm(config_.counter_subdevice);
  } catch (...) {  // nothing more to do on the way out
  }
}

std::int64_t ComediServoIo::read_encoder_counts() {
  const std::uint32_t reg = device_.read_counter(config_.counter_subdevice);
  const std::uint64_t modulus = std::uint64_t{1} << config_.counter_bits;
  const std::uint64_t mask = modulus - 1;
  std::uint64_t diff = (static_cast<std::uint64_t>(reg) - last_register_) & mask;
  std::int64_t step = static_cast<std::int64_t>(diff);
  if (diff >= modulus / 2) step -= static_cast<std::int64_t>(modulus);
  last_register_ = reg;
  count_ += step;
  return count_;
}

void ComediServoIo::write_command_v(double volts) {
  const double v = std::clamp(volts, -config_.range_v, config_.range_v);
  const std::uint32_t raw = from_volts_.from_physical(v, maxdata_);
  device_.data_write(config_.ao_subdevice, config_.ao_channel, range_, Aref::kGround, raw);
}

void ComediServoIo::safe_off() noexcept {
  try {
    write_command_v(0.0);
  } catch (...) {  // the amplifier's own enable/limit is the last line; nothing to add here
  }
}

}  // namespace ipamacs::hw
