#include "hw/comedi/testing/eseries_double.h"

#include <cmath>
#include <sstream>
#include <utility>

namespace ipamacs::hw {
namespace {

constexpr std::uint32_t kAref4 = kSdfGround | kSdfCommon | kSdfDiff | kSdfOther;

std::string to_text(const ComediCommand& c) {
  std::ostringstream s;
  s << "(" << c.subdevice << ": " << c.n_channels << " ch [";
  for (std::size_t i = 0; i < c.n_channels; ++i) {
    s << (i ? " " : "") << c.channels[i].channel << "/" << c.channels[i].range << "/"
      << aref_name(c.channels[i].aref);
  }
  s << "], scan " << c.scan_period_ns << " ns, convert " << c.convert_period_ns << " ns, "
    << (c.continuous ? std::string("continuous") : std::to_string(c.stop_scans) + " scans") << ")";
  return s.str();
}

// Appends, dropping the oldest entry when the record is full (setup calls only: rare).
template <typename T>
void record(std::vector<T>& v, T entry) {
  if (v.size() >= ESeriesDouble::kRecordCapacity) v.erase(v.begin());
  v.push_back(std::move(entry));
}

}  // namespace

ESeriesDouble::ESeriesDouble(std::string name) : name_(std::move(name)) {
  subdevices_.resize(14);
  Subdevice& ai = subdevices_[kAi];
  ai.type = SubdeviceType::kAnalogInput;
  ai.flags = kSdfReadable | kAref4 | kSdfCmd | kSdfCmdRead;
  ai.n_channels = 16;
  ai.maxdata = 65535;
  ai.ranges = {{-10, 10, RangeUnit::kVolt},
               {-5, 5, RangeUnit::kVolt},
               {-0.5, 0.5, RangeUnit::kVolt},
               {-0.05, 0.05, RangeUnit::kVolt}};
  ai.buffer_bytes = kAiBufferBytes;

  Subdevice& ao = subdevices_[kAo];
  ao.type = SubdeviceType::kAnalogOutput;
  ao.flags = kSdfWritable | kSdfGround;
  ao.n_channels = 2;
  ao.maxdata = 4095;
  ao.ranges = {{-10, 10, RangeUnit::kVolt}};

  auto dio = [](unsigned lines) {
    Subdevice d;
    d.type = SubdeviceType::kDigitalIo;
    d.flags = kSdfReadable | kSdfWritable;
    d.n_channels = lines;
    d.maxdata = 1;
    d.ranges = {{0, 5, RangeUnit::kVolt}};
    return d;
  };
  subdevices_[kDio] = dio(8);
  subdevices_[7] = dio(10);  // PFI
  subdevices_[10] = dio(7);  // RTSI

  Subdevice& cal = subdevices_[kCalibration];
  cal.type = SubdeviceType::kCalibration;
  cal.flags = kSdfWritable;
  cal.n_channels = 12;
  cal.maxdata = 255;
  cal.ranges = {{0, 1, RangeUnit::kNone}};

  Subdevice& eeprom = subdevices_[6];
  eeprom.type = SubdeviceType::kMemory;
  eeprom.flags = kSdfReadable;
  eeprom.n_channels = 512;
  eeprom.maxdata = 255;
  eeprom.ranges = {{0, 1, RangeUnit::kNone}};

  Subdevice& serial = subdevices_[9];
  serial.type = SubdeviceType::kSerial;
  serial.flags = kSdfReadable | kSdfWritable;
  serial.n_channels = 1;
  serial.maxdata = 0xFF;
  serial.ranges = {{0, 1, RangeUnit::kNone}};

  for (unsigned s : {kGpct0, kGpct1}) {
    Subdevice& c = subdevices_[s];
    c.type = SubdeviceType::kCounter;
    c.flags = kSdfReadable | kSdfWritable | kSdfLsampl;
    c.n_channels = 3;
    c.maxdata = 0xFFFFFF;
    c.ranges = {{0, 1, RangeUnit::kNone}};
  }
  Subdevice& fo = subdevices_[kFrequencyOutput];
  fo.type = SubdeviceType::kCounter;
  fo.flags = kSdfReadable | kSdfWritable;
  fo.n_channels = 1;
  fo.maxdata = 0xF;
  fo.ranges = {{0, 1, RangeUnit::kNone}};

  signals_.resize(ai.n_channels);
  buffer_.resize(ai.buffer_bytes / 2);
}

// ---- helpers ------------------------------------------------------------------------------

void ESeriesDouble::error(const std::string& call, const std::string& reason) const {
  throw ComediError(name_, call, reason);
}

void ESeriesDouble::check(const char* call) const {
  const auto it = failures_.find(call);
  if (it != failures_.end()) error(call, it->second);
}

const ESeriesDouble::Subdevice& ESeriesDouble::sub(const char* call, unsigned subdevice) const {
  if (subdevice >= subdevices_.size()) {
    error(std::string(call) + "(subdevice " + std::to_string(subdevice) + ")",
          "Invalid argument (the board has " + std::to_string(subdevices_.size()) + " subdevices)");
  }
  return subdevices_[subdevice];
}

std::uint32_t ESeriesDouble::sample(unsigned channel, unsigned range, double t) const {
  const Subdevice& ai = subdevices_[kAi];
  const double u = signals_[channel] ? signals_[channel](t) : 0.0;
  if (std::isnan(u)) return 0;
  return linear_from_physical(ai.ranges[range], ai.maxdata).from_physical(u, ai.maxdata);
}

ESeriesDouble::CounterState& ESeriesDouble::counter_mut(const char* call, unsigned subdevice) {
  if (sub(call, subdevice).type != SubdeviceType::kCounter) {
    error(std::string(call) + "(subdevice " + std::to_string(subdevice) + ")",
          "Invalid argument (not a counter)");
  }
  return counters_[subdevice];
}

const ESeriesDouble::CounterState& ESeriesDouble::counter(unsigned subdevice) const {
  static const CounterState kNone;
  const auto it = counters_.find(subdevice);
  return it == counters_.end() ? kNone : it->second;
}

bool ESeriesDouble::dio_is_output(unsigned subdevice, unsigned line) const {
  const auto it = dio_output_.find({subdevice, line});
  return it != dio_output_.end() && it->second;
}

// ---- simulation ---------------------------------------------------------------------------

void ESeriesDouble::set_signal(unsigned channel, std::function<double(double)> volts_of_t) {
  if (channel >= signals_.size()) {
    throw std::out_of_range("ESeriesDouble::set_signal: AI has 16 channels");
  }
  signals_[channel] = std::move(volts_of_t);
}

void ESeriesDouble::advance(double seconds) {
  if (!(seconds >= 0.0)) throw std::invalid_argument("ESeriesDouble::advance: seconds < 0");
  const double t_end = time_s_ + seconds;
  if (running_ && !overrun_) {
    const double scan_s = cmd_.scan_period_ns * 1e-9;
    const double convert_s = cmd_.convert_period_ns * 1e-9;
    for (;;) {
      if (!cmd_.continuous && next_scan_ >= cmd_.stop_scans) break;
      // Conversion by conversion, as the card's FIFO fills: a scan may be half in the buffer.
      const double t = cmd_start_s_ + static_cast<double>(next_scan_) * scan_s +
                       static_cast<double>(next_channel_) * convert_s;
      if (t > t_end + 1e-12) break;
      if (buffer_count_ == buffer_.size()) {
        overrun_ = true;  // the card stops the acquisition (comedi: COMEDI_CB_OVERFLOW)
        record<std::string>(log_, "overrun at t = " + std::to_string(t) + " s");
        break;
      }
      const ChannelSpec& c = cmd_.channels[next_channel_];
      buffer_[(buffer_head_ + buffer_count_) % buffer_.size()] = sample(c.channel, c.range, t);
      ++buffer_count_;
      if (++next_channel_ == cmd_.n_channels) {
        next_channel_ = 0;
        ++next_scan_;
      }
    }
  }
  time_s_ = t_end;
}

// ---- ComediDevice -------------------------------------------------------------------------

SubdeviceType ESeriesDouble::subdevice_type(unsigned s) const {
  return sub("comedi_get_subdevice_type", s).type;
}

std::uint32_t ESeriesDouble::subdevice_flags(unsigned s) const {
  std::uint32_t f = sub("comedi_get_subdevice_flags", s).flags;
  if (s == kAi) {
    if (!command_support_) f &= ~static_cast<std::uint32_t>(kSdfCmd | kSdfCmdRead);
    if (running_) f |= kSdfBusy | kSdfRunning;
  }
  return f;
}

unsigned ESeriesDouble::n_channels(unsigned s) const {
  return sub("comedi_get_n_channels", s).n_channels;
}

std::uint32_t ESeriesDouble::maxdata(unsigned s, unsigned channel) const {
  const Subdevice& d = sub("comedi_get_maxdata", s);
  if (channel >= d.n_channels) error("comedi_get_maxdata", "Invalid argument (channel)");
  return d.maxdata;
}

unsigned ESeriesDouble::n_ranges(unsigned s, unsigned channel) const {
  const Subdevice& d = sub("comedi_get_n_ranges", s);
  if (channel >= d.n_channels) error("comedi_get_n_ranges", "Invalid argument (channel)");
  return static_cast<unsigned>(d.ranges.size());
}

ComediRange ESeriesDouble::range(unsigned s, unsigned channel, unsigned r) const {
  const Subdevice& d = sub("comedi_get_range", s);
  if (channel >= d.n_channels || r >= d.ranges.size()) {
    error("comedi_get_range", "Invalid argument (channel or range)");
  }
  return d.ranges[r];
}

std::size_t ESeriesDouble::buffer_size_bytes(unsigned s) const {
  return sub("comedi_get_buffer_size", s).buffer_bytes;
}

std::uint32_t ESeriesDouble::data_read(unsigned s, unsigned channel, unsigned r, Aref aref) {
  check("data_read");
  const Subdevice& d = sub("comedi_data_read", s);
  // The call's name is built on the error path only: a servo tick reads every period.
  const auto fail = [&](const char* reason) {
    error("comedi_data_read(subdevice " + std::to_string(s) + ")", reason);
  };
  if (channel >= d.n_channels || r >= d.ranges.size()) fail("Invalid argument");
  ++data_reads_;
  if (s == kAi) {
    if (running_) fail("Device or resource busy");
    if (!(d.flags & aref_flag(aref))) fail("Invalid argument (aref)");
    return sample(channel, r, time_s_);
  }
  if (d.type == SubdeviceType::kCounter) return channel == 0 ? counter(s).count : 0;
  return 0;
}

void ESeriesDouble::data_write(unsigned s, unsigned channel, unsigned /*range*/, Aref /*aref*/,
                               std::uint32_t raw) {
  check("data_write");
  const Subdevice& d = sub("comedi_data_write", s);
  ++data_writes_;  // counted, not logged: a servo loop writes every tick
  if (!(d.flags & kSdfWritable) || channel >= d.n_channels || raw > d.maxdata) {
    error("comedi_data_write(subdevice " + std::to_string(s) + ")", "Invalid argument");
  }
  if (d.type == SubdeviceType::kCounter && channel == 0) counters_[s].count = raw;
  if (s == kAo) ao_raw_[channel] = raw;
}

int ESeriesDouble::command_test(ComediCommand& c) {
  check("command_test");
  const std::string call = "comedi_command_test(subdevice " + std::to_string(c.subdevice) + ")";
  const Subdevice& d = sub("comedi_command_test", c.subdevice);
  if (!(subdevice_flags(c.subdevice) & kSdfCmd)) {
    error(call, "Input/output error (the subdevice has no command support)");
  }
  record<std::string>(log_, "command_test" + to_text(c));
  if (reject_stage_ != 0) return reject_stage_;
  if (c.n_channels == 0) return kCommandBadChannelList;
  for (std::size_t i = 0; i < c.n_channels; ++i) {
    const ChannelSpec& ch = c.channels[i];
    if (ch.channel >= d.n_channels || ch.range >= d.ranges.size() ||
        !(d.flags & aref_flag(ch.aref))) {
      return kCommandBadChannelList;
    }
  }
  // Stage 3: arguments into the timers' range; stage 4: to their 50 ns resolution.
  bool adjusted = false;
  if (c.convert_period_ns < kMinConvertNs) {
    c.convert_period_ns = kMinConvertNs;
    adjusted = true;
  }
  const std::uint64_t min_scan =
      std::max<std::uint64_t>(kMinScanNs, std::uint64_t{c.convert_period_ns} * c.n_channels);
  if (c.scan_period_ns < min_scan) {
    c.scan_period_ns = static_cast<std::uint32_t>(min_scan);
    adjusted = true;
  }
  if (!c.continuous && c.stop_scans == 0) {
    c.stop_scans = 1;
    adjusted = true;
  }
  if (adjusted) return kCommandArgAdjusted;
  const std::uint32_t scan_rounded = (c.scan_period_ns + 25) / 50 * 50;
  const std::uint32_t convert_rounded = (c.convert_period_ns + 25) / 50 * 50;
  if (scan_rounded != c.scan_period_ns || convert_rounded != c.convert_period_ns) {
    c.scan_period_ns = scan_rounded;
    c.convert_period_ns = convert_rounded;
    return kCommandArgRounded;
  }
  return kCommandValid;
}

void ESeriesDouble::command(const ComediCommand& c) {
  check("command");
  const std::string call = "comedi_command(subdevice " + std::to_string(c.subdevice) + ")";
  ComediCommand copy = c;
  const int stage = command_test(copy);
  record<std::string>(log_, "command" + to_text(c));
  if (stage != kCommandValid) error(call, "Invalid argument (" + command_test_text(stage) + ")");
  if (running_) error(call, "Device or resource busy");
  record(commands_, c);
  cmd_ = c;
  running_ = true;
  overrun_ = false;
  cmd_start_s_ = time_s_;
  next_scan_ = 0;
  next_channel_ = 0;
  buffer_head_ = 0;
  buffer_count_ = 0;
}

void ESeriesDouble::cancel(unsigned s) {
  check("cancel");
  sub("comedi_cancel", s);
  record<std::string>(log_, "cancel(" + std::to_string(s) + ")");
  if (s == kAi) {
    running_ = false;
    overrun_ = false;
    buffer_count_ = 0;
  }
}

std::size_t ESeriesDouble::read_buffer(unsigned s, std::uint32_t* out, std::size_t max) {
  check("read_buffer");
  if (s != kAi) error("read(subdevice " + std::to_string(s) + ")", "Invalid argument");
  std::size_t n = 0;
  if (read_limit_ > 0 && max > read_limit_) max = read_limit_;
  while (n < max && buffer_count_ > 0) {
    out[n++] = buffer_[buffer_head_];
    buffer_head_ = (buffer_head_ + 1) % buffer_.size();
    --buffer_count_;
  }
  if (n == 0 && overrun_) {
    running_ = false;
    overrun_ = false;
    throw ComediOverflowError(name_, "read(subdevice " + std::to_string(s) + ")",
                              "Broken pipe (buffer overflow)");
  }
  if (running_ && !cmd_.continuous && next_scan_ >= cmd_.stop_scans && buffer_count_ == 0) {
    running_ = false;  // finished and drained
  }
  return n;
}

void ESeriesDouble::configure_pulse_train(unsigned s, const PulseTrain& train) {
  check("configure_pulse_train");
  CounterState& c = counter_mut("configure_pulse_train", s);
  record<std::string>(log_, "configure_pulse_train(" + std::to_string(s) + ", initial " +
                                std::to_string(train.initial_ticks) + ", high " +
                                std::to_string(train.high_ticks) + ", low " +
                                std::to_string(train.low_ticks) + ")");
  const std::uint32_t max = subdevices_[s].maxdata;
  if (train.high_ticks == 0 || train.low_ticks == 0 || train.high_ticks > max ||
      train.low_ticks > max || train.initial_ticks > max) {
    error("configure_pulse_train(subdevice " + std::to_string(s) + ")",
          "Invalid argument (ticks must be in 1 … " + std::to_string(max) + ")");
  }
  c.pulse_train = train;
  c.quadrature = false;
  c.armed = false;
  c.count = train.initial_ticks;
}

void ESeriesDouble::configure_quadrature_encoder(unsigned s, std::uint32_t initial) {
  check("configure_quadrature_encoder");
  CounterState& c = counter_mut("configure_quadrature_encoder", s);
  record<std::string>(log_, "configure_quadrature_encoder(" + std::to_string(s) + ", " +
                                std::to_string(initial) + ")");
  c.pulse_train.reset();
  c.quadrature = true;
  c.count = initial;
}

void ESeriesDouble::arm(unsigned s) {
  check("arm");
  CounterState& c = counter_mut("comedi_arm", s);
  record<std::string>(log_, "arm(" + std::to_string(s) + ")");
  c.armed = true;
  c.armed_at_s = time_s_;
}

void ESeriesDouble::disarm(unsigned s) {
  check("disarm");
  CounterState& c = counter_mut("comedi_disarm", s);
  record<std::string>(log_, "disarm(" + std::to_string(s) + ")");
  c.armed = false;
  c.disarmed_at_s = time_s_;
}

void ESeriesDouble::reset_counter(unsigned s) {
  check("reset_counter");
  CounterState& c = counter_mut("comedi_reset", s);
  record<std::string>(log_, "reset_counter(" + std::to_string(s) + ")");
  if (c.armed) c.disarmed_at_s = time_s_;
  c.armed = false;
  c.count = 0;
}

void ESeriesDouble::dio_config(unsigned s, unsigned line, bool output) {
  check("dio_config");
  const Subdevice& d = sub("comedi_dio_config", s);
  record<std::string>(log_, "dio_config(" + std::to_string(s) + ", " + std::to_string(line) + ", " +
                                (output ? "output" : "input") + ")");
  if (d.type != SubdeviceType::kDigitalIo || line >= d.n_channels) {
    error("comedi_dio_config(subdevice " + std::to_string(s) + ")", "Invalid argument");
  }
  dio_output_[{s, line}] = output;
}

void ESeriesDouble::dio_write(unsigned s, unsigned line, bool high) {
  check("dio_write");
  const Subdevice& d = sub("comedi_dio_write", s);
  record<std::string>(log_, "dio_write(" + std::to_string(s) + ", " + std::to_string(line) + ", " +
                                (high ? "1" : "0") + ")");
  if (d.type != SubdeviceType::kDigitalIo || line >= d.n_channels) {
    error("comedi_dio_write(subdevice " + std::to_string(s) + ")", "Invalid argument");
  }
  record(dio_writes_, DioWrite{s, line, high, time_s_});
}

CalibrationResult ESeriesDouble::apply_calibration(unsigned s, unsigned channel, unsigned r,
                                                   Aref aref) {
  check("apply_calibration");
  sub("comedi_apply_calibration", s);
  record<std::string>(log_, "apply_calibration(" + std::to_string(s) + ", " +
                                std::to_string(channel) + ", " + std::to_string(r) + ", " +
                                aref_name(aref) + ")");
  if (!has_calibration_file_) return CalibrationResult::kNoCalibrationFile;
  caldac_writes_ += 4;  // the E-series AI offset/gain caldacs
  return CalibrationResult::kApplied;
}

ComediConverter ESeriesDouble::converter(unsigned s, unsigned channel, unsigned r,
                                         ConversionDirection direction) {
  check("converter");
  const ComediRange rg = range(s, channel, r);
  const std::uint32_t md = maxdata(s, channel);
  ComediConverter c;
  c.polynomial = direction == ConversionDirection::kToPhysical ? linear_to_physical(rg, md)
                                                               : linear_from_physical(rg, md);
  c.source =
      has_calibration_file_ ? ConverterSource::kHardwareCalibrated : ConverterSource::kUncalibrated;
  return c;
}

}  // namespace ipamacs::hw
