#include "hw/comedi/comedi_device.h"

#include <cmath>
#include <sstream>

namespace ipamacs::hw {

const char* subdevice_type_name(SubdeviceType type) {
  switch (type) {
    case SubdeviceType::kUnused:
      return "unused";
    case SubdeviceType::kAnalogInput:
      return "analog input";
    case SubdeviceType::kAnalogOutput:
      return "analog output";
    case SubdeviceType::kDigitalInput:
      return "digital input";
    case SubdeviceType::kDigitalOutput:
      return "digital output";
    case SubdeviceType::kDigitalIo:
      return "digital I/O";
    case SubdeviceType::kCounter:
      return "counter";
    case SubdeviceType::kTimer:
      return "timer";
    case SubdeviceType::kMemory:
      return "memory";
    case SubdeviceType::kCalibration:
      return "calibration";
    case SubdeviceType::kProcessor:
      return "processor";
    case SubdeviceType::kSerial:
      return "serial";
    case SubdeviceType::kPwm:
      return "PWM";
  }
  return "unknown";
}

const char* aref_name(Aref aref) {
  switch (aref) {
    case Aref::kGround:
      return "ground";
    case Aref::kCommon:
      return "common";
    case Aref::kDiff:
      return "diff";
    case Aref::kOther:
      return "other";
  }
  return "?";
}

std::uint32_t aref_flag(Aref aref) {
  switch (aref) {
    case Aref::kGround:
      return kSdfGround;
    case Aref::kCommon:
      return kSdfCommon;
    case Aref::kDiff:
      return kSdfDiff;
    case Aref::kOther:
      return kSdfOther;
  }
  return 0;
}

std::string describe_range(const ComediRange& r) {
  const char* unit = r.unit == RangeUnit::kVolt          ? " V"
                     : r.unit == RangeUnit::kMilliampere ? " mA"
                                                         : "";
  std::ostringstream s;
  if (r.min == -r.max) {
    s << "±" << r.max << unit;
  } else {
    s << r.min << " … " << r.max << unit;
  }
  return s.str();
}

double ComediPolynomial::to_physical(std::uint32_t raw) const {
  const double x = static_cast<double>(raw) - expansion_origin;
  const unsigned n = order > kMaxOrder ? kMaxOrder : order;
  double y = coefficients[n];
  for (unsigned i = n; i-- > 0;) y = y * x + coefficients[i];
  return y;
}

std::uint32_t ComediPolynomial::from_physical(double value, std::uint32_t maxdata) const {
  const double x = value - expansion_origin;
  const unsigned n = order > kMaxOrder ? kMaxOrder : order;
  double y = coefficients[n];
  for (unsigned i = n; i-- > 0;) y = y * x + coefficients[i];
  if (!(y >= 0.0)) return 0;  // also NaN
  const double r = std::floor(y + 0.5);
  if (r >= static_cast<double>(maxdata)) return maxdata;
  return static_cast<std::uint32_t>(r);
}

ComediPolynomial linear_to_physical(const ComediRange& range, std::uint32_t maxdata) {
  ComediPolynomial p;
  p.order = 1;
  p.expansion_origin = 0.0;
  p.coefficients[0] = range.min;
  p.coefficients[1] = (range.max - range.min) / static_cast<double>(maxdata);
  return p;
}

ComediPolynomial linear_from_physical(const ComediRange& range, std::uint32_t maxdata) {
  ComediPolynomial p;
  p.order = 1;
  p.expansion_origin = range.min;
  p.coefficients[0] = 0.0;
  p.coefficients[1] = static_cast<double>(maxdata) / (range.max - range.min);
  return p;
}

std::string command_test_text(int stage) {
  switch (stage) {
    case kCommandValid:
      return "valid";
    case kCommandBadSources:
      return "a trigger source is not supported (stage 1)";
    case kCommandBadSourceMix:
      return "the trigger sources do not go together (stage 2)";
    case kCommandArgAdjusted:
      return "an argument was out of range (stage 3)";
    case kCommandArgRounded:
      return "an argument was rounded to the timers' resolution (stage 4)";
    case kCommandBadChannelList:
      return "the channel list is not allowed (stage 5)";
  }
  return "rejected (stage " + std::to_string(stage) + ")";
}

void ComediCommand::add(const ChannelSpec& spec) {
  if (n_channels >= kMaxChannels) {
    throw std::length_error("a comedi command holds at most 16 channels");
  }
  channels[n_channels++] = spec;
}

bool find_bipolar_range(const ComediDevice& device, unsigned subdevice, unsigned channel,
                        double range_v, unsigned* index) {
  const unsigned n = device.n_ranges(subdevice, channel);
  for (unsigned i = 0; i < n; ++i) {
    const ComediRange r = device.range(subdevice, channel, i);
    if (r.unit != RangeUnit::kVolt) continue;
    const double tol = 1e-6 * std::fabs(range_v);
    if (std::fabs(r.max - range_v) <= tol && std::fabs(r.min + range_v) <= tol) {
      if (index) *index = i;
      return true;
    }
  }
  return false;
}

}  // namespace ipamacs::hw
