#pragma once
// The seam between ipamacs and a comedi DAQ board: the few operations the force channels, the
// camera trigger and the analog servo I/O need, as an abstract class. Two implementations:
// comedilib_device.h (the real board through comedilib; the only place comedilib is included)
// and testing/eseries_double.h (a PCI-6035E in software, for tests and `device = "double:…"`).
//
// Vocabulary is comedi's: a device has subdevices (AI, AO, DIO, counters, …) numbered from 0;
// a subdevice has channels; a channel has ranges (index → [min, max] in a unit) and a maxdata
// (largest raw code: 65535 for a 16-bit ADC). A "command" is a hardware-timed acquisition that
// fills the subdevice's buffer on the card's clock; buffered samples are raw codes, channel by
// channel in command order, scan after scan.
//
// Conversion raw → physical goes through a ComediPolynomial (comedi's comedi_polynomial_t):
//   y = Σ_{i=0..order} c_i · (x − x0)^i
// (x the raw code, x0 the expansion origin; the reverse direction swaps roles). A hardware-
// calibrated board (E-series: caldacs trimmed by comedi_apply_calibration) converts linearly
// from its range, y = min + x·(max − min)/maxdata; a soft-calibrated board (M-series) has a
// polynomial per channel and range from its calibration file.
//
// Errors: every operation throws ComediError (what(): device, the call, the driver's text);
// a buffer overrun during a command throws ComediOverflowError. Not thread-safe.
//
//   std::unique_ptr<ComediDevice> dev = open_comedi_device("/dev/comedi0");
//   ComediPolynomial p = dev->converter(0, 0, 0, ConversionDirection::kToPhysical).polynomial;
//   double volts = p.to_physical(dev->data_read(0, 0, 0));   // AI 0, ±10 V

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace ipamacs::hw {

/// A failed device operation. what() is "<device>: <call>: <reason>".
class ComediError : public std::runtime_error {
 public:
  ComediError(std::string device, std::string call, const std::string& reason)
      : std::runtime_error(device + ": " + call + ": " + reason),
        device_(std::move(device)),
        call_(std::move(call)) {}
  const std::string& device() const { return device_; }
  const std::string& call() const { return call_; }

 private:
  std::string device_, call_;
};

/// Samples were lost: the card filled its buffer faster than the host read it.
class ComediOverflowError : public ComediError {
 public:
  using ComediError::ComediError;
};

/// Subdevice kinds, numbered as comedi's COMEDI_SUBD_* (checked in comedilib_device.cpp).
enum class SubdeviceType : int {
  kUnused = 0,
  kAnalogInput,
  kAnalogOutput,
  kDigitalInput,
  kDigitalOutput,
  kDigitalIo,
  kCounter,
  kTimer,
  kMemory,
  kCalibration,
  kProcessor,
  kSerial,
  kPwm,
};
/// "analog input", "counter", …
const char* subdevice_type_name(SubdeviceType type);

/// Subdevice flags: the values of comedi's SDF_* bits (checked in comedilib_device.cpp).
enum SubdeviceFlag : std::uint32_t {
  kSdfBusy = 0x0001,
  kSdfCmd = 0x1000,
  kSdfSoftCalibrated = 0x2000,
  kSdfCmdWrite = 0x4000,
  kSdfCmdRead = 0x8000,
  kSdfReadable = 0x00010000,
  kSdfWritable = 0x00020000,
  kSdfGround = 0x00100000,
  kSdfCommon = 0x00200000,
  kSdfDiff = 0x00400000,
  kSdfOther = 0x00800000,
  kSdfRunning = 0x08000000,
  kSdfLsampl = 0x10000000,
};

/// Analog reference of a channel, numbered as comedi's AREF_*.
enum class Aref : unsigned { kGround = 0, kCommon = 1, kDiff = 2, kOther = 3 };
/// "ground", "common", "diff", "other".
const char* aref_name(Aref aref);
/// The SubdeviceFlag that says a subdevice supports `aref`.
std::uint32_t aref_flag(Aref aref);

enum class RangeUnit : unsigned { kVolt = 0, kMilliampere = 1, kNone = 2 };

struct ComediRange {
  double min = 0.0;
  double max = 0.0;
  RangeUnit unit = RangeUnit::kVolt;
};
/// "±10 V", "0 … 5 V", "±20 mA".
std::string describe_range(const ComediRange& range);

/// comedi_polynomial_t: y = Σ c_i·(x − expansion_origin)^i for i = 0..order (order ≤ 3).
struct ComediPolynomial {
  static constexpr unsigned kMaxOrder = 3;
  std::array<double, kMaxOrder + 1> coefficients{};
  double expansion_origin = 0.0;
  unsigned order = 1;
  /// Horner evaluation; raw → physical for a to-physical polynomial.
  double to_physical(std::uint32_t raw) const;
  /// Evaluation, rounding (half up) and clipping to [0, maxdata]; for a from-physical polynomial.
  std::uint32_t from_physical(double value, std::uint32_t maxdata) const;
};
/// comedi's linear conversions from a range: raw → physical y = min + raw·(max − min)/maxdata,
/// and its inverse raw = (y − min)·maxdata/(max − min).
ComediPolynomial linear_to_physical(const ComediRange& range, std::uint32_t maxdata);
ComediPolynomial linear_from_physical(const ComediRange& range, std::uint32_t maxdata);

enum class ConversionDirection { kToPhysical, kFromPhysical };

/// Where a converter comes from.
enum class ConverterSource {
  kHardwareCalibrated,  ///< linear from the range; the board's caldacs do the calibration
  kSoftCalibrated,      ///< the board's calibration file (soft-calibrated boards)
  kUncalibrated,        ///< linear from the range, no calibration known
};
struct ComediConverter {
  ComediPolynomial polynomial;
  ConverterSource source = ConverterSource::kUncalibrated;
};

/// What apply_calibration() did.
enum class CalibrationResult {
  kApplied,           ///< hardware calibration (caldac values) written from the calibration file
  kSoftwareOnly,      ///< soft-calibrated subdevice: nothing to write; use converter()
  kNoCalibrationFile  ///< hardware-calibrated board without a calibration file (run
                      ///< comedi_calibrate)
};

/// One entry of a command's channel list.
struct ChannelSpec {
  unsigned channel = 0;
  unsigned range = 0;
  Aref aref = Aref::kGround;
};

/// A hardware-timed acquisition on an input subdevice (comedi_cmd with start TRIG_NOW,
/// scan_begin TRIG_TIMER, convert TRIG_TIMER, scan_end TRIG_COUNT = channel count, stop
/// TRIG_NONE or TRIG_COUNT). Trivially copyable.
struct ComediCommand {
  static constexpr std::size_t kMaxChannels = 16;
  unsigned subdevice = 0;
  std::array<ChannelSpec, kMaxChannels> channels{};
  std::size_t n_channels = 0;
  std::uint32_t scan_period_ns = 1000000;  ///< one scan (all channels) every … [ns]
  std::uint32_t convert_period_ns = 0;     ///< between channels in a scan [ns]; 0: the fastest
  bool continuous = true;                  ///< false: stop after stop_scans scans
  std::uint32_t stop_scans = 0;
  /// Appends a channel; throws std::length_error beyond kMaxChannels.
  void add(const ChannelSpec& spec);
};

/// Outcome of command_test(): comedi's stage number (0 = valid as is).
enum CommandTestStage : int {
  kCommandValid = 0,
  kCommandBadSources = 1,     ///< a trigger source is not supported
  kCommandBadSourceMix = 2,   ///< sources incompatible with each other
  kCommandArgAdjusted = 3,    ///< an argument was out of range and has been changed
  kCommandArgRounded = 4,     ///< an argument was adjusted to what the timers can do
  kCommandBadChannelList = 5  ///< the channel list is not allowed
};
/// "the channel list is not allowed (stage 5)", …
std::string command_test_text(int stage);

/// A pulse train on a counter: the output starts low, rises after initial_ticks, then stays
/// high_ticks and low_ticks alternately (ticks of the counter's timebase).
struct PulseTrain {
  std::uint32_t initial_ticks = 2;
  std::uint32_t high_ticks = 0;
  std::uint32_t low_ticks = 0;
  double timebase_ns = 50.0;  ///< E-series timebase 1: 20 MHz
};

class ComediDevice {
 public:
  virtual ~ComediDevice() = default;
  ComediDevice() = default;
  ComediDevice(const ComediDevice&) = delete;
  ComediDevice& operator=(const ComediDevice&) = delete;

  /// The device node ("/dev/comedi0") or the double's name ("double:ni-6035e").
  virtual const std::string& device_name() const = 0;
  virtual std::string driver_name() const = 0;  ///< "ni_pcimio"
  virtual std::string board_name() const = 0;   ///< "pci-6035e"

  virtual unsigned n_subdevices() const = 0;
  virtual SubdeviceType subdevice_type(unsigned subdevice) const = 0;
  /// SubdeviceFlag bits.
  virtual std::uint32_t subdevice_flags(unsigned subdevice) const = 0;
  virtual unsigned n_channels(unsigned subdevice) const = 0;
  virtual std::uint32_t maxdata(unsigned subdevice, unsigned channel) const = 0;
  virtual unsigned n_ranges(unsigned subdevice, unsigned channel) const = 0;
  virtual ComediRange range(unsigned subdevice, unsigned channel, unsigned range) const = 0;
  /// Size of the subdevice's streaming buffer [bytes]; 0 if it has none.
  virtual std::size_t buffer_size_bytes(unsigned subdevice) const = 0;
  /// Bytes per buffered sample (2, or 4 for kSdfLsampl subdevices).
  std::size_t sample_bytes(unsigned subdevice) const {
    return (subdevice_flags(subdevice) & kSdfLsampl) ? 4 : 2;
  }

  // Single-sample I/O (comedi_data_read / comedi_data_write).
  virtual std::uint32_t data_read(unsigned subdevice, unsigned channel, unsigned range,
                                  Aref aref = Aref::kGround) = 0;
  virtual void data_write(unsigned subdevice, unsigned channel, unsigned range, Aref aref,
                          std::uint32_t raw) = 0;

  // Commands. command_test() may change `command` (stages 3 and 4) and returns the stage; a
  // subdevice without command support throws. command() starts it (throws if invalid or busy).
  virtual int command_test(ComediCommand& command) = 0;
  virtual void command(const ComediCommand& command) = 0;
  virtual void cancel(unsigned subdevice) = 0;
  /// Moves up to `max` raw samples of the running (or just finished) command into `out` without
  /// blocking; returns their number (0: none yet, or the command has ended and all were read).
  /// Throws ComediOverflowError once the samples buffered before an overrun have been read.
  virtual std::size_t read_buffer(unsigned subdevice, std::uint32_t* out, std::size_t max) = 0;

  // Counters (NI general-purpose counters: channel 0 the count, 1 and 2 the load registers).
  virtual void configure_pulse_train(unsigned subdevice, const PulseTrain& train) = 0;
  /// Quadrature ×4 with hardware up/down, count set to `initial`. Boards whose counters have no
  /// quadrature decoder (E-series) count SOURCE edges in the direction of the UP_DOWN pin.
  virtual void configure_quadrature_encoder(unsigned subdevice, std::uint32_t initial) = 0;
  virtual void arm(unsigned subdevice) = 0;
  virtual void disarm(unsigned subdevice) = 0;
  /// Disarms, clears the count and drives the output low.
  virtual void reset_counter(unsigned subdevice) = 0;
  std::uint32_t read_counter(unsigned subdevice) { return data_read(subdevice, 0, 0); }

  // Digital lines.
  virtual void dio_config(unsigned subdevice, unsigned line, bool output) = 0;
  virtual void dio_write(unsigned subdevice, unsigned line, bool high) = 0;

  // Calibration.
  virtual CalibrationResult apply_calibration(unsigned subdevice, unsigned channel, unsigned range,
                                              Aref aref) = 0;
  virtual ComediConverter converter(unsigned subdevice, unsigned channel, unsigned range,
                                    ConversionDirection direction) = 0;
};

/// The bipolar range ±range_v (within 1e-6 relative) of a channel, if it has one.
bool find_bipolar_range(const ComediDevice& device, unsigned subdevice, unsigned channel,
                        double range_v, unsigned* index);

}  // namespace ipamacs::hw
