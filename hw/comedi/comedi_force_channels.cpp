#include "hw/comedi/comedi_force_channels.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "hw/realtime_clock.h"

namespace ipamacs::hw {
namespace {

const char* kChannelName[2] = {"lateral X", "normal Z"};

const char* calibration_text(CalibrationResult r) {
  switch (r) {
    case CalibrationResult::kApplied:
      return "hardware calibration applied";
    case CalibrationResult::kSoftwareOnly:
      return "soft-calibrated";
    case CalibrationResult::kNoCalibrationFile:
      return "no calibration file (run comedi_calibrate once as root)";
  }
  return "?";
}

const char* converter_text(ConverterSource s) {
  switch (s) {
    case ConverterSource::kHardwareCalibrated:
      return "linear (hardware-calibrated)";
    case ConverterSource::kSoftCalibrated:
      return "calibration-file polynomial";
    case ConverterSource::kUncalibrated:
      return "linear, uncalibrated";
  }
  return "?";
}

}  // namespace

void ComediForceConfig::validate() const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz) || rate_hz > 1e5) {
    throw std::invalid_argument("rate_hz: expected a number in (0, 100000] Hz");
  }
  for (int c = 0; c < 2; ++c) {
    if (!(channels[c].range_v > 0.0) || !std::isfinite(channels[c].range_v)) {
      throw std::invalid_argument(std::string(kChannelName[c]) +
                                  " range_v: expected a finite number > 0");
    }
  }
  if (tare_samples == 0) throw std::invalid_argument("tare_samples: expected an integer >= 1");
  if (amp_reset && (!(amp_reset->pulse_ms > 0.0) || !(amp_reset->pulse_ms <= 10000.0))) {
    throw std::invalid_argument("amp_reset pulse_ms: expected a number in (0, 10000] ms");
  }
}

std::string ComediForceStartReport::text() const {
  std::ostringstream s;
  for (int c = 0; c < 2; ++c) {
    s << kChannelName[c] << ": range index " << range_index[c] << ", "
      << calibration_text(calibration[c]) << ", " << converter_text(converter[c]) << "\n";
  }
  if (buffered) {
    s << "buffered command: scan period " << scan_period_ns << " ns (" << actual_rate_hz << " Hz";
    if (actual_rate_hz != requested_rate_hz) s << ", requested " << requested_rate_hz << " Hz";
    s << ")\n";
  } else {
    s << "no command support: one conversion per channel per read()\n";
  }
  for (const std::string& n : notes) s << "note: " << n << "\n";
  return s.str();
}

ComediForceChannels::ComediForceChannels(ComediDevice& device, ComediForceConfig config,
                                         Clock* clock)
    : device_(device), config_(std::move(config)), clock_(clock), rate_hz_(config_.rate_hz) {
  config_.validate();
  if (!clock_) {
    own_clock_ = std::make_unique<RealTimeClock>();
    clock_ = own_clock_.get();
  }
}

ComediForceChannels::~ComediForceChannels() { stop(); }

