// The one place comedilib is included. Everything here is the thin comedilib call plus the
// error text; the design is in comedilib_device.h and comedi_device.h.
#include "hw/comedi/comedilib_device.h"

#include <comedilib.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <utility>
#include <vector>

#include "hw/device_lock.h"

namespace ipamacs::hw {

// Our enums carry comedi's numbers, so the seam needs no translation tables.
static_assert(static_cast<int>(SubdeviceType::kUnused) == COMEDI_SUBD_UNUSED);
static_assert(static_cast<int>(SubdeviceType::kAnalogInput) == COMEDI_SUBD_AI);
static_assert(static_cast<int>(SubdeviceType::kAnalogOutput) == COMEDI_SUBD_AO);
static_assert(static_cast<int>(SubdeviceType::kDigitalInput) == COMEDI_SUBD_DI);
static_assert(static_cast<int>(SubdeviceType::kDigitalOutput) == COMEDI_SUBD_DO);
static_assert(static_cast<int>(SubdeviceType::kDigitalIo) == COMEDI_SUBD_DIO);
static_assert(static_cast<int>(SubdeviceType::kCounter) == COMEDI_SUBD_COUNTER);
static_assert(static_cast<int>(SubdeviceType::kTimer) == COMEDI_SUBD_TIMER);
static_assert(static_cast<int>(SubdeviceType::kMemory) == COMEDI_SUBD_MEMORY);
static_assert(static_cast<int>(SubdeviceType::kCalibration) == COMEDI_SUBD_CALIB);
static_assert(static_cast<int>(SubdeviceType::kProcessor) == COMEDI_SUBD_PROC);
static_assert(static_cast<int>(SubdeviceType::kSerial) == COMEDI_SUBD_SERIAL);
static_assert(static_cast<int>(SubdeviceType::kPwm) == COMEDI_SUBD_PWM);
static_assert(kSdfBusy == SDF_BUSY && kSdfCmd == SDF_CMD);
static_assert(kSdfSoftCalibrated == SDF_SOFT_CALIBRATED);
static_assert(kSdfCmdWrite == SDF_CMD_WRITE && kSdfCmdRead == SDF_CMD_READ);
static_assert(kSdfReadable == SDF_READABLE && kSdfWritable == SDF_WRITABLE);
static_assert(kSdfGround == SDF_GROUND && kSdfCommon == SDF_COMMON);
static_assert(kSdfDiff == SDF_DIFF && kSdfOther == SDF_OTHER);
static_assert(kSdfRunning == SDF_RUNNING && kSdfLsampl == SDF_LSAMPL);
static_assert(static_cast<unsigned>(Aref::kGround) == AREF_GROUND);
static_assert(static_cast<unsigned>(Aref::kCommon) == AREF_COMMON);
static_assert(static_cast<unsigned>(Aref::kDiff) == AREF_DIFF);
static_assert(static_cast<unsigned>(Aref::kOther) == AREF_OTHER);
static_assert(static_cast<unsigned>(RangeUnit::kVolt) == UNIT_volt);
static_assert(static_cast<unsigned>(RangeUnit::kMilliampere) == UNIT_mA);
static_assert(static_cast<unsigned>(RangeUnit::kNone) == UNIT_none);
static_assert(ComediPolynomial::kMaxOrder + 1 == COMEDI_MAX_NUM_POLYNOMIAL_COEFFICIENTS);

namespace {

const char kCheckHint[] = "; check with `ipamacs hw-info --rig FILE`";

std::string sub_call(const char* call, unsigned subdevice) {
  return std::string(call) + "(subdevice " + std::to_string(subdevice) + ")";
}

class ComedilibDevice final : public ComediDevice {
 public:
  ComedilibDevice(std::string path, comedi_t* dev, std::unique_ptr<DeviceLock> lock)
      : lock_(std::move(lock)), path_(std::move(path)), dev_(dev) {
    const int n = comedi_get_n_subdevices(dev_);
    if (n < 0) fail("comedi_get_n_subdevices");
    n_subdevices_ = static_cast<unsigned>(n);
    leftover_.resize(n_subdevices_);
    for (std::vector<unsigned char>& l : leftover_) l.reserve(4);  // read_buffer: no allocation
    // Streaming reads must never block the control loop.
    const int fd = comedi_fileno(dev_);
    const int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0) {
      const std::string reason = std::strerror(errno);
      comedi_close(dev_);
      throw ComediError(path_, "fcntl(O_NONBLOCK)", reason);
    }
  }

