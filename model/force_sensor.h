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
// Signal chain per sample (docs/model.md#force-sensor): the bridge voltage with crosstalk,
//   u(t) = −k_U(y)·w + crosstalk·(−k_U,other(y)·w_other),
// through the bridge amplifier's low-pass L (docs/model.md#amplifier), then
//   U = L[u] + amplifier offset + (noise + drift)·U/F(y₀),
// noise and drift generated in mN at the reference lever arm (they are electronic: the same
// volts at any lever arm), then quantised by the ADC. Units: mm, mm/s, mN, V, kg
// (1 mN/kg = 1 mm/s²).
//
// Amplifier (SensorChannelParams::amplifier_cutoff_hz > 0; 0: L is the identity and the
// chain is bit for bit the one without it): a Butterworth low-pass of order n, cutoff f_c
// (model/low_pass_filter.h),
//   |H(j·2πf)| = 1/√(1 + (f/f_c)^{2n}),   arg H = −Σ_k atan2(2ζ_k·r, 1 − r²) − [n odd]·atan r,
// r = f/f_c, ζ_k = sin((2k − 1)π/(2n)); DC gain 1, so statics and calibration are unchanged.
// - What it filters: u, the bridge voltage the beam's dynamics produce (crosstalk is in the
//   transducer, so it is filtered too). The beam is not changed by it (no feedback).
// - Where the noise enters: after the amplifier, at the ADC input. The noise model
//   (model/sensor_noise.h: σ, the 10-sample-mean reduction, the AR pole) is what was measured
//   at the ADC output of the real rig, amplifier included; filtering it again would change
//   those calibrated statistics whenever a cutoff is set (and let a cutoff fit confound the
//   noise's colour with the filter). So the noise statistics are the configured ones at any
//   cutoff. The amplifier's offset is its output's, also after L.
// - Stepping: advance(h) steps L over the same interval h as the beams (the rig splits each
//   servo cycle at the DAQ sample instants), with u held at the trapezoid mean
//   (u(start) + u(end))/2 of the interval (both at the interval's lever arm). For a sine at ω
//   the held values are the interval midpoint's, scaled by cos(ωh/2): no delay (no phase error
//   to first order) and a gain error ≈ (ωh)²/6, 1.1e-4 at 10 Hz for the rig's h ≤ 409.6 µs. A
//   step that starts within an interval is seen as a ramp over it (a delay of ≤ h/2). Through
//   the rig, the filtered samples are H applied to the unfiltered ones to within an effective
//   time shift of ≈ 2 µs (1e-4 rad at 10 Hz): within a sub-interval the beam moves towards the
//   carriage held at its midpoint, not along the straight line the trapezoid assumes (the rig's
//   discretisation; the exact mean of u over each interval, tried, fares no better: 3 µs).
// - Initial state: steady at the bridge voltage at construction (the beams start undeflected:
//   0 V); reset_amplifiers() makes it steady at the present bridge voltage.
// - Bad input: validate() refuses a cutoff < 0 or not finite and an order outside 1…8.
//
//   ForceSensor sensor(params, /*seed=*/1);
//   sensor.advance(h, carriage, law);
//   ForceSample s = sensor.sample(t, y_stage);

#include <cstdint>
#include <optional>

#include "model/adc.h"
#include "model/damped_oscillator.h"
#include "model/environment.h"
#include "model/force_calibration.h"
#include "model/low_pass_filter.h"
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
  /// The DAQ sample at time t_s (draws the next noise values). With an amplifier, the filter's
  /// output at the end of the last advance() (the caller advances to t_s first).
  ForceSample sample(double t_s, double y_stage_mm);
  /// Makes each amplifier filter steady at its present input (no-op without one).
  void reset_amplifiers(double y_stage_mm);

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
  /// The amplifier's output L[u] [V] (before offset, noise, ADC); without a filter, u itself.
  double amplifier_x_v(double y_stage_mm) const;
  double amplifier_z_v(double y_stage_mm) const;
  double effective_mass_x_kg() const { return mass_x_; }
  double effective_mass_z_kg() const { return mass_z_; }
  const ForceSensorParams& params() const { return params_; }

 private:
  double amplifier_input_x_v(double y_stage_mm) const;
  double amplifier_input_z_v(double y_stage_mm) const;
  void advance_channel(double& w, double& v, DampedOscillatorStep& step, double mass,
                       double damping_ratio, const ChannelCalibration& cal, double arm, double base,
                       double base_v, const ChannelLaw& law, double h);

  ForceSensorParams params_;
  double mass_x_, mass_z_;
  double wx_ = 0.0, vx_ = 0.0, wz_ = 0.0, vz_ = 0.0;
  DampedOscillatorStep step_x_, step_z_;
  ChannelNoise noise_x_, noise_z_;
  std::optional<LowPassFilter> amp_x_, amp_z_;  // empty: cutoff 0
};

}  // namespace ipamacs::model