ComediForceStartReport ComediForceChannels::start() {
  stop();
  const unsigned s = config_.ai_subdevice;
  const std::string where = device_.device_name() + ": AI subdevice " + std::to_string(s);
  if (s >= device_.n_subdevices() || device_.subdevice_type(s) != SubdeviceType::kAnalogInput) {
    throw std::invalid_argument(where + ": not an analog-input subdevice (see `ipamacs hw-info`)");
  }
  const std::uint32_t flags = device_.subdevice_flags(s);
  ComediForceStartReport report;
  report.requested_rate_hz = config_.rate_hz;
  for (int c = 0; c < 2; ++c) {
    const ComediForceChannel& fc = config_.channels[c];
    const std::string name =
        where + ", " + kChannelName[c] + " channel " + std::to_string(fc.channel);
    if (fc.channel >= device_.n_channels(s)) {
      throw std::invalid_argument(name + ": the subdevice has " +
                                  std::to_string(device_.n_channels(s)) + " channels");
    }
    unsigned index = 0;
    if (!find_bipolar_range(device_, s, fc.channel, fc.range_v, &index)) {
      std::string offered;
      for (unsigned r = 0; r < device_.n_ranges(s, fc.channel); ++r) {
        offered += (r ? ", " : "") + describe_range(device_.range(s, fc.channel, r));
      }
      std::ostringstream m;
      m << name << ": no range ±" << fc.range_v << " V (offered: " << offered << ")";
      throw std::invalid_argument(m.str());
    }
    if (!(flags & aref_flag(fc.aref))) {
      throw std::invalid_argument(name + ": aref " + aref_name(fc.aref) +
                                  " is not supported by the subdevice");
    }
    range_[c] = index;
    report.range_index[c] = index;
    maxdata_[c] = device_.maxdata(s, fc.channel);
    report.calibration[c] = device_.apply_calibration(s, fc.channel, index, fc.aref);
    const ComediConverter conv =
        device_.converter(s, fc.channel, index, ConversionDirection::kToPhysical);
    to_volts_[c] = conv.polynomial;
    report.converter[c] = conv.source;
  }
  if (report.calibration[0] == CalibrationResult::kNoCalibrationFile ||
      report.calibration[1] == CalibrationResult::kNoCalibrationFile) {
    report.notes.push_back("no calibration file for " + device_.device_name() +
                           ": readings use the nominal range; run `comedi_calibrate` once");
  }
  has_pending_ = false;
  next_scan_ = 0;
  if (!(flags & kSdfCmdRead)) {
    buffered_ = false;
    report.buffered = false;
    rate_hz_ = config_.rate_hz;
    scan_period_s_ = 1.0 / config_.rate_hz;
    report.actual_rate_hz = config_.rate_hz;
    t0_s_ = clock_->now_s();
    running_ = true;
    return report;
  }

  ComediCommand cmd;
  cmd.subdevice = s;
  for (int c = 0; c < 2; ++c) {
    cmd.add({config_.channels[c].channel, range_[c], config_.channels[c].aref});
  }
  const double period_ns = std::round(1e9 / config_.rate_hz);
  cmd.scan_period_ns = static_cast<std::uint32_t>(period_ns);
  cmd.convert_period_ns = 0;  // the fastest the card converts
  cmd.continuous = true;
  // comedi's own demos test up to twice: stage 3 then stage 4 adjustments.
  int stage = kCommandValid;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const std::uint32_t before = cmd.scan_period_ns;
    stage = device_.command_test(cmd);
    if (stage == kCommandValid) break;
    if (stage != kCommandArgAdjusted && stage != kCommandArgRounded) {
      throw ComediError(device_.device_name(),
                        "comedi_command_test(subdevice " + std::to_string(s) + ")",
                        "the card rejects the acquisition of 2 channels at " +
                            std::to_string(config_.rate_hz) + " Hz: " + command_test_text(stage));
    }
    if (cmd.scan_period_ns != before) {
      std::ostringstream m;
      m << command_test_text(stage) << ": scan period " << before << " ns → " << cmd.scan_period_ns
        << " ns (" << 1e9 / cmd.scan_period_ns << " Hz)";
      report.notes.push_back(m.str());
    }
  }
  if (stage != kCommandValid) {
    throw ComediError(device_.device_name(),
                      "comedi_command_test(subdevice " + std::to_string(s) + ")",
                      "still not valid after adjustment: " + command_test_text(stage));
  }
  report.scan_period_ns = cmd.scan_period_ns;
  report.actual_rate_hz = 1e9 / cmd.scan_period_ns;
  rate_hz_ = report.actual_rate_hz;
  scan_period_s_ = cmd.scan_period_ns * 1e-9;
  // Enough room for everything the card buffers, so one read() call can empty it.
  const std::size_t buffer = device_.buffer_size_bytes(s) / device_.sample_bytes(s);
  raw_.assign(std::max<std::size_t>(buffer, 1024), 0);
  buffer_samples_ = buffer;
  overflow_ = false;
  buffered_ = true;
  t0_s_ = clock_->now_s();
  device_.command(cmd);
  running_ = true;
  return report;
}

void ComediForceChannels::stop() noexcept {
  if (!running_) return;
  running_ = false;
  if (!buffered_) return;
  try {
    device_.cancel(config_.ai_subdevice);
  } catch (const std::exception&) {
    // Closing the device cancels it too; nothing better to do in a destructor path.
  }
}

VoltageSample ComediForceChannels::make_sample(double t, const std::uint32_t* raw) const {
  VoltageSample v;
  v.time_s = t;
  for (int c = 0; c < 2; ++c) {
    v.volts[c] = to_volts_[c].to_physical(raw[c]) - subtract_v_[c];
    v.saturated[c] = raw[c] == 0 || raw[c] >= maxdata_[c];
  }
  return v;
}

