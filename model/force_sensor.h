#pragma once
// The 2-D strain-gauge force transducer on the Z carriage (docs/model.md#force-sensor): two
// cantilever channels (lateral X, normal Z), each a damped second-order beam whose tip meets
// the environment, and the signal chain bridge → amplifier → DAQ.
//
// Beam, per channel, tip deflection w relative to the carriage (mm), in contact with
// the environment's law F_env = C + K·(R − q) − D·q̇ at tip coordinate q = base + w:
//
//   (m + m_add)·ẅ + (c + D)·ẇ + (k_F(y) + K)·w = C + K·(R − base) − D·v_base
//
// m = k_F(y₀)/(2π·f_n)² puts the free resonance at f_n for the lever arm at Y = 0,
// c = 2·ζ·√(k_F·m). The interval's law and carriage motion are held (midpoint), and
// the beam is advanced by the exact oscillator step, so a stiff "rigid" contact is
// stable.
//
// Sign convention of the readings (as the published rig and its pattern files use
// it): the sensor reports the force it exerts ON the object along +axis, F = −k_F(y)·w,
// and its bridge voltage is U = −k_U(y)·w. Pressing down onto a surface therefore reads
// negative (the F(−1) of docs/file_formats.md#patterns presses with 1 mN); carrying a hanging
// weight reads +m·g, so U/F = slope·y + offset > 0 as in the calibration. The beam pushes back
// on its carriage with +k_F·w = −F along +axis.
//
// Signal chain per sample: U = −k_U(y)·w + crosstalk·U_other + amplifier offset
// + (noise + drift)·U/F(y₀), noise and drift generated in mN at the reference lever
// arm (they are electronic: the same volts at any lever arm), then quantised by the
// ADC. Units: mm, mm/s, mN, V, kg (1 mN/kg = 1 mm/s²).
//
//   ForceSensor sensor(params, /*seed=*/1);
//   sensor.advance(h, base, law, y_stage);
//   ForceSample s = sensor.sample(t, y_stage);

#include <cstdint>

#include "model/adc.h"
#include "model/damped_oscillator.h"
#include "model/environment.h"
#include "model/force_calibration.h"
#include "model/sensor_noise.h"

namespace ipamacs::model {

struct BeamParams {
  double resonance_hz = 30.0;   ///< free resonance at the lever arm of Y = 0
  double damping_ratio = 0.15;  ///< ζ (settable; the published pure spring had 0)
  void validate() const;
};

struct SensorChannelParams {
  ChannelCalibration calibration;
  BeamParams beam;
  NoiseParams noise;
  DriftParams drift;
  double amplifier_offset_v = 0.0;
  /// The bridge amplifier's Butterworth low-pass (model/low_pass_filter.h) between bridge and
  /// ADC: cutoff [Hz] (0: none) and order 1…8.
  double amplifier_cutoff_hz = 0.0;
  int amplifier_order = 2;
};

struct ForceSensorParams {
  SensorChannelParams x;  ///< lateral
  SensorChannelParams z;  ///< normal
  AdcParams adc;
  double sample_rate_hz = 1000.0;  ///< DAQ clock
  bool noise_enabled = true;
  /// DAQ → host latency of a sample [s]: a sample taken at t is readable from t + latency.
  double host_latency_s = 0.0;
  void validate() const;
};

/// The reference transducer (docs/model.md#reference-values calibration, reference noise, drift
/// off).
ForceSensorParams reference_force_sensor();

/// Carriage motion over one interval (midpoint position and velocity).
struct CarriageMotion {
  double x_mm = 0.0, y_mm = 0.0, z_mm = 0.0;
  double vx_mm_s = 0.0, vz_mm_s = 0.0;
};

struct ForceSample {
  double time_s = 0.0;
  double volts_x = 0.0, volts_z = 0.0;  ///< after the ADC
  std::int32_t code_x = 0, code_z = 0;
  bool saturated_x = false, saturated_z = false;
};

class ForceSensor {
 public:
  /// Throws std::invalid_argument on invalid parameters.
  ForceSensor(const ForceSensorParams& params, std::uint64_t seed);

  /// Advances both beams by h_s with the carriage motion and contact law held.
  void advance(double h_s, const CarriageMotion& carriage, const ContactLaw& law);
  /// The DAQ sample at time t_s (draws the next noise values).
  ForceSample sample(double t_s, double y_stage_mm);

  double deflection_x_mm() const { return wx_; }
  double deflection_z_mm() const { return wz_; }
  double deflection_velocity_x_mm_s() const { return vx_; }
  double deflection_velocity_z_mm_s() const { return vz_; }
  /// True (noise-free) forces the beams measure, k_F(y)·w [mN].
  double true_force_x_mn(double y_stage_mm) const;
  double true_force_z_mn(double y_stage_mm) const;
  /// Noise-free bridge voltages k_U(y)·w [V] (before crosstalk, offset, noise, ADC).
  double bridge_x_v(double y_stage_mm) const;
  double bridge_z_v(double y_stage_mm) const;
  double effective_mass_x_kg() const { return mass_x_; }
  double effective_mass_z_kg() const { return mass_z_; }
  const ForceSensorParams& params() const { return params_; }

 private:
  void advance_channel(double& w, double& v, DampedOscillatorStep& step, double mass,
                       double damping_ratio, const ChannelCalibration& cal, double arm, double base,
                       double base_v, const ChannelLaw& law, double h);

  ForceSensorParams params_;
  double mass_x_, mass_z_;
  double wx_ = 0.0, vx_ = 0.0, wz_ = 0.0, vz_ = 0.0;
  DampedOscillatorStep step_x_, step_z_;
  ChannelNoise noise_x_, noise_z_;
};

}  // namespace ipamacs::model
