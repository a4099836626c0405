#pragma once
// The linearised sampled force loop of the control program (the "why" of the smoothing study,
// experiments/filter_study.h): phase and gain margins, closed-loop poles and the step response
// of the difference equations, for a gains set, a smoothing of the measured force and the plant
// between command and reading (command delay, bridge amplifier).
//
// At period T (step n at t_n = n·T), with the sensor pressed against the rigid surface (beam
// and contact static: F = k·(z_c − z)), the stage moving the commanded velocity v_n over
// [t_n, t_{n+1}] (velocity correction), and the force read as the mean of the last N samples
// at spacing Δ before t_n:
//   w_n   = −k·v_n                                      force rate [mN/s]
//   y_n+1 = y_n + T·w_n,   ȳ_n = y_n − D_w·w_{n−1},   D_w = (N − 1)·Δ/2
//   u_n   = ȳ_n (mean), or u_n = α·ȳ_n + (1 − α)·u_{n−1} (low-pass, α = T/(1/(2πf_c) + T))
//   median: treated as the mean (a median of a ramp is its middle value)
//   e_n   = r − u_n,  w_n = (G/T₀)·(e_n + (T/(Ti·T₀))·Σe + (Td/T)·(e_n − e_{n−1}))
// (the rate-independent law of controller/force_pid.h; the published law is the same with
// T = T₀; k cancels). Open loop
//   L(z) = (G/T₀)·(1 + (T/(Ti·T₀))/(1 − z⁻¹) + (Td/T)·(1 − z⁻¹)) · H(z) · P(z)
// with H = 1 (mean) or α/(1 − (1 − α)z⁻¹), and the plant P = ȳ/w, which for the plant as
// above (no delay, no amplifier) is P(z) = z⁻¹·(T/(1 − z⁻¹) − D_w).
// N is min(samples, round(T/Δ)) (samples = 0: all of a period's), at least 1.
//
// The plant with a command delay and the amplifier (LoopPlant; docs/control_laws.md#loop-plant):
// a command delay D ≥ 0 (the rig's command path, [command_path] latency_s; any D, not only whole
// periods) and the Z channel's bridge amplifier, a Butterworth low-pass of order n_a and cutoff
// f_a between force and sampler (model/low_pass_filter.h; [sensor.z] amplifier_cutoff_hz,
// amplifier_order). Its continuous part, state x = [y, amplifier states] (1 + n_a values),
//   ẋ = A·x + B·w(t − D),   m = C·x   (ẏ = w; m: the amplifier's output, or y without one)
// is discretised exactly together with the sampler (an exact sampled-data model, not a
// frequency-domain approximation): w(t) is the zero-order hold of w_n, so with
// D = N_d·T + δ, 0 ≤ δ < T, the interval [t_n, t_n+1) sees w_{n−N_d−1} on [t_n, t_n + δ) and
// w_{n−N_d} on [t_n + δ, t_n+1) — each held value is split across two sampling intervals:
//   x_{n+1} = Φ(T)·x_n + Γ₀·w_{n−N_d} + Γ₁·w_{n−N_d−1},
//   Γ₀ = Γ(T − δ),  Γ₁ = Φ(T − δ)·Γ(δ),  Φ(h) = e^{A·h},  Γ(h) = ∫₀ʰ e^{A·τ}dτ·B
// (the modified z-transform with m = 1 − δ/T; for a/(s + a): Γ₀ = 1 − e^{−a·m·T},
// Γ₁ = e^{−a·m·T} − e^{−a·T}). The reading is the mean of the N DAQ samples m(t_n − s_i),
// s_i = a_s + i·Δ (a_s: the newest sample's age, LoopPlant::sample_age_s). Sample i lies
// σ_i = j_i·T − s_i ∈ (0, T] into the interval that starts at t_{n−j_i}, j_i = ⌊s_i/T⌋ + 1:
//   m(t_n − s_i) = C·Φ(σ_i)·x_{n−j_i} + α_i·w_{n−j_i−N_d−1} + β_i·w_{n−j_i−N_d},
//   σ_i ≤ δ: α_i = C·Γ(σ_i), β_i = 0;   σ_i > δ: α_i = C·Φ(σ_i − δ)·Γ(δ), β_i = C·Γ(σ_i − δ),
// so, with q = z⁻¹, Δ(q) = det(I − q·Φ) and adj(I − q·Φ) (Faddeev–LeVerrier),
//   P(q) = (1/N)·Σ_i q^{j_i+N_d}·[q·C·Φ(σ_i)·adj(I − qΦ)·(Γ₀ + Γ₁·q) + Δ(q)·(α_i·q + β_i)] / Δ(q).
// Without amplifier, D = 0 and a_s = 0 this is exactly the P(z) above (Φ = 1, Γ(h) = h, j_i = 1,
// σ_i = T − iΔ). Without amplifier the closed forms Φ = 1, Γ(h) = h are used; with one, Φ and
// Γ come from the exponential of the augmented matrix [[A, B], [0, 0]]·h.
//
// analyse_linear_loop() reports the phase margin and its crossover frequency (|L| = 1, the
// last crossing below Nyquist), the gain margin above the crossover (so the G at which the
// loop would oscillate, G·GM; for a negative phase margin, where no −180° crossing lies above
// the crossover, the last one below it: GM < 1, the G below which the loop is stable) and its
// frequency, the largest closed-loop |z| (≥ 1: unstable)
// and the least-damped complex closed-loop pole pair as damping ratio ζ and frequency, from
// s = ln(z)/T. The phase starts at −180° at DC (the PI's integral and the stage's integrator;
// the PI zero lifts it); the delay and the amplifier only remove phase. linear_step_response()
// runs the same difference equations (the state-space form above, in the time domain) from a
// step preload → reference at n = 0 (|w| clipped at max_rate_mn_s; initial state as after the
// control program's per-pattern PID reset: Σe = 0, e_{−1} = 0; the plant at rest at the preload,
// w = 0 before n = 0).
//
// Bad input: none is checked in the analysis; the gains are expected valid
// (ForcePidGains::validate()), T, T₀, Δ > 0 and the plant valid (LoopPlant::validate() throws
// std::invalid_argument naming the field). No phase crossing above the gain crossover gives
// gain_margin = inf and phase_crossover_hz = NaN; no gain crossover gives NaN margins.
//
//   LinearLoop l = analyse_linear_loop(gains, {controller::SmoothingKind::kMean, 10, 10.0},
//                                      0.02, 0.02, 0.001, LoopPlant{0.03, 10.0, 2});

