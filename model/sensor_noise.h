#pragma once
// Seedable coloured noise, spikes and warm-up drift of one force channel, in mN
// (docs/model.md#force-sensor). The sensor converts the sum to volts with the channel's U/F.
//
// Noise, per sample n (one call of ChannelNoise::next()):
//
//   x_n = a_n + w_n,   a_n = φ·a_{n−1} + e_n,   e_n ~ N(0, σ_e²),   w_n ~ N(0, σ_w²)
//
// Stationary AR variance σ_a² = σ_e²/(1 − φ²); raw variance σ² = σ_a² + σ_w²; autocorrelation
// ρ_k = f·φ^k (k ≥ 1) with the AR fraction f = σ_a²/σ². The variance of a mean of N = 10
// consecutive samples (the controller's smoothing, docs/control_laws.md#smoothing) is
//
//   Var(x̄_N) = (1/N²)·Σ_i Σ_j Cov(x_i, x_j) = (1/N²)·[N·σ² + 2·Σ_{k=1}^{N−1} (N − k)·σ_a²·φ^k]
//            = σ_w²/N + σ_a²·h_N(φ)
//   h_N(φ)   = (1/N)·[1 + 2·Σ_{k=1}^{N−1} (1 − k/N)·φ^k]
//            = (1/N)·[(1 + φ)/(1 − φ) − 2·φ·(1 − φ^N) / (N·(1 − φ)²)]      (φ < 1)
//
// h_N rises monotonically from h_N(0) = 1/N (white) to h_N(1) = 1 (fully correlated). Asking
// for σ(x̄_N) = σ/r (r = mean10_reduction) gives 1/r² = (1 − f)/N + f·h_N(φ), solved by
//
//   f = (1/r² − 1/N) / (h_N(φ) − 1/N).
//
// Choice of φ: ar_coefficient (default 0.9, a correlation time −1/(f_s·ln φ) ≈ 9.5 ms at 1 kHz,
// i.e. coloured below ~17 Hz, the band of the damped beam and amplifier) is kept and f solved.
// With φ = 0.9 this reaches every r ≥ 1/√h_N(0.9) ≈ 1.17; the reference channels need
// f ≈ 0.076 (X, r = 2.6) and f ≈ 0.392 (Z, r = 1.7). For a smaller r the fraction would exceed
// 1, so the model becomes pure AR(1) (f = 1) with φ ∈ (ar_coefficient, 1) solved from
// h_N(φ) = 1/r² by bisection. Both branches meet at f = 1, so the whole range 1 < r ≤ √10
// (r = √10: white, f = 0) is covered continuously. solve_noise_split() returns the result.
//
// Spikes (Z channel, air movement on the glass plate; off while spike_rate_hz = 0): Poisson
// arrivals t_j at spike_rate_hz, each a pulse s_j·A_j·exp(−(t − t_j)/τ_s) for t ≥ t_j, with a
// random sign s_j = ±1 and |A_j| uniform in [0.5, 1.5]·spike_amplitude_mn.
//
// Drift after switch-on at t = 0 (off unless DriftParams::enabled):
//
//   d(t) = A·(1 − exp(−t/τ)) + r(t),   A = amplitude_mn·(1 + amplitude_scatter_frac·z),
//   dr   = σ_rw·exp(−t/τ)·dW,          z ~ N(0, 1) once per seed,
//
// a repeatable settling trend whose amplitude scatters from one switch-on (seed) to the next,
// plus a random walk that dies out as the electronics warm up (Var r(∞) = σ_rw²·τ/2). The
// increments of r are drawn with their exact variance σ_rw²·(τ/2)·(e^{−2t₀/τ} − e^{−2t₁/τ}),
// so the drift's distribution does not depend on the sampling times.
//
// Random numbers: std::mt19937_64 (whose output the standard fixes) with our own uniform
// conversion and Box–Muller transform, not std::normal_distribution or
// std::uniform_real_distribution, whose outputs are implementation-defined. The same
// parameters and seed give a bit-identical sequence with the same libm; noise, spikes and drift
// draw from separate streams, so switching spikes or drift on leaves the background unchanged.
//
//   ChannelNoise z(reference_noise_z(), DriftParams{}, /*seed=*/20080607);
//   double n_mn = z.next(t_s);  // one call per DAQ sample, t_s non-decreasing

#include <cstdint>
#include <random>

namespace ipamacs::model {

/// Samples per mean of the smoothing the noise figures refer to (docs/model.md#reference-values:
/// mean over 10).
inline constexpr int kMeanWindowSamples = 10;
/// √10, the σ reduction of a 10-sample mean of white noise (the largest allowed reduction).
inline constexpr double kWhiteMean10Reduction = 3.1622776601683795;

/// Coloured noise of one channel. Default-constructed: no noise (σ = 0).
struct NoiseParams {
  double sigma_mn = 0.0;  ///< raw (per-sample) σ [mN], ≥ 0
  /// σ(raw) / σ(mean of 10 consecutive samples), in (1, √10]; √10 is white noise.
  double mean10_reduction = kWhiteMean10Reduction;
  double sample_rate_hz = 1000.0;   ///< rate the σ figures refer to; call next() at this rate
  double ar_coefficient = 0.9;      ///< preferred AR pole φ per sample, in [0, 1)
  double spike_rate_hz = 0.0;       ///< mean spike rate [1/s], in [0, sample_rate_hz]; 0 = off
  double spike_amplitude_mn = 0.0;  ///< typical |peak| of a spike [mN], ≥ 0
  double spike_decay_s = 0.01;      ///< spike decay time constant τ_s [s], > 0