  ~ComedilibDevice() override {
    for (unsigned s = 0; s < n_subdevices_; ++s) {
      const int f = comedi_get_subdevice_flags(dev_, s);
      if (f >= 0 && (f & SDF_RUNNING)) comedi_cancel(dev_, s);
    }
    if (calibration_) comedi_cleanup_calibration(calibration_);
    comedi_close(dev_);
  }

  const std::string& device_name() const override { return path_; }
  std::string driver_name() const override {
    const char* s = comedi_get_driver_name(dev_);
    return s ? s : "?";
  }
  std::string board_name() const override {
    const char* s = comedi_get_board_name(dev_);
    return s ? s : "?";
  }
  unsigned n_subdevices() const override { return n_subdevices_; }

  SubdeviceType subdevice_type(unsigned s) const override {
    const int t = comedi_get_subdevice_type(dev_, s);
    if (t < 0) fail(sub_call("comedi_get_subdevice_type", s));
    return static_cast<SubdeviceType>(t);
  }
  std::uint32_t subdevice_flags(unsigned s) const override {
    const int f = comedi_get_subdevice_flags(dev_, s);
    if (f < 0) fail(sub_call("comedi_get_subdevice_flags", s));
    return static_cast<std::uint32_t>(f);
  }
  unsigned n_channels(unsigned s) const override {
    const int n = comedi_get_n_channels(dev_, s);
    if (n < 0) fail(sub_call("comedi_get_n_channels", s));
    return static_cast<unsigned>(n);
  }
  std::uint32_t maxdata(unsigned s, unsigned channel) const override {
    const lsampl_t m = comedi_get_maxdata(dev_, s, channel);
    if (m == 0) fail(sub_call("comedi_get_maxdata", s));
    return m;
  }
  unsigned n_ranges(unsigned s, unsigned channel) const override {
    const int n = comedi_get_n_ranges(dev_, s, channel);
    if (n < 0) fail(sub_call("comedi_get_n_ranges", s));
    return static_cast<unsigned>(n);
  }
  ComediRange range(unsigned s, unsigned channel, unsigned r) const override {
    const comedi_range* cr = comedi_get_range(dev_, s, channel, r);
    if (!cr) fail(sub_call("comedi_get_range", s));
    return {cr->min, cr->max, static_cast<RangeUnit>(cr->unit)};
  }
  std::size_t buffer_size_bytes(unsigned s) const override {
    if (!(subdevice_flags(s) & (SDF_CMD_READ | SDF_CMD_WRITE))) return 0;
    const int n = comedi_get_buffer_size(dev_, s);
    if (n < 0) fail(sub_call("comedi_get_buffer_size", s));
    return static_cast<std::size_t>(n);
  }

  std::uint32_t data_read(unsigned s, unsigned channel, unsigned r, Aref aref) override {
    lsampl_t v = 0;
    if (comedi_data_read(dev_, s, channel, r, static_cast<unsigned>(aref), &v) < 0) {
      fail(sub_call("comedi_data_read", s));
    }
    return v;
  }
  void data_write(unsigned s, unsigned channel, unsigned r, Aref aref, std::uint32_t raw) override {
    if (comedi_data_write(dev_, s, channel, r, static_cast<unsigned>(aref), raw) < 0) {
      fail(sub_call("comedi_data_write", s));
    }
  }

  int command_test(ComediCommand& c) override {
    comedi_cmd cmd;
    unsigned chanlist[ComediCommand::kMaxChannels];
    to_cmd(c, &cmd, chanlist);
    const int r = comedi_command_test(dev_, &cmd);
    if (r < 0) fail(sub_call("comedi_command_test", c.subdevice));
    c.scan_period_ns = cmd.scan_begin_arg;
    c.convert_period_ns = cmd.convert_arg;
    if (!c.continuous) c.stop_scans = cmd.stop_arg;
    return r;
  }
  void command(const ComediCommand& c) override {
    comedi_cmd cmd;
    unsigned chanlist[ComediCommand::kMaxChannels];
    to_cmd(c, &cmd, chanlist);
    // read() on the file serves the read subdevice; make it this one.
    if (comedi_get_read_subdevice(dev_) != static_cast<int>(c.subdevice) &&
        comedi_set_read_subdevice(dev_, c.subdevice) < 0) {
      fail(sub_call("comedi_set_read_subdevice", c.subdevice));
    }
    leftover_[c.subdevice].clear();
    if (comedi_command(dev_, &cmd) < 0) fail(sub_call("comedi_command", c.subdevice));
    if (scratch_.size() < 4096 * 4) scratch_.resize(4096 * 4);
  }
  void cancel(unsigned s) override {
    if (comedi_cancel(dev_, s) < 0) fail(sub_call("comedi_cancel", s));
  }

