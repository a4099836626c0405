#include "model/force_sensor.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {
namespace {

constexpr double kTwoPi = 6.283185307179586;

double beam_mass_kg(const SensorChannelParams& p) {
  const double k = p.calibration.stiffness_mn_per_mm(p.calibration.lever_arm_mm(0.0));
  const double w = kTwoPi * p.beam.resonance_hz;
  return k / (w * w);  // mN/mm = N/m
}

// Different seeds per channel, derived from the rig's seed.
std::uint64_t channel_seed(std::uint64_t seed, std::uint64_t channel) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (channel + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

void BeamParams::validate() const {
  if (!(resonance_hz > 0.0) || !std::isfinite(resonance_hz)) {
    throw std::invalid_argument("beam resonance_hz must be > 0");
  }
  if (!(damping_ratio >= 0.0) || !std::isfinite(damping_ratio)) {
    throw std::invalid_argument("beam damping_ratio must be >= 0");
  }
}

void ForceSensorParams::validate() const {
  for (const SensorChannelParams* c : {&x, &z}) {
    c->calibration.validate();
    c->beam.validate();
    c->noise.validate();
    c->drift.validate();
    if (!(c->amplifier_cutoff_hz >= 0.0) || !std::isfinite(c->amplifier_cutoff_hz)) {
      throw std::invalid_argument("amplifier_cutoff_hz must be >= 0 Hz and finite (0: none)");
    }
    if (c->amplifier_order < 1 || c->amplifier_order > 8) {
      throw std::invalid_argument("amplifier_order must be in [1, 8]");
    }
  }
  if (!(host_latency_s >= 0.0) || host_latency_s > 1.0) {
    throw std::invalid_argument("sensor host_latency_s must be in [0, 1] s");
  }
  adc.validate();
  if (!(sample_rate_hz > 0.0) || sample_rate_hz > 200e3) {
    throw std::invalid_argument("DAQ sample_rate_hz must be in (0, 200000]");
  }
}

ForceSensorParams reference_force_sensor() {
  ForceSensorParams p;
  p.x.calibration = reference_calibration_x();
  p.z.calibration = reference_calibration_z();
  p.x.noise = reference_noise_x();
  p.z.noise = reference_noise_z();
  p.x.drift = reference_drift_x();
  p.z.drift = reference_drift_z();
  return p;
}

ForceSensor::ForceSensor(const ForceSensorParams& params, std::uint64_t seed)
    : params_(params),
      mass_x_(0.0),
      mass_z_(0.0),
      noise_x_(params.x.noise, params.x.drift, channel_seed(seed, 0)),
      noise_z_(params.z.noise, params.z.drift, channel_seed(seed, 1)) {
  params_.validate();
  mass_x_ = beam_mass_kg(params_.x);
  mass_z_ = beam_mass_kg(params_.z);
  if (params_.x.amplifier_cutoff_hz > 0.0) {
    amp_x_.emplace(params_.x.amplifier_cutoff_hz, params_.x.amplifier_order);
  }
  if (params_.z.amplifier_cutoff_hz > 0.0) {
    amp_z_.emplace(params_.z.amplifier_cutoff_hz, params_.z.amplifier_order);
  }
  reset_amplifiers(0.0);
}

// The amplifier's input u (docs/model.md#amplifier): bridge voltage plus crosstalk.
double ForceSensor::amplifier_input_x_v(double y) const {
  return bridge_x_v(y) + params_.x.calibration.crosstalk * bridge_z_v(y);
}

double ForceSensor::amplifier_input_z_v(double y) const {
  return bridge_z_v(y) + params_.z.calibration.crosstalk * bridge_x_v(y);
}

void ForceSensor::reset_amplifiers(double y) {
  if (amp_x_) amp_x_->reset(amplifier_input_x_v(y));
  if (amp_z_) amp_z_->reset(amplifier_input_z_v(y));
}

double ForceSensor::amplifier_x_v(double y) const {
  return amp_x_ ? amp_x_->output() : amplifier_input_x_v(y);
}

double ForceSensor::amplifier_z_v(double y) const {
  return amp_z_ ? amp_z_->output() : amplifier_input_z_v(y);
}

void ForceSensor::advance_channel(double& w, double& v, DampedOscillatorStep& step, double mass,
                                  double damping_ratio, const ChannelCalibration& cal, double arm,
                                  double base, double base_v, const ChannelLaw& law, double h) {
  const double k_beam = cal.stiffness_mn_per_mm(arm);
  const double c_beam = 2.0 * damping_ratio * std::sqrt(k_beam * mass);
  const double m = mass + law.added_mass_kg;
  const double c = c_beam + law.damping_mn_s_per_mm;
  const double k = k_beam + law.stiffness_mn_per_mm;
  const double f = law.constant_mn + law.stiffness_mn_per_mm * (law.rest_mm - base) -
                   law.damping_mn_s_per_mm * base_v;
  step.advance(w, v, m, c, k, f, h);
}

void ForceSensor::advance(double h, const CarriageMotion& carriage, const ContactLaw& law) {
  // The amplifier's input is held at its trapezoid mean over the step (header: error and why).
  const double ux0 = amp_x_ ? amplifier_input_x_v(carriage.y_mm) : 0.0;
  const double uz0 = amp_z_ ? amplifier_input_z_v(carriage.y_mm) : 0.0;
  advance_channel(wx_, vx_, step_x_, mass_x_, params_.x.beam.damping_ratio, params_.x.calibration,
                  params_.x.calibration.lever_arm_mm(carriage.y_mm), carriage.x_mm,
                  carriage.vx_mm_s, law.x, h);
  advance_channel(wz_, vz_, step_z_, mass_z_, params_.z.beam.damping_ratio, params_.z.calibration,
                  params_.z.calibration.lever_arm_mm(carriage.y_mm), carriage.z_mm,
                  carriage.vz_mm_s, law.z, h);
  if (amp_x_) amp_x_->step(0.5 * (ux0 + amplifier_input_x_v(carriage.y_mm)), h);
  if (amp_z_) amp_z_->step(0.5 * (uz0 + amplifier_input_z_v(carriage.y_mm)), h);
}

// The sensor reports the force it exerts on the object, −k_F·w (see header).
double ForceSensor::true_force_x_mn(double y) const {
  const ChannelCalibration& c = params_.x.calibration;
  return -c.stiffness_mn_per_mm(c.lever_arm_mm(y)) * wx_;
}

double ForceSensor::true_force_z_mn(double y) const {
  const ChannelCalibration& c = params_.z.calibration;
  return -c.stiffness_mn_per_mm(c.lever_arm_mm(y)) * wz_;
}

double ForceSensor::bridge_x_v(double y) const {
  const ChannelCalibration& c = params_.x.calibration;
  return -c.volts_per_mm(c.lever_arm_mm(y)) * wx_;
}

double ForceSensor::bridge_z_v(double y) const {
  const ChannelCalibration& c = params_.z.calibration;
  return -c.volts_per_mm(c.lever_arm_mm(y)) * wz_;
}

ForceSample ForceSensor::sample(double t, double y) {
  const ChannelCalibration& cx = params_.x.calibration;
  const ChannelCalibration& cz = params_.z.calibration;
  const double bx = bridge_x_v(y), bz = bridge_z_v(y);
  // Without a filter the expression is the one before the amplifier existed (bit for bit).
  double ux = amp_x_ ? amp_x_->output() + params_.x.amplifier_offset_v
                     : bx + cx.crosstalk * bz + params_.x.amplifier_offset_v;
  double uz = amp_z_ ? amp_z_->output() + params_.z.amplifier_offset_v
                     : bz + cz.crosstalk * bx + params_.z.amplifier_offset_v;
  if (params_.noise_enabled) {
    ux += noise_x_.next(t) * cx.volts_per_mn(cx.lever_arm_mm(0.0));
    uz += noise_z_.next(t) * cz.volts_per_mn(cz.lever_arm_mm(0.0));
  }
  const AdcSample ax = quantise(ux, params_.adc), az = quantise(uz, params_.adc);
  ForceSample s;
  s.time_s = t;
  s.volts_x = ax.volts;
  s.volts_z = az.volts;
  s.code_x = ax.code;
  s.code_z = az.code;
  s.saturated_x = ax.saturated;
  s.saturated_z = az.saturated;
  return s;
}

}  // namespace ipamacs::model