#include <complex>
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

/// What lies between the command and the read force besides the stage's integrator (see the
/// header comment). All zero: the rig as modelled before issue 16.
struct LoopPlant {
  double command_delay_s = 0.0;      ///< D ≥ 0: command issued at t_n acts from t_n + D
  double amplifier_cutoff_hz = 0.0;  ///< f_a of the Z bridge amplifier's Butterworth (0: none)
  int amplifier_order = 2;           ///< n_a, 1…8 (only with f_a > 0)
  double sample_age_s = 0.0;         ///< a_s ≥ 0: age of the newest sample read at t_n
  /// Throws std::invalid_argument naming the field (negative or non-finite values, order).
  void validate() const;
  /// "no delay, no amplifier", "delay 30 ms, amplifier 10 Hz order 2".
  std::string text() const;
};

/// The discrete plant P(q) = ȳ_n/w_n of the header comment: numerator and denominator in
/// ascending powers of q = z⁻¹ (den[0] = 1).
struct SampledPlant {
  std::vector<double> num, den;
  /// P at frequency f_hz, q = e^{−j·2π·f·T}.
  std::complex<double> at(double f_hz, double period_s) const;
};

/// The plant for smoothing window `c` (only its sample count matters) at period T and DAQ
/// spacing Δ. Throws what plant.validate() throws.
SampledPlant sampled_plant(const LoopPlant& plant, const SmoothingCase& c, double period_s,
                           double sample_spacing_s);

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

/// L(z) and the closed-loop poles for the gains, smoothing and plant at period T and reference
/// period T₀ (published form: pass T₀ = T). sample_spacing_s: the DAQ's Δ.
LinearLoop analyse_linear_loop(const controller::ForcePidGains& gains, const SmoothingCase& c,
                               double period_s, double reference_period_s, double sample_spacing_s,
                               const LoopPlant& plant);
/// The same with a command delay of delay_periods whole periods (LoopPlant{delay·T}), no
/// amplifier.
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
                                         double max_rate_mn_s, const LoopPlant& plant);
/// The same with a command delay of delay_periods whole periods, no amplifier.
std::vector<double> linear_step_response(const controller::ForcePidGains& gains,
                                         const SmoothingCase& c, double period_s,
                                         double reference_period_s, double sample_spacing_s,
                                         double preload_mn, double reference_mn, long periods,
                                         double max_rate_mn_s = 1e300, int delay_periods = 0);

}  // namespace ipamacs::tuning
