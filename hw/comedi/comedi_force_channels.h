#pragma once
// The two force channels (0 = lateral X, 1 = normal Z) on a comedi analog-input subdevice:
// hw::ForceChannels over a ComediDevice (the real board or the E-series double).
//
// start() applies the board's calibration to each channel (CalibrationResult in the report),
// takes the raw → volts converters, and starts one continuous hardware-timed command: both
// channels each scan, scan period round(1e9/rate_hz) ns on the card's clock. command_test()
// may adjust arguments (stages 3 and 4): accepted and reported (the actual rate if the scan
// period changed); any other stage fails with the stage's meaning. A subdevice without
// SDF_CMD_READ falls back to one data_read() per channel per read() call (time stamps from the
// clock passed in; the fallback's rate is how often read() is called).
//
// read(): never blocks. Sample k of the command has time t₀ + k·scan_period (t₀ = the clock's
// time at start(), scan_period the actual one), volts = converter(raw) [V] and saturated[c] =
// raw is 0 or maxdata (the ADC's end codes: the true value may lie anywhere beyond, so the
// number alone is not to be trusted). A scan split between two calls is reassembled. A buffer
// overrun throws ComediOverflowError naming the rate and the remedy (after the samples taken
// before it have been returned); the acquisition has then stopped. read() allocates nothing
// (but for the error's message).
//
// Tare: the force zero of a run is the controller's (ControlOptions::tare_s subtracts the
// mean voltage at rest, as on the simulated rig whose volts include the amplifier offset), so
// read() reports the channels' volts as measured. tare() serves the set-up before a run
// (docs/control_laws.md#execution-loop: amplifier reset, then the offsets): it pulses the
// amplifier-reset line if one is configured, drops the samples taken until then, averages the next
// n samples per channel and returns the offsets; with subtract_tare they are also subtracted from
// later read() volts (for uses outside the controller; saturation flags stay those of the raw
// codes).
//
// Errors: configuration against the board (channel, range not offered, aref not supported,
// not an AI subdevice) throws std::invalid_argument from start(); device failures ComediError.
//
//   ComediForceChannels force(*device, config, &clock);
//   ComediForceStartReport r = force.start();            // r.text(): calibration, rate
//   std::size_t n = force.read(samples, 64);

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hw/comedi/comedi_device.h"
#include "hw/interfaces.h"

namespace ipamacs::hw {

struct ComediForceChannel {
  unsigned channel = 0;
  double range_v = 10.0;  ///< the bipolar range ±range_v [V] (must be one the board offers)
  Aref aref = Aref::kDiff;
};

/// A DIO line pulsed high then low to reset (zero) the bridge amplifiers.
struct AmplifierResetConfig {
  unsigned dio_subdevice = 2;
  unsigned line = 0;
  double pulse_ms = 10.0;  ///< high time [ms]
};

struct ComediForceConfig {
  std::string device = "/dev/comedi0";  ///< for open_daq_device(); the channels take a device
  unsigned ai_subdevice = 0;
  /// 0 = lateral X, 1 = normal Z.
  std::array<ComediForceChannel, 2> channels{{{0, 10.0, Aref::kDiff}, {1, 10.0, Aref::kDiff}}};
  double rate_hz = 1000.0;         ///< scans per second (finite, > 0)
  std::size_t tare_samples = 100;  ///< tare() default
  std::optional<AmplifierResetConfig> amp_reset;
  bool subtract_tare = false;  ///< see the header comment
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

struct ComediForceStartReport {
  std::array<CalibrationResult, 2> calibration{CalibrationResult::kNoCalibrationFile,
                                               CalibrationResult::kNoCalibrationFile};
  std::array<ConverterSource, 2> converter{ConverterSource::kUncalibrated,
                                           ConverterSource::kUncalibrated};
  std::array<unsigned, 2> range_index{0, 0};
  bool buffered = true;  ///< false: the single-read fallback
  double requested_rate_hz = 0.0;
  double actual_rate_hz = 0.0;  ///< 1e9 / the scan period the card runs
  std::uint32_t scan_period_ns = 0;
  std::vector<std::string> notes;  ///< command_test adjustments, calibration advice
  /// A few lines for `ipamacs hw-info` and the run's start-up report.
  std::string text() const;
};

struct TareResult {
  std::array<double, 2> offset_v{0.0, 0.0};     ///< mean volts per channel
  std::size_t samples = 0;                      ///< per channel
  std::array<bool, 2> saturated{false, false};  ///< some tare sample was at an end code
};

class ComediForceChannels final : public ForceChannels {
 public:
  /// `device` and `clock` must outlive this object; clock nullptr: an own monotonic clock.
  ComediForceChannels(ComediDevice& device, ComediForceConfig config, Clock* clock = nullptr);
  ~ComediForceChannels() override;

  /// See the header comment. Throws std::invalid_argument or ComediError.
  ComediForceStartReport start();
  /// Cancels the command (if running). Never throws.
  void stop() noexcept;
  bool running() const { return running_; }

  std::size_t read(VoltageSample* out, std::size_t max) override;
  double sample_rate_hz() const override { return rate_hz_; }
  bool has_channel(int axis) const override { return axis == 0 || axis == 2; }

  /// Pulses the amplifier-reset line (if configured): high, pulse_ms on the clock, low.
  void reset_amplifier();
  /// See the header comment; n = 0 uses config.tare_samples. Waits on the clock.
  TareResult tare(std::size_t n = 0);
  const TareResult& last_tare() const { return tare_; }
  const ComediForceConfig& config() const { return config_; }

 private:
  VoltageSample make_sample(double t, const std::uint32_t* raw) const;
  std::string overflow_text() const;

  ComediDevice& device_;
  ComediForceConfig config_;
  std::unique_ptr<Clock> own_clock_;
  Clock* clock_;

  bool running_ = false;
  bool buffered_ = true;
  double rate_hz_;
  double scan_period_s_ = 0.0;
  double t0_s_ = 0.0;
  std::uint64_t next_scan_ = 0;
  std::array<ComediPolynomial, 2> to_volts_{};
  std::array<unsigned, 2> range_{0, 0};
  std::array<std::uint32_t, 2> maxdata_{0, 0};
  std::vector<std::uint32_t> raw_;  // preallocated at start()
  std::uint32_t pending_raw_ = 0;   // channel 0 of a scan whose channel 1 has not come yet
  bool has_pending_ = false;
  bool overflow_ = false;  // an overrun after the samples read() returned last
  std::size_t buffer_samples_ = 0;
  TareResult tare_;
  std::array<double, 2> subtract_v_{0.0, 0.0};
};

}  // namespace ipamacs::hw