std::size_t ComediForceChannels::read(VoltageSample* out, std::size_t max) {
  if (overflow_) {
    overflow_ = false;
    throw ComediOverflowError(device_.device_name(),
                              "AI subdevice " + std::to_string(config_.ai_subdevice),
                              overflow_text());
  }
  if (!running_ || max == 0) return 0;
  const unsigned s = config_.ai_subdevice;
  if (!buffered_) {
    std::uint32_t raw[2];
    for (int c = 0; c < 2; ++c) {
      raw[c] =
          device_.data_read(s, config_.channels[c].channel, range_[c], config_.channels[c].aref);
    }
    out[0] = make_sample(clock_->now_s(), raw);
    ++next_scan_;
    return 1;
  }
  std::size_t n = 0;
  while (n < max) {
    // Never take more raw samples than complete the scans `out` can still hold.
    const std::size_t room = 2 * (max - n) - (has_pending_ ? 1 : 0);
    std::size_t got = 0;
    try {
      got = device_.read_buffer(s, raw_.data(), std::min(room, raw_.size()));
    } catch (const ComediOverflowError&) {
      running_ = false;
      try {
        device_.cancel(s);
      } catch (const std::exception&) {
      }
      // The samples taken before the overrun are good: deliver them, fail on the next call.
      if (n > 0) {
        overflow_ = true;
        return n;
      }
      throw ComediOverflowError(device_.device_name(), "AI subdevice " + std::to_string(s),
                                overflow_text());
    }
    if (got == 0) break;
    std::size_t i = 0;
    if (has_pending_) {
      const std::uint32_t scan[2] = {pending_raw_, raw_[0]};
      out[n++] = make_sample(t0_s_ + static_cast<double>(next_scan_++) * scan_period_s_, scan);
      has_pending_ = false;
      i = 1;
    }
    for (; i + 1 < got; i += 2) {
      out[n++] = make_sample(t0_s_ + static_cast<double>(next_scan_++) * scan_period_s_, &raw_[i]);
    }
    if (i < got) {
      pending_raw_ = raw_[i];
      has_pending_ = true;
    }
  }
  return n;
}

std::string ComediForceChannels::overflow_text() const {
  const double seconds = static_cast<double>(buffer_samples_) / 2.0 * scan_period_s_;
  std::ostringstream m;
  m << "samples lost at " << rate_hz_ << " Hz (2 channels): the card's buffer holds " << seconds
    << " s of scans and was not read within that time; call read() more often, lower [daq] "
    << "rate_hz, or enlarge the buffer (comedi_config --read-buffer)";
  return m.str();
}

void ComediForceChannels::reset_amplifier() {
  if (!config_.amp_reset) return;
  const AmplifierResetConfig& a = *config_.amp_reset;
  device_.dio_config(a.dio_subdevice, a.line, true);
  device_.dio_write(a.dio_subdevice, a.line, true);
  clock_->wait_until(clock_->now_s() + a.pulse_ms * 1e-3);
  device_.dio_write(a.dio_subdevice, a.line, false);
}

TareResult ComediForceChannels::tare(std::size_t n) {
  if (n == 0) n = config_.tare_samples;
  if (!running_) {
    throw std::logic_error(device_.device_name() + ": tare() before start()");
  }
  reset_amplifier();
  std::vector<VoltageSample> chunk(256);
  // Samples from before (and during) the reset are not the zero. (The single-read fallback
  // buffers nothing: each read() is a fresh conversion.)
  if (buffered_) {
    while (read(chunk.data(), chunk.size()) > 0) {
    }
  }
  // Half a scan taken during the reset completes with the next read: skip that scan too.
  std::size_t skip = has_pending_ ? 1 : 0;
  TareResult r;
  double sum[2] = {0.0, 0.0};
  const double t_start = clock_->now_s();
  const double patience_s = 2.0 * static_cast<double>(n) * scan_period_s_ + 1.0;
  while (r.samples < n) {
    std::size_t got = read(chunk.data(), std::min(chunk.size(), n - r.samples + skip));
    const std::size_t first = std::min(skip, got);
    skip -= first;
    got -= first;
    for (std::size_t k = first; k < first + got; ++k) {
      for (int c = 0; c < 2; ++c) {
        sum[c] += chunk[k].volts[c] + subtract_v_[c];
        r.saturated[c] = r.saturated[c] || chunk[k].saturated[c];
      }
    }
    r.samples += got;
    if (r.samples >= n) break;
    if (clock_->now_s() - t_start > patience_s) {
      throw ComediError(device_.device_name(), "tare",
                        "only " + std::to_string(r.samples) + " of " + std::to_string(n) +
                            " samples arrived in " + std::to_string(patience_s) + " s");
    }
    clock_->wait_until(clock_->now_s() + scan_period_s_);
  }
  for (int c = 0; c < 2; ++c) r.offset_v[c] = sum[c] / static_cast<double>(r.samples);
  if (config_.subtract_tare) subtract_v_ = r.offset_v;
  tare_ = r;
  return r;
}

}  // namespace ipamacs::hw
