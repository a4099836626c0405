#pragma once
// The camera trigger (docs/model.md#rig, docs/control_laws.md#camera-trigger) on an NI
// general-purpose counter: hw::CameraTrigger as a hardware pulse train on the card's 20 MHz
// timebase (50 ns ticks), so the frames are timed by the card, not by the host.
//
//   period_ticks = round(20e6 / rate_hz),  high_ticks = round(period_ticks · duty),
//   low_ticks = period_ticks − high_ticks   (both in 1 … 2²⁴ − 1: the 24-bit load registers)
//
// start(rate, duration) checks the frame count against the frame limit (if the config has
// one; see below), programs the pulse train and arms the counter; the first rising edge comes
// initial_ticks (2 = 100 ns) after arming, which is taken as the edge at the start instant,
// like the simulated rig's trigger. Edge k is at t₀ + k·period_ticks·50 ns (the period the
// counter really runs, which differs from 1/rate by the rounding: 30 Hz → 666667 ticks →
// 33.33335 ms), for every edge before t₀ + duration. read_edges() moves the edges up to the
// clock's now; once now passes the end it disarms and resets the counter (output low), as
// stop() does. A rate too low or too high for the registers throws std::invalid_argument
// naming the range of rates; rate 0 starts nothing (and stops a running train).
//
// The camera's frame buffer (docs/control_laws.md#camera-trigger: rate × duration must fit the
// buffer reserved for the rate) is validated for every backend by controller::check_program()
// before a run starts, with controller::camera_buffer_samples(); hw/ may not depend on controller/,
// so this class takes the rule as an optional function (frame_limit) and, when given it, checks
// start() against it too.
//
// read_edges() never throws: a failure to stop the counter there is kept and thrown by the
// next stop() (the control program calls stop() after each pattern and reports its errors).
//
//   ComediCameraTrigger trigger(*device, {}, &clock);
//   trigger.start(50.0, 4.0);   // 400000-tick period, 200 frames

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "hw/comedi/comedi_device.h"
#include "hw/interfaces.h"

namespace ipamacs::hw {

struct ComediCameraConfig {
  unsigned counter_subdevice = 11;     ///< GPCT0 on ni_pcimio boards
  double duty = 0.5;                   ///< high fraction of the period, in (0, 1)
  double timebase_hz = 20e6;           ///< NI timebase 1
  std::uint32_t max_ticks = 0xFFFFFF;  ///< largest load-register value (24-bit counters)
  /// Frames the camera can take at a rate (docs/control_laws.md#camera-trigger); empty: not checked
  /// here.
  std::function<std::size_t(double rate_hz)> frame_limit;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The counter's programme for a rate; throws std::invalid_argument (with the rates that fit).
PulseTrain camera_pulse_train(const ComediCameraConfig& config, double rate_hz);

class ComediCameraTrigger final : public CameraTrigger {
 public:
  /// `device` and `clock` must outlive this object; clock nullptr: an own monotonic clock.
  ComediCameraTrigger(ComediDevice& device, ComediCameraConfig config, Clock* clock = nullptr);
  ~ComediCameraTrigger() override;

  void start(double rate_hz, double duration_s) override;
  void stop() override;
  std::size_t read_edges(double* out, std::size_t max) override;

  bool running() const { return running_; }
  /// The programme of the last start() (ticks of 50 ns).
  const PulseTrain& pulse_train() const { return train_; }
  /// The edge spacing the counter runs [s].
  double period_s() const { return period_s_; }

 private:
  void halt();

  ComediDevice& device_;
  ComediCameraConfig config_;
  std::unique_ptr<Clock> own_clock_;
  Clock* clock_;
  PulseTrain train_;
  bool running_ = false;  // counter armed
  bool edges_pending_ = false;
  double t0_s_ = 0.0, end_s_ = 0.0, period_s_ = 0.0;
  std::int64_t next_edge_ = 0;
  std::string stop_error_;
};

}  // namespace ipamacs::hw
