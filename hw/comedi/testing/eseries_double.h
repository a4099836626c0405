#pragma once
// A National Instruments PCI-6035E as the ni_pcimio driver presents it, in software: the
// ComediDevice that tests (and `device = "double:ni-6035e"` in a rig file) use instead of a
// card. Time is simulated: nothing happens until the test calls advance(seconds).
//
// Subdevices (as ni_pcimio numbers them for a 6035E):
//    0 AI   16 channels, 16 bit (maxdata 65535), ranges ±10, ±5, ±0.5, ±0.05 V,
//           aref ground/common/diff/other, commands (SDF_CMD_READ), 64 KiB buffer
//    1 AO   2 channels, 12 bit (maxdata 4095), ±10 V
//    2 DIO  8 lines
//    3, 4, 8 unused; 5 calibration (caldacs); 6 EEPROM (memory); 7 PFI (DIO, 10 lines);
//    9 serial; 10 RTSI (DIO, 7 lines)
//   11, 12 GPCT0/1: counters, 24 bit (maxdata 0xFFFFFF), channels count / load A / load B
//   13 frequency output (counter, 4 bit)
//
// Inputs: each AI channel reads a settable signal u(t) [V] (default 0). A conversion at time t
// quantises like comedi's linear range conversion, raw = round((u − min)·maxdata/(max − min)),
// clipped to [0, maxdata] (saturated codes 0 and maxdata). A command samples scan k at
// t₀ + k·scan_period (t₀ the time command() was called; exactly even spacing on the card's
// clock) and channel i of the scan at t₀ + k·scan_period + i·convert_period; each conversion
// enters the buffer once its time has come (≤ the simulated time), so a scan can be split. The
// buffer holds buffer_size_bytes/2 samples; a sample that does not fit stops the command with an
// overrun: read_buffer() returns what was buffered, then throws ComediOverflowError (as comedi
// does).
//
// Calibration: hardware-calibrated. apply_calibration() writes the caldacs (logged) and returns
// kApplied when the double has a calibration file (set_calibration_file(true)), otherwise
// kNoCalibrationFile; converters are linear from the range (kHardwareCalibrated).
//
// Faults on request: command_test() answering a stage (reject_commands), no command support on
// AI (set_command_support(false): the single-read fallback), a failing call (fail("dio_write",
// "Input/output error")). Every operation but the per-sample ones is logged (log(), plus typed
// records for commands and DIO writes); data_read and data_write, which a servo loop calls
// every tick, are only counted (data_reads(), data_writes(), ao_raw()): they allocate nothing
// and add nothing. The records keep the last kRecordCapacity entries each, so a long run on
// the software board (`device = "double:ni-6035e"`) grows nothing without bound.
//
//   ESeriesDouble card;
//   card.set_signal(0, [](double t) { return 2.0 * t; });
//   card.advance(0.01);   // 10 ms of simulated time

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hw/comedi/comedi_device.h"
#include "hw/interfaces.h"

namespace ipamacs::hw {

class ESeriesDouble final : public ComediDevice {
 public:
  static constexpr unsigned kAi = 0, kAo = 1, kDio = 2, kCalibration = 5, kGpct0 = 11, kGpct1 = 12,
                            kFrequencyOutput = 13;
  static constexpr std::size_t kAiBufferBytes = 64 * 1024;
  static constexpr std::uint32_t kMinConvertNs = 5000;  ///< 200 kS/s aggregate
  static constexpr std::uint32_t kMinScanNs = 5000;

  explicit ESeriesDouble(std::string name = "double:ni-6035e");

  // ---- the simulation -------------------------------------------------------------------
  /// Signal of AI channel `channel` [V] as a function of simulated time [s].
  void set_signal(unsigned channel, std::function<double(double)> volts_of_t);
  /// Advances simulated time, producing the running command's scans.
  void advance(double seconds);
  double time_s() const { return time_s_; }
  /// A Clock on the simulated time: wait_until(t) advances to t.
  Clock& clock() { return clock_; }

  // ---- faults ------------------------------------------------------------------------------
  void set_calibration_file(bool present) { has_calibration_file_ = present; }
  /// command_test() returns `stage` (0: normal behaviour) without changing the command.
  void reject_commands(int stage) { reject_stage_ = stage; }
  /// false: AI has no SDF_CMD/SDF_CMD_READ and command_test()/command() throw.
  void set_command_support(bool supported) { command_support_ = supported; }
  /// Every later call named `call` ("data_read", "command", "dio_write", "arm", …) throws
  /// ComediError with `reason`; clear_failures() undoes.
  void fail(const std::string& call, const std::string& reason) { failures_[call] = reason; }
  void clear_failures() { failures_.clear(); }
  /// read_buffer() returns at most `samples` per call (0: no limit), as a driver may hand
  /// over a buffer's contents in pieces that split scans.
  void limit_reads(std::size_t samples) { read_limit_ = samples; }