  std::size_t read_buffer(unsigned s, std::uint32_t* out, std::size_t max) override {
    const std::size_t bytes = sample_bytes_of(s);
    std::vector<unsigned char>& left = leftover_[s];
    std::size_t n = 0;
    while (n < max) {
      // Whole samples only; a sample split between two read()s waits in `left`.
      const std::size_t want = std::min((max - n) * bytes - left.size(), scratch_.size());
      const ssize_t got = ::read(comedi_fileno(dev_), scratch_.data(), want);
      if (got < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) break;
        if (errno == EINTR) continue;
        if (errno == EPIPE) {
          if (n > 0) return n;  // the samples before the overrun first
          throw ComediOverflowError(path_, sub_call("read", s),
                                    "buffer overflow (Broken pipe): samples were lost");
        }
        fail(sub_call("read", s));
      }
      if (got == 0) break;  // command ended and drained
      std::size_t i = 0;
      const std::size_t total = static_cast<std::size_t>(got);
      while (i < total) {
        left.push_back(scratch_[i++]);
        if (left.size() == bytes) {
          std::uint32_t v = 0;
          if (bytes == 2) {
            sampl_t x;
            std::memcpy(&x, left.data(), 2);
            v = x;
          } else {
            lsampl_t x;
            std::memcpy(&x, left.data(), 4);
            v = x;
          }
          out[n++] = v;
          left.clear();
        }
      }
    }
    return n;
  }

  void configure_pulse_train(unsigned s, const PulseTrain& t) override {
    // comedi's demo/gpct_pulse_generator.c: count down, toggle on terminal count, reload
    // alternately from load A (low time) and load B (high time).
    if (comedi_reset(dev_, s) < 0) fail(sub_call("comedi_reset", s));
    if (comedi_set_gate_source(dev_, s, 0, 0, NI_GPCT_DISABLED_GATE_SELECT | CR_EDGE) < 0 ||
        comedi_set_gate_source(dev_, s, 0, 1, NI_GPCT_DISABLED_GATE_SELECT | CR_EDGE) < 0) {
      fail(sub_call("comedi_set_gate_source", s));
    }
    const unsigned mode = NI_GPCT_COUNTING_MODE_NORMAL_BITS | NI_GPCT_OUTPUT_TC_TOGGLE_BITS |
                          NI_GPCT_LOADING_ON_TC_BIT | NI_GPCT_RELOAD_SOURCE_SWITCHING_BITS |
                          NI_GPCT_COUNTING_DIRECTION_DOWN_BITS | NI_GPCT_LOAD_B_SELECT_BIT |
                          NI_GPCT_STOP_ON_GATE_BITS | NI_GPCT_NO_HARDWARE_DISARM_BITS;
    if (comedi_set_counter_mode(dev_, s, 0, mode) < 0) {
      fail(sub_call("comedi_set_counter_mode", s));
    }
    data_write(s, 0, 0, Aref::kGround, t.initial_ticks);
    data_write(s, 1, 0, Aref::kGround, t.low_ticks);
    data_write(s, 2, 0, Aref::kGround, t.high_ticks);
    const unsigned period_ns = static_cast<unsigned>(std::lround(t.timebase_ns));
    if (comedi_set_clock_source(dev_, s, 0, NI_GPCT_TIMEBASE_1_CLOCK_SRC_BITS, period_ns) < 0) {
      fail(sub_call("comedi_set_clock_source", s));
    }
  }
  void configure_quadrature_encoder(unsigned s, std::uint32_t initial) override {
    // comedi's demo/gpct_encoder.c.
    if (comedi_reset(dev_, s) < 0) fail(sub_call("comedi_reset", s));
    if (comedi_set_gate_source(dev_, s, 0, 0, NI_GPCT_DISABLED_GATE_SELECT | CR_EDGE) < 0 ||
        comedi_set_gate_source(dev_, s, 0, 1, NI_GPCT_DISABLED_GATE_SELECT | CR_EDGE) < 0) {
      fail(sub_call("comedi_set_gate_source", s));
    }
    const unsigned common = NI_GPCT_COUNTING_DIRECTION_HW_UP_DOWN_BITS;
    if (comedi_set_counter_mode(dev_, s, 0, NI_GPCT_COUNTING_MODE_QUADRATURE_X4_BITS | common) <
        0) {
      // E-series counters have no quadrature decoder: count SOURCE edges, UP_DOWN pin.
      if (comedi_set_counter_mode(dev_, s, 0, NI_GPCT_COUNTING_MODE_NORMAL_BITS | common) < 0) {
        fail(sub_call("comedi_set_counter_mode", s));
      }
    }
    if (comedi_set_clock_source(dev_, s, 0, NI_GPCT_SOURCE_PIN_i_CLOCK_SRC_BITS, 0) < 0) {
      fail(sub_call("comedi_set_clock_source", s));
    }
    data_write(s, 0, 0, Aref::kGround, initial);
  }
  void arm(unsigned s) override {
    if (comedi_arm(dev_, s, NI_GPCT_ARM_IMMEDIATE) < 0) fail(sub_call("comedi_arm", s));
  }
  void disarm(unsigned s) override {
    if (comedi_disarm(dev_, s) < 0) fail(sub_call("comedi_disarm", s));
  }
  void reset_counter(unsigned s) override {
    if (comedi_reset(dev_, s) < 0) fail(sub_call("comedi_reset", s));
  }

