#include "hw/sim/model_servo_io.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::hw {
namespace {

ModelServoIoOptions validated(const ModelServoIoOptions& o) {
  o.validate();
  return o;
}

// Mid-count, so that the encoder reads the intended count exactly (as model::Stage starts).
double start_mm(const ModelServoIoOptions& o) {
  const double counts_per_mm = o.counts_per_rev * o.drive.pitch_rev_per_mm;
  return (std::round(o.position_mm * counts_per_mm) + 0.5) / counts_per_mm;
}

}  // namespace

void ModelServoIoOptions::validate() const {
  drive.validate();
  integrator.validate();
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("model servo I/O: ") + name +
                                  " must be finite and > 0");
    }
  };
  if (counts_per_rev <= 0)
    throw std::invalid_argument("model servo I/O: counts_per_rev must be > 0");
  positive(tick_s, "tick_s");
  positive(command_limit_v, "command_limit_v");
  positive(amplifier_gain_v_per_v, "amplifier_gain_v_per_v");
  if (!std::isfinite(position_mm)) {
    throw std::invalid_argument("model servo I/O: position_mm must be finite");
  }
}

ModelServoIoOptions ModelServoIoOptions::for_stage(const model::StageParams& stage,
                                                   double command_limit_v) {
  ModelServoIoOptions o;
  o.drive = stage.drive;
  o.integrator = stage.integrator;
  o.counts_per_rev = static_cast<std::int32_t>(stage.counts_per_rev);
  o.tick_s = stage.units.cycle_s;
  o.command_limit_v = command_limit_v;
  o.amplifier_gain_v_per_v = stage.supply_v / command_limit_v;
  return o;
}

ModelServoIo::ModelServoIo(const ModelServoIoOptions& options)
    : options_(validated(options)),
      drive_(options_.drive, options_.integrator, start_mm(options_)),
      encoder_(options_.counts_per_rev, options_.drive.pitch_rev_per_mm) {}

std::int64_t ModelServoIo::read_encoder_counts() {
  return encoder_.counts(drive_.encoder_angle_rad());
}

void ModelServoIo::hold(double command_v) {
  command_v_ = std::clamp(command_v, -options_.command_limit_v, options_.command_limit_v);
  drive_.set_voltage(command_v_ * options_.amplifier_gain_v_per_v);
  if (options_.advance_per_write) {
    ++ticks_;
    // Absolute tick times (not accumulated increments), as model::Stage keeps them.
    drive_.advance_to(base_s_ + static_cast<double>(ticks_) * options_.tick_s);
  }
}

void ModelServoIo::write_command_v(double volts) {
  if (!std::isfinite(volts)) {
    throw std::invalid_argument("model servo I/O: non-finite command voltage");
  }
  ++writes_;
  hold(volts);
}

void ModelServoIo::safe_off() noexcept {
  ++safe_offs_;
  try {
    hold(0.0);
  } catch (...) {
    ++failures_;
  }
}

void ModelServoIo::advance(double dt_s) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("model servo I/O: advance() needs a finite dt ≥ 0");
  }
  base_s_ += dt_s;
  drive_.advance_to(base_s_ + static_cast<double>(ticks_) * options_.tick_s);
}

}  // namespace ipamacs::hw