  /// Throws std::invalid_argument naming the first field that is non-finite or out of range.
  void validate() const;
};

/// The AR(1) + white split that realises a NoiseParams (see the header comment).
struct NoiseSplit {
  double phi = 0.0;                  ///< AR pole φ actually used (moot when f = 0)
  double ar_fraction = 0.0;          ///< f = σ_a²/σ², in [0, 1]
  double sigma_ar_mn = 0.0;          ///< σ_a, stationary σ of the AR part [mN]
  double sigma_innovation_mn = 0.0;  ///< σ_e = σ_a·√(1 − φ²) [mN]
  double sigma_white_mn = 0.0;       ///< σ_w [mN]

  /// ρ_k = f·φ^k of the noise output, k ≥ 1 (ρ_0 = 1).
  double autocorrelation(int lag) const;
};

/// h_N(φ): Var(mean of n consecutive samples) / σ_a² for a unit AR(1) with pole φ ∈ [0, 1].
double ar_mean_variance_factor(double phi, int n);

/// Solves the split for p. Throws std::invalid_argument if p.validate() does.
NoiseSplit solve_noise_split(const NoiseParams& p);

/// X (lateral) channel, docs/model.md#force-sensor: σ = 0.043 mN at 1 kHz, 10-sample mean reduces σ
/// 2.6×.
NoiseParams reference_noise_x();
/// Z (normal) channel, docs/model.md#force-sensor: σ = 0.025 mN at 1 kHz, reduction 1.7. Spikes are
/// off (rate 0) but have a typical shape (0.2 mN, 10 ms); set spike_rate_hz (e.g. 0.1) to enable.
NoiseParams reference_noise_z();

/// Warm-up drift after switch-on (t = 0). Off by default.
struct DriftParams {
  bool enabled = false;
  double amplitude_mn = 0.0;               ///< settled offset A of the trend [mN], signed
  double time_constant_s = 125.0;          ///< τ [s], > 0 (125 s: within 2 % by 500 s)
  double amplitude_scatter_frac = 0.0;     ///< 1σ relative scatter of A per seed, ≥ 0
  double random_walk_mn_per_sqrt_s = 0.0;  ///< σ_rw at switch-on [mN/√s], ≥ 0

  /// Throws std::invalid_argument naming the first field that is non-finite or out of range.
  void validate() const;
};

/// Reference X drift shape: A = 1 mN ± 20 %, τ = 125 s, random walk settling to σ ≈ 0.04 mN.
/// Returned with enabled = false: set enabled to switch it on.
DriftParams reference_drift_x();
/// Reference Z drift shape (Z worse than X): A = 3 mN ± 20 %, τ = 125 s, walk σ ≈ 0.12 mN.
/// Returned with enabled = false: set enabled to switch it on.
DriftParams reference_drift_z();

/// Noise + spikes + drift generator of one channel; state is one switch-on of the amplifier.
class ChannelNoise {
 public:
  /// Throws std::invalid_argument if noise.validate() or drift.validate() does.
  ChannelNoise(const NoiseParams& noise, const DriftParams& drift, std::uint64_t seed);

  /// Noise + spikes + drift [mN] of the next sample, taken at absolute time t_s [s] since
  /// switch-on. The coloured part advances one sample per call; spikes and drift follow t_s.
  /// t_s should not decrease: an earlier or non-finite time is taken as the previous one, a
  /// negative time as 0. Spikes that arrived more than 50·spike_decay_s before t_s (possible
  /// only after a jump in t_s) are skipped and not counted. Never throws, never allocates.
  double next(double t_s) noexcept;

  /// Restarts at switch-on (t = 0) with a new seed; the AR state is drawn from its stationary
  /// distribution, so the first samples are statistically like any other.
  void reset(std::uint64_t seed);

  const NoiseParams& noise_params() const { return noise_; }
  const DriftParams& drift_params() const { return drift_; }
  const NoiseSplit& split() const { return split_; }
  /// Spikes that have arrived since switch-on.
  std::uint64_t spike_count() const { return spike_count_; }
  /// Drift part d(t) [mN] of the last sample (exactly 0 while drift is disabled).
  double drift_mn() const { return drift_mn_; }
  /// This switch-on's settled trend amplitude A [mN] (0 while drift is disabled).
  double drift_amplitude_mn() const { return drift_amplitude_mn_; }

 private:
  // One deterministic stream of uniform and normal variates.
  class Stream {
   public:
    void seed(std::uint64_t s);
    double uniform() noexcept;           // [0, 1)
    double uniform_open_low() noexcept;  // (0, 1]
    double normal() noexcept;            // N(0, 1), Box–Muller
    bool coin() noexcept;

   private:
    std::mt19937_64 rng_;
    double spare_ = 0.0;
    bool has_spare_ = false;
  };

  NoiseParams noise_;
  DriftParams drift_;
  NoiseSplit split_;
  Stream noise_stream_, spike_stream_, drift_stream_;
  double ar_mn_ = 0.0;
  double t_last_s_ = 0.0;
  double spike_mn_ = 0.0;
  double next_spike_s_ = 0.0;
  std::uint64_t spike_count_ = 0;
  double drift_amplitude_mn_ = 0.0;
  double walk_mn_ = 0.0;
  double drift_mn_ = 0.0;
};

}  // namespace ipamacs::model