  void dio_config(unsigned s, unsigned line, bool output) override {
    if (comedi_dio_config(dev_, s, line, output ? COMEDI_OUTPUT : COMEDI_INPUT) < 0) {
      fail(sub_call("comedi_dio_config", s));
    }
  }
  void dio_write(unsigned s, unsigned line, bool high) override {
    if (comedi_dio_write(dev_, s, line, high ? 1u : 0u) < 0) {
      fail(sub_call("comedi_dio_write", s));
    }
  }

  CalibrationResult apply_calibration(unsigned s, unsigned channel, unsigned r,
                                      Aref aref) override {
    if (subdevice_flags(s) & SDF_SOFT_CALIBRATED) return CalibrationResult::kSoftwareOnly;
    const std::string file = calibration_path();
    if (file.empty()) return CalibrationResult::kNoCalibrationFile;
    if (comedi_apply_calibration(dev_, s, channel, r, static_cast<unsigned>(aref), file.c_str()) <
        0) {
      fail(sub_call("comedi_apply_calibration", s) + " with " + file);
    }
    hardware_calibrated_ = true;
    return CalibrationResult::kApplied;
  }

  ComediConverter converter(unsigned s, unsigned channel, unsigned r,
                            ConversionDirection direction) override {
    ComediConverter out;
    const comedi_conversion_direction dir =
        direction == ConversionDirection::kToPhysical ? COMEDI_TO_PHYSICAL : COMEDI_FROM_PHYSICAL;
    if (subdevice_flags(s) & SDF_SOFT_CALIBRATED) {
      if (!calibration_) {
        const std::string file = calibration_path();
        if (!file.empty()) calibration_ = comedi_parse_calibration_file(file.c_str());
      }
      comedi_polynomial_t p;
      if (calibration_ && comedi_get_softcal_converter(s, channel, r, dir, calibration_, &p) == 0) {
        out.polynomial.order = p.order;
        out.polynomial.expansion_origin = p.expansion_origin;
        for (unsigned i = 0; i <= ComediPolynomial::kMaxOrder; ++i) {
          out.polynomial.coefficients[i] = p.coefficients[i];
        }
        out.source = ConverterSource::kSoftCalibrated;
        return out;
      }
    }
    const ComediRange rg = range(s, channel, r);
    const std::uint32_t md = maxdata(s, channel);
    out.polynomial = direction == ConversionDirection::kToPhysical ? linear_to_physical(rg, md)
                                                                   : linear_from_physical(rg, md);
    out.source = hardware_calibrated_ ? ConverterSource::kHardwareCalibrated
                                      : ConverterSource::kUncalibrated;
    return out;
  }

