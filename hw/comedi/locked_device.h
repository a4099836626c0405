#pragma once
// A ComediDevice shared between threads: every operation of the wrapped device under one
// mutex. The analog servo axes run their loops in their own threads (encoder counter, AO)
// while the control loop reads the force channels' buffer from the same board; a comedi
// device (comedilib's handle, the software E-series) is not thread-safe, this makes it so.
// Each call holds the lock for one driver call only (microseconds).
//
//   auto shared = std::make_shared<LockedComediDevice>(open_daq_device("/dev/comedi0"));

#include <memory>
#include <mutex>
#include <string>

#include "hw/comedi/comedi_device.h"

namespace ipamacs::hw {

class LockedComediDevice final : public ComediDevice {
 public:
  explicit LockedComediDevice(std::unique_ptr<ComediDevice> device) : d_(std::move(device)) {}
  /// Runs f with the lock held (for operations of the wrapped device's own type, e.g. the
  /// software board's advance()).
  template <typename F>
  decltype(auto) call(F&& f) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return f();
  }

  const std::string& device_name() const override { return d_->device_name(); }
  std::string driver_name() const override {
    return call([&] { return d_->driver_name(); });
  }
  std::string board_name() const override {
    return call([&] { return d_->board_name(); });
  }
  unsigned n_subdevices() const override {
    return call([&] { return d_->n_subdevices(); });
  }
  SubdeviceType subdevice_type(unsigned s) const override {
    return call([&] { return d_->subdevice_type(s); });
  }
  std::uint32_t subdevice_flags(unsigned s) const override {
    return call([&] { return d_->subdevice_flags(s); });
  }
  unsigned n_channels(unsigned s) const override {
    return call([&] { return d_->n_channels(s); });
  }
  std::uint32_t maxdata(unsigned s, unsigned c) const override {
    return call([&] { return d_->maxdata(s, c); });
  }
  unsigned n_ranges(unsigned s, unsigned c) const override {
    return call([&] { return d_->n_ranges(s, c); });
  }
  ComediRange range(unsigned s, unsigned c, unsigned r) const override {
    return call([&] { return d_->range(s, c, r); });
  }
  std::size_t buffer_size_bytes(unsigned s) const override {
    return call([&] { return d_->buffer_size_bytes(s); });
  }
  std::uint32_t data_read(unsigned s, unsigned c, unsigned r, Aref a) override {
    return call([&] { return d_->data_read(s, c, r, a); });
  }
  void data_write(unsigned s, unsigned c, unsigned r, Aref a, std::uint32_t raw) override {
    call([&] { d_->data_write(s, c, r, a, raw); });
  }
  int command_test(ComediCommand& cmd) override {
    return call([&] { return d_->command_test(cmd); });
  }
  void command(const ComediCommand& cmd) override {
    call([&] { d_->command(cmd); });
  }
  void cancel(unsigned s) override {
    call([&] { d_->cancel(s); });
  }
  std::size_t read_buffer(unsigned s, std::uint32_t* out, std::size_t max) override {
    return call([&] { return d_->read_buffer(s, out, max); });
  }
  void configure_pulse_train(unsigned s, const PulseTrain& t) override {
    call([&] { d_->configure_pulse_train(s, t); });
  }
  void configure_quadrature_encoder(unsigned s, std::uint32_t initial) override {
    call([&] { d_->configure_quadrature_encoder(s, initial); });
  }
  void arm(unsigned s) override {
    call([&] { d_->arm(s); });
  }
  void disarm(unsigned s) override {
    call([&] { d_->disarm(s); });
  }
  void reset_counter(unsigned s) override {
    call([&] { d_->reset_counter(s); });
  }
  void dio_config(unsigned s, unsigned line, bool output) override {
    call([&] { d_->dio_config(s, line, output); });
  }
  void dio_write(unsigned s, unsigned line, bool high) override {
    call([&] { d_->dio_write(s, line, high); });
  }
  CalibrationResult apply_calibration(unsigned s, unsigned c, unsigned r, Aref a) override {
    return call([&] { return d_->apply_calibration(s, c, r, a); });
  }
  ComediConverter converter(unsigned s, unsigned c, unsigned r, ConversionDirection d) override {
    return call([&] { return d_->converter(s, c, r, d); });
  }

 private:
  std::unique_ptr<ComediDevice> d_;
  mutable std::mutex mutex_;
};

}  // namespace ipamacs::hw
