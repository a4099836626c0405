#pragma once
// The linearised sampled force loop of the control program (the "why" of the smoothing study,
// experiments/filter_study.h): phase and gain margins, closed-loop poles and the step response
// of the difference equations, for a gains set and a smoothing of the measured force.
//
// At period T (step n at t_n = n·T), with the sensor pressed against the rigid surface (beam
// and contact static: F = k·(z_c − z)), the stage moving the commanded velocity v_n over
// [t_n, t_{n+1}] (velocity correction), and the force read as the mean of the last N samples
// at spacing Δ before t_n:
//   w_n   = −k·v_n                                      force rate [mN/s]
//   y_n+1 = y_n + T·w_n,   ȳ_n = y_n − D·w_{n−1},   D = (N − 1)·Δ/2
//   u_n   = ȳ_n (mean), or u_n = α·ȳ_n + (1 − α)·u_{n−1} (low-pass, α = T/(1/(2πf_c) + T))
//   median: treated as the mean (a median of a ramp is its middle value)
//   e_n   = r − u_n,  w_n = (G/T₀)·(e_n + (T/(Ti·T₀))·Σe + (Td/T)·(e_n − e_{n−1}))
// (the rate-independent law of controller/force_pid.h; the published law is the same with
// T = T₀; k cancels). Open loop
//   L(z) = (G/T₀)·(1 + (T/(Ti·T₀))/(1 − z⁻¹) + (Td/T)·(1 − z⁻¹)) · H(z) · z⁻¹·(T/(1 − z⁻¹) − D)
// with H = 1 (mean) or α/(1 − (1 − α)z⁻¹). A command delay of d periods multiplies L by z⁻ᵈ.
// N is min(samples, round(T/Δ)) (samples = 0: all of a period's), at least 1.
//
// analyse_linear_loop() reports the phase margin and its crossover frequency (|L| = 1, the
// last crossing below Nyquist), the gain margin above the crossover (so the G at which the
// loop would oscillate, G·GM) and its frequency, the largest closed-loop |z| (≥ 1: unstable)
// and the least-damped complex closed-loop pole pair as damping ratio ζ and frequency, from
// s = ln(z)/T. The phase starts at −180° at DC (the PI's integral and the stage's integrator;
// the PI zero lifts it). linear_step_response() runs the same difference equations from a
// step preload → reference at n = 0 (|w| clipped at max_rate_mn_s; initial state as after the
// control program's per-pattern PID reset: Σe = 0, e_{−1} = 0).
//
// Bad input: none is checked; the gains are expected valid (ForcePidGains::validate()) and
// T, T₀, Δ > 0. No phase crossing above the gain crossover gives gain_margin = inf and
// phase_crossover_hz = NaN; no gain crossover gives NaN margins.
//
//   LinearLoop l = analyse_linear_loop(gains, {controller::SmoothingKind::kMean, 10, 10.0},
//                                      0.02, 0.02, 0.001);   // l.phase_margin_deg, l.critical_g

#include <cstddef>
#include <string>
#include <vector>

#include "controller/force_pid.h"
#include "controller/smoothing.h"

namespace ipamacs::tuning {

/// One smoothing configuration of the control program.
struct SmoothingCase {
  controller::SmoothingKind kind = controller::SmoothingKind::kMean;
  std::size_t samples = 10;  ///< last N samples of each period
  double cutoff_hz = 10.0;   ///< low-pass only
  /// "mean 10", "lowpass 10 Hz (mean 10 first)".
  std::string text() const;
};

/// The linearised loop of one case (see the header comment).
struct LinearLoop {
  double phase_margin_deg = 0.0;
  double crossover_hz = 0.0;  ///< |L| = 1
  double gain_margin = 0.0;   ///< 1/|L| where the phase is −180° (inf if never)
  double phase_crossover_hz = 0.0;
  double critical_g = 0.0;    ///< G·gain margin: the loop gain at which it would oscillate
  double pair_damping = 1.0;  ///< ζ of the least-damped complex closed-loop pole pair (1: none)
  double pair_frequency_hz = 0.0;
  double largest_pole = 0.0;  ///< max |z| of the closed loop (≥ 1: unstable)
};

/// L(z) and the closed-loop poles for the gains and smoothing at period T and reference
/// period T₀ (published form: pass T₀ = T). sample_spacing_s: the DAQ's Δ.
/// delay_periods: extra whole periods between computing a command and its action (a slower
/// command path than the simulated rig's; 0 for the rig as modelled).
LinearLoop analyse_linear_loop(const controller::ForcePidGains& gains, const SmoothingCase& c,
                               double period_s, double reference_period_s, double sample_spacing_s,
                               int delay_periods = 0);

/// The linear model's response u_n (the smoothed pressing force [mN]) to a step preload →
/// reference at n = 0, for `periods` periods; the force rate |w| is clipped at max_rate_mn_s
/// (k times the force-feedback velocity limit).
std::vector<double> linear_step_response(const controller::ForcePidGains& gains,
                                         const SmoothingCase& c, double period_s,
                                         double reference_period_s, double sample_spacing_s,
                                         double preload_mn, double reference_mn, long periods,
                                         double max_rate_mn_s = 1e300, int delay_periods = 0);

}  // namespace ipamacs::tuning