  // ---- what happened -----------------------------------------------------------------------
  struct DioWrite {
    unsigned subdevice = 0, line = 0;
    bool high = false;
    double time_s = 0.0;
  };
  struct CounterState {
    std::optional<PulseTrain> pulse_train;
    bool armed = false;
    bool quadrature = false;
    std::uint32_t count = 0;
    double armed_at_s = -1.0;
    double disarmed_at_s = -1.0;
  };
  /// Entries kept in log(), commands() and dio_writes() (the oldest go first).
  static constexpr std::size_t kRecordCapacity = 256;
  /// "dio_write(2, 0, 1)", "command(0: 2 ch, scan 1000000 ns)", … in call order (all calls
  /// but data_read, data_write and read_buffer), the last kRecordCapacity.
  const std::vector<std::string>& log() const { return log_; }
  const std::vector<ComediCommand>& commands() const { return commands_; }
  const std::vector<DioWrite>& dio_writes() const { return dio_writes_; }
  const CounterState& counter(unsigned subdevice) const;
  bool dio_is_output(unsigned subdevice, unsigned line) const;
  bool command_running() const { return running_; }
  std::size_t buffered_samples() const { return buffer_count_; }
  /// Caldac writes done by apply_calibration().
  int caldac_writes() const { return caldac_writes_; }
  /// The last raw code written to AO channel 0 or 1 (0 before any write).
  std::uint32_t ao_raw(unsigned channel) const { return ao_raw_.at(channel); }
  /// data_read() calls (not logged one by one: the single-read fallback makes many).
  std::size_t data_reads() const { return data_reads_; }
  /// data_write() calls (not logged one by one: an analog axis makes one per servo tick).
  std::size_t data_writes() const { return data_writes_; }

  // ---- ComediDevice ------------------------------------------------------------------------
  const std::string& device_name() const override { return name_; }
  std::string driver_name() const override { return "ni_pcimio"; }
  std::string board_name() const override { return "pci-6035e"; }
  unsigned n_subdevices() const override { return static_cast<unsigned>(subdevices_.size()); }
  SubdeviceType subdevice_type(unsigned subdevice) const override;
  std::uint32_t subdevice_flags(unsigned subdevice) const override;
  unsigned n_channels(unsigned subdevice) const override;
  std::uint32_t maxdata(unsigned subdevice, unsigned channel) const override;
  unsigned n_ranges(unsigned subdevice, unsigned channel) const override;
  ComediRange range(unsigned subdevice, unsigned channel, unsigned range) const override;
  std::size_t buffer_size_bytes(unsigned subdevice) const override;
  std::uint32_t data_read(unsigned subdevice, unsigned channel, unsigned range, Aref aref) override;
  void data_write(unsigned subdevice, unsigned channel, unsigned range, Aref aref,
                  std::uint32_t raw) override;
  int command_test(ComediCommand& command) override;
  void command(const ComediCommand& command) override;
  void cancel(unsigned subdevice) override;
  std::size_t read_buffer(unsigned subdevice, std::uint32_t* out, std::size_t max) override;
  void configure_pulse_train(unsigned subdevice, const PulseTrain& train) override;
  void configure_quadrature_encoder(unsigned subdevice, std::uint32_t initial) override;
  void arm(unsigned subdevice) override;
  void disarm(unsigned subdevice) override;
  void reset_counter(unsigned subdevice) override;
  void dio_config(unsigned subdevice, unsigned line, bool output) override;
  void dio_write(unsigned subdevice, unsigned line, bool high) override;
  CalibrationResult apply_calibration(unsigned subdevice, unsigned channel, unsigned range,
                                      Aref aref) override;
  ComediConverter converter(unsigned subdevice, unsigned channel, unsigned range,
                            ConversionDirection direction) override;

 private:
  struct Subdevice {
    SubdeviceType type = SubdeviceType::kUnused;
    std::uint32_t flags = 0;
    unsigned n_channels = 0;
    std::uint32_t maxdata = 0;
    std::vector<ComediRange> ranges;
    std::size_t buffer_bytes = 0;
  };
  class SimClock final : public Clock {
   public:
    explicit SimClock(ESeriesDouble& card) : card_(card) {}
    double now_s() override { return card_.time_s(); }
    void wait_until(double t_s) override {
      if (t_s > card_.time_s()) card_.advance(t_s - card_.time_s());
    }

   private:
    ESeriesDouble& card_;
  };

  const Subdevice& sub(const char* call, unsigned subdevice) const;
  void check(const char* call) const;
  [[noreturn]] void error(const std::string& call, const std::string& reason) const;
  std::uint32_t sample(unsigned channel, unsigned range, double t) const;
  CounterState& counter_mut(const char* call, unsigned subdevice);

  std::string name_;
  std::vector<Subdevice> subdevices_;
  std::vector<std::function<double(double)>> signals_;
  double time_s_ = 0.0;
  SimClock clock_{*this};

  bool has_calibration_file_ = false;
  int reject_stage_ = 0;
  bool command_support_ = true;
  std::map<std::string, std::string, std::less<>> failures_;  // find(const char*): no string

  // Running command.
  bool running_ = false;
  bool overrun_ = false;
  ComediCommand cmd_;
  double cmd_start_s_ = 0.0;
  std::uint64_t next_scan_ = 0;
  std::size_t next_channel_ = 0;
  std::size_t read_limit_ = 0;
  std::vector<std::uint32_t> buffer_;  // ring
  std::size_t buffer_head_ = 0, buffer_count_ = 0;

  std::map<unsigned, CounterState> counters_;
  std::map<std::pair<unsigned, unsigned>, bool> dio_output_;
  std::vector<std::string> log_;
  std::vector<ComediCommand> commands_;
  std::vector<DioWrite> dio_writes_;
  int caldac_writes_ = 0;
  std::array<std::uint32_t, 2> ao_raw_{};
  std::size_t data_reads_ = 0;
  std::size_t data_writes_ = 0;
};

}  // namespace ipamacs::hw