 private:
  [[noreturn]] void fail(const std::string& call) const {
    throw ComediError(path_, call, comedi_strerror(comedi_errno()));
  }

  std::size_t sample_bytes_of(unsigned s) {
    if (s >= n_subdevices_) throw ComediError(path_, sub_call("read", s), "no such subdevice");
    return sample_bytes(s);
  }

  // The default calibration file (comedi_calibrate writes it), or "" when there is none.
  std::string calibration_path() const {
    char* p = comedi_get_default_calibration_path(dev_);
    if (!p) return {};
    std::string file(p);
    std::free(p);
    struct stat st;
    if (::stat(file.c_str(), &st) != 0) return {};
    return file;
  }

  static void to_cmd(const ComediCommand& c, comedi_cmd* cmd, unsigned* chanlist) {
    std::memset(cmd, 0, sizeof(*cmd));
    for (std::size_t i = 0; i < c.n_channels; ++i) {
      chanlist[i] = CR_PACK(c.channels[i].channel, c.channels[i].range,
                            static_cast<unsigned>(c.channels[i].aref));
    }
    cmd->subdev = c.subdevice;
    cmd->start_src = TRIG_NOW;
    cmd->start_arg = 0;
    cmd->scan_begin_src = TRIG_TIMER;
    cmd->scan_begin_arg = c.scan_period_ns;
    cmd->convert_src = TRIG_TIMER;
    cmd->convert_arg = c.convert_period_ns;
    cmd->scan_end_src = TRIG_COUNT;
    cmd->scan_end_arg = static_cast<unsigned>(c.n_channels);
    cmd->stop_src = c.continuous ? TRIG_NONE : TRIG_COUNT;
    cmd->stop_arg = c.continuous ? 0 : c.stop_scans;
    cmd->chanlist = chanlist;
    cmd->chanlist_len = static_cast<unsigned>(c.n_channels);
  }

  std::unique_ptr<DeviceLock> lock_;  // released after comedi_close (members go last)
  std::string path_;
  comedi_t* dev_;
  unsigned n_subdevices_ = 0;
  bool hardware_calibrated_ = false;
  comedi_calibration_t* calibration_ = nullptr;
  std::vector<unsigned char> scratch_;
  std::vector<std::vector<unsigned char>> leftover_;  // per subdevice, < one sample
};

}  // namespace

std::unique_ptr<ComediDevice> open_comedi_device(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    const int e = errno;
    if (e == ENOENT || e == ENOTDIR) {
      throw ComediError(path, "open",
                        std::string("no such device node: is the comedi kernel module for your "
                                    "board loaded (e.g. `sudo modprobe ni_pcimio` for the NI "
                                    "PCI-6035E) and the board configured (comedi_config)?") +
                            kCheckHint);
    }
    throw ComediError(path, "open", std::string(std::strerror(e)) + kCheckHint);
  }
  if (!S_ISCHR(st.st_mode)) {
    throw ComediError(path, "open",
                      std::string("not a character device: expected a comedi device node such "
                                  "as /dev/comedi0") +
                          kCheckHint);
  }
  if (::access(path.c_str(), R_OK | W_OK) != 0) {
    const int e = errno;
    if (e == EACCES || e == EPERM) {
      throw ComediError(path, "open",
                        std::string("permission denied: add yourself to the iocard group (and "
                                    "log in again) or fix the udev rules for /dev/comedi*") +
                            kCheckHint);
    }
    throw ComediError(path, "open", std::string(std::strerror(e)) + kCheckHint);
  }
  // One ipamacs per board: the lock before comedi_open, so a board in use is not touched.
  char real[PATH_MAX];
  auto lock = std::make_unique<DeviceLock>(
      device_lock_name("comedi", ::realpath(path.c_str(), real) ? std::string(real) : path), path,
      "board");
  comedi_loglevel(0);  // errors come back as exceptions, not on stderr
  comedi_t* dev = comedi_open(path.c_str());
  if (!dev) {
    throw ComediError(path, "comedi_open",
                      std::string(comedi_strerror(comedi_errno())) +
                          " (is a board attached to this node? comedi_config)" + kCheckHint);
  }
  return std::make_unique<ComedilibDevice>(path, dev, std::move(lock));
}

}  // namespace ipamacs::hw
