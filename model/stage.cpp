#include "model/stage.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {

using pmd::accel_to_fixed;
using pmd::command_to_duty;
using pmd::fixed_to_velocity;
using pmd::kFixedOne;
using pmd::mm_to_counts;
using pmd::PmdUnits;
using pmd::velocity_to_fixed;

namespace {

PmdUnits units_of(const StageParams& p) {
  PmdUnits u = p.units;
  u.counts_per_mm = p.counts_per_mm();
  return u;
}
}  // namespace

void StageParams::validate() const {
  drive.validate();
  integrator.validate();
  servo.validate();
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("stage parameter ") + name + " must be > 0");
    }
  };
  positive(units.cycle_s, "servo_cycle_s");
  positive(counts_per_rev, "counts_per_rev");
  positive(supply_v, "supply_v");
  AxisParams::validate();  // travel_mm, max_velocity_mm_s, acceleration_mm_s2 (in this order)
}

// The servo gains are the card's reference registers (pmd/axis_params.cpp derives them from
// this stage's linearised plant); tests/model/stage_test.cpp certifies them on the model.
StageParams default_stage_params(bool vertical) {
  StageParams p;
  p.drive.vertical = vertical;
  p.drive.carried_mass_kg = vertical ? 0.35 : 1.0;
  p.servo = pmd::reference_servo_gains();
  return p;
}

Stage::Stage(const StageParams& params, double position_mm)
    : params_(params),
      units_(units_of(params)),
      drive_(params.drive, params.integrator,
             // Start mid-count so that the encoder reads the intended count exactly.
             (std::round(position_mm * units_of(params).counts_per_mm) + 0.5) /
                 units_of(params).counts_per_mm),
      tg_(mm_to_counts(position_mm, units_)),
      filter_(params.servo),
      encoder_(static_cast<std::int32_t>(params.counts_per_rev), params.drive.pitch_rev_per_mm) {
  params_.validate();
  encoder_counts_ = previous_counts_ = read_encoder();
}

std::int64_t Stage::read_encoder() const { return encoder_.counts(drive_.encoder_angle_rad()); }

void Stage::validate_motion(double velocity_mm_s, double accel_mm_s2, double decel_mm_s2) const {
  if (!(std::fabs(velocity_mm_s) <= params_.max_velocity_mm_s)) {
    throw std::invalid_argument("velocity " + std::to_string(velocity_mm_s) +
                                " mm/s exceeds the stage maximum of " +
                                std::to_string(params_.max_velocity_mm_s) + " mm/s");
  }
  if (!(accel_mm_s2 > 0.0) || !(decel_mm_s2 > 0.0)) {
    throw std::invalid_argument("acceleration and deceleration must be > 0");
  }
}

void Stage::move_to(double target_mm, double velocity_mm_s, double accel_mm_s2,
                    double decel_mm_s2) {
  validate_motion(velocity_mm_s, accel_mm_s2, decel_mm_s2);
  if (!(velocity_mm_s > 0.0)) throw std::invalid_argument("move velocity must be > 0");
  if (open_loop_) close_loop();
  tg_.move_to(mm_to_counts(target_mm, units_), velocity_to_fixed(velocity_mm_s, units_),
              accel_to_fixed(accel_mm_s2, units_), accel_to_fixed(decel_mm_s2, units_));
}

void Stage::set_velocity(double velocity_mm_s, double accel_mm_s2, double decel_mm_s2) {
  validate_motion(velocity_mm_s, accel_mm_s2, decel_mm_s2);
  if (open_loop_) close_loop();
  tg_.set_velocity(velocity_to_fixed(velocity_mm_s, units_), accel_to_fixed(accel_mm_s2, units_),
                   accel_to_fixed(decel_mm_s2, units_));
}

void Stage::stop(double decel_mm_s2) {
  if (!(decel_mm_s2 > 0.0)) throw std::invalid_argument("deceleration must be > 0");
  tg_.stop(accel_to_fixed(decel_mm_s2, units_));
}

void Stage::abrupt_stop() { tg_.abrupt_stop(); }

void Stage::set_motor_command(std::int16_t command) {
  open_loop_ = true;
  following_error_ = 0;
  motor_command_ = command;
}

void Stage::close_loop() {
  open_loop_ = false;
  tg_.reset(encoder_counts_);
  filter_.reset();
}

void Stage::step() {
  if (!open_loop_) {
    tg_.step();
    following_error_ = tg_.position_counts() - encoder_counts_;
    motor_command_ = filter_.update(following_error_, tg_.velocity(), tg_.acceleration());
  }
  drive_.set_voltage(command_to_duty(motor_command_) * params_.supply_v);
  ++cycles_;
  drive_.advance_to(time_s());
  previous_counts_ = encoder_counts_;
  encoder_counts_ = read_encoder();
}

void Stage::run_until(double t_s) {
  while (time_s() < t_s) step();
}

double Stage::actual_position_mm() const {
  return static_cast<double>(encoder_counts_) / units_.counts_per_mm;
}

double Stage::commanded_position_mm() const {
  return static_cast<double>(tg_.position_fixed()) / kFixedOne / units_.counts_per_mm;
}

double Stage::actual_velocity_mm_s() const {
  return static_cast<double>(encoder_counts_ - previous_counts_) / units_.counts_per_mm /
         units_.cycle_s;
}

double Stage::commanded_velocity_mm_s() const { return fixed_to_velocity(tg_.velocity(), units_); }

double Stage::armature_voltage_v() const {
  return command_to_duty(motor_command_) * params_.supply_v;
}

}  // namespace ipamacs::model
