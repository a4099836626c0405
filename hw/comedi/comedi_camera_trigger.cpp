#include "hw/comedi/comedi_camera_trigger.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "hw/realtime_clock.h"

namespace ipamacs::hw {

void ComediCameraConfig::validate() const {
  if (!(duty > 0.0 && duty < 1.0)) throw std::invalid_argument("duty: expected a number in (0, 1)");
  if (!(timebase_hz > 0.0) || !std::isfinite(timebase_hz)) {
    throw std::invalid_argument("timebase_hz: expected a finite number > 0");
  }
  if (max_ticks < 2) throw std::invalid_argument("max_ticks: expected at least 2");
}

PulseTrain camera_pulse_train(const ComediCameraConfig& config, double rate_hz) {
  config.validate();
  const double max_ticks = config.max_ticks;
  // Both halves must fit: the longer one bounds the period from above; one tick each, below.
  const double longest = std::max(config.duty, 1.0 - config.duty);
  const double max_period = std::floor(max_ticks / longest);
  const double lowest_hz = config.timebase_hz / max_period;
  const double min_period = std::max(2.0, std::ceil(1.0 / std::min(config.duty, 1 - config.duty)));
  const double highest_hz = config.timebase_hz / min_period;
  auto fail = [&](const std::string& why) {
    std::ostringstream m;
    m.precision(6);
    m << "camera trigger rate " << rate_hz << " Hz " << why << ": the counter's "
      << static_cast<int>(std::lround(std::log2(max_ticks + 1.0))) << "-bit registers at "
      << config.timebase_hz / 1e6 << " MHz (duty " << config.duty << ") give " << lowest_hz
      << " Hz … " << highest_hz << " Hz (lowest rate " << lowest_hz << " Hz)";
    throw std::invalid_argument(m.str());
  };
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) fail("is not a positive number");
  const double period = std::round(config.timebase_hz / rate_hz);
  if (period > max_period) fail("is too low");
  if (period < min_period) fail("is too high");
  PulseTrain t;
  t.timebase_ns = 1e9 / config.timebase_hz;
  t.high_ticks = static_cast<std::uint32_t>(std::round(period * config.duty));
  if (t.high_ticks < 1) t.high_ticks = 1;
  t.low_ticks = static_cast<std::uint32_t>(period) - t.high_ticks;
  if (t.low_ticks < 1) {
    t.low_ticks = 1;
    t.high_ticks = static_cast<std::uint32_t>(period) - 1;
  }
  t.initial_ticks = 2;
  return t;
}

ComediCameraTrigger::ComediCameraTrigger(ComediDevice& device, ComediCameraConfig config,
                                         Clock* clock)
    : device_(device), config_(std::move(config)), clock_(clock) {
  config_.validate();
  if (!clock_) {
    own_clock_ = std::make_unique<RealTimeClock>();
    clock_ = own_clock_.get();
  }
  const unsigned s = config_.counter_subdevice;
  if (s >= device_.n_subdevices() || device_.subdevice_type(s) != SubdeviceType::kCounter) {
    throw std::invalid_argument(device_.device_name() + ": subdevice " + std::to_string(s) +
                                " is not a counter (see `ipamacs hw-info`)");
  }
}

ComediCameraTrigger::~ComediCameraTrigger() {
  try {
    halt();
  } catch (const std::exception&) {
  }
}

void ComediCameraTrigger::halt() {
  if (!running_) return;
  running_ = false;
  device_.disarm(config_.counter_subdevice);
  device_.reset_counter(config_.counter_subdevice);
}

void ComediCameraTrigger::start(double rate_hz, double duration_s) {
  if (!(rate_hz >= 0.0) || !(duration_s >= 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("camera trigger: rate and duration must be >= 0");
  }
  halt();
  edges_pending_ = false;
  if (rate_hz == 0.0) return;
  if (config_.frame_limit) {
    const double frames = rate_hz * duration_s;
    const std::size_t limit = config_.frame_limit(rate_hz);
    if (frames > static_cast<double>(limit)) {
      std::ostringstream m;
      m << "camera trigger: " << rate_hz << " Hz for " << duration_s << " s needs " << frames
        << " frames but the buffer at this rate holds " << limit
        << " (docs/control_laws.md#camera-trigger)";
      throw std::invalid_argument(m.str());
    }
  }
  const PulseTrain train = camera_pulse_train(config_, rate_hz);
  const unsigned s = config_.counter_subdevice;
  device_.configure_pulse_train(s, train);
  train_ = train;
  period_s_ = static_cast<double>(train.high_ticks + train.low_ticks) / config_.timebase_hz;
  device_.arm(s);
  running_ = true;
  edges_pending_ = true;
  t0_s_ = clock_->now_s();
  end_s_ = t0_s_ + duration_s;
  next_edge_ = 0;
}

void ComediCameraTrigger::stop() {
  edges_pending_ = false;
  halt();
  if (!stop_error_.empty()) {
    const std::string e = std::move(stop_error_);
    stop_error_.clear();
    throw ComediError(device_.device_name(), "stopping the camera trigger", e);
  }
}

std::size_t ComediCameraTrigger::read_edges(double* out, std::size_t max) {
  if (!edges_pending_) return 0;
  const double now = clock_->now_s();
  std::size_t n = 0;
  while (n < max) {
    const double edge = t0_s_ + static_cast<double>(next_edge_) * period_s_;
    if (edge >= end_s_ - 1e-12) {
      edges_pending_ = false;
      break;
    }
    if (edge > now + 1e-12) break;
    out[n++] = edge;
    ++next_edge_;
  }
  if (running_ && now >= end_s_) {
    try {
      halt();
    } catch (const std::exception& e) {
      stop_error_ = e.what();
    }
  }
  return n;
}

}  // namespace ipamacs::hw
