#include "model/sensor_noise.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ipamacs::model {
namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSpikeHorizonDecays = 50.0;

void require(bool ok, const char* field, const char* rule, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string(field) + " must be " + rule + " (got " +
                                std::to_string(value) + ")");
  }
}

// splitmix64: decorrelated stream seeds from one user seed (mt19937_64 seeded with nearby
// integers starts in nearby states otherwise).
std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

void NoiseParams::validate() const {
  require(std::isfinite(sigma_mn) && sigma_mn >= 0.0, "NoiseParams.sigma_mn", "finite and >= 0",
          sigma_mn);
  // A relative slack of 1e-12 accepts a computed √10 (e.g. 10/std::sqrt(10.0)).
  require(mean10_reduction > 1.0 && mean10_reduction <= kWhiteMean10Reduction * (1.0 + 1e-12),
          "NoiseParams.mean10_reduction", "in (1, sqrt(10)]", mean10_reduction);
  require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0, "NoiseParams.sample_rate_hz",
          "finite and > 0", sample_rate_hz);
  require(ar_coefficient >= 0.0 && ar_coefficient < 1.0, "NoiseParams.ar_coefficient", "in [0, 1)",
          ar_coefficient);
  require(spike_rate_hz >= 0.0 && spike_rate_hz <= sample_rate_hz, "NoiseParams.spike_rate_hz",
          "in [0, sample_rate_hz]", spike_rate_hz);
  require(std::isfinite(spike_amplitude_mn) && spike_amplitude_mn >= 0.0,
          "NoiseParams.spike_amplitude_mn", "finite and >= 0", spike_amplitude_mn);
  require(std::isfinite(spike_decay_s) && spike_decay_s > 0.0, "NoiseParams.spike_decay_s",
          "finite and > 0", spike_decay_s);
}

double NoiseSplit::autocorrelation(int lag) const {
  if (lag == 0) return 1.0;
  return ar_fraction * std::pow(phi, std::abs(lag));
}

double ar_mean_variance_factor(double phi, int n) {
  // The finite sum, not the closed form: it stays exact as φ → 1.
  double sum = 0.0, phi_k = 1.0;
  for (int k = 1; k < n; ++k) {
    phi_k *= phi;
    sum += (1.0 - static_cast<double>(k) / n) * phi_k;
  }
  return (1.0 + 2.0 * sum) / n;
}

NoiseSplit solve_noise_split(const NoiseParams& p) {
  p.validate();
  constexpr int n = kMeanWindowSamples;
  const double target = 1.0 / (p.mean10_reduction * p.mean10_reduction);  // Var(x̄)/σ²
  const double excess = target - 1.0 / n;  // what the AR part must add over white noise
  NoiseSplit s;
  s.phi = p.ar_coefficient;
  const double h0 = ar_mean_variance_factor(s.phi, n);
  if (excess <= 0.0) {
    s.ar_fraction = 0.0;  // white
  } else if (excess <= h0 - 1.0 / n) {
    s.ar_fraction = excess / (h0 - 1.0 / n);
  } else {
    // Even pure AR(1) at the preferred pole is not correlated enough: raise φ until
    // h_N(φ) = 1/r². h_N is increasing with h_N(1) = 1 > 1/r², so the root is bracketed.
    double lo = s.phi, hi = 1.0;
    for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ar_mean_variance_factor(mid, n) < target ? lo : hi) = mid;
    }
    s.phi = 0.5 * (lo + hi);
    s.ar_fraction = 1.0;
  }
  s.sigma_ar_mn = p.sigma_mn * std::sqrt(s.ar_fraction);
  s.sigma_innovation_mn = s.sigma_ar_mn * std::sqrt(1.0 - s.phi * s.phi);
  s.sigma_white_mn = p.sigma_mn * std::sqrt(1.0 - s.ar_fraction);
  return s;
}

NoiseParams reference_noise_x() {
  NoiseParams p;
  p.sigma_mn = 0.043;
  p.mean10_reduction = 2.6;
  return p;
}

NoiseParams reference_noise_z() {
  NoiseParams p;
  p.sigma_mn = 0.025;
  p.mean10_reduction = 1.7;
  p.spike_rate_hz = 0.0;
  p.spike_amplitude_mn = 0.2;
  p.spike_decay_s = 0.01;
  return p;
}

void DriftParams::validate() const {
  require(std::isfinite(amplitude_mn), "DriftParams.amplitude_mn", "finite", amplitude_mn);
  require(std::isfinite(time_constant_s) && time_constant_s > 0.0, "DriftParams.time_constant_s",
          "finite and > 0", time_constant_s);
  require(std::isfinite(amplitude_scatter_frac) && amplitude_scatter_frac >= 0.0,
          "DriftParams.amplitude_scatter_frac", "finite and >= 0", amplitude_scatter_frac);
  require(std::isfinite(random_walk_mn_per_sqrt_s) && random_walk_mn_per_sqrt_s >= 0.0,
          "DriftParams.random_walk_mn_per_sqrt_s", "finite and >= 0", random_walk_mn_per_sqrt_s);
}

DriftParams reference_drift_x() {
  DriftParams d;
  d.amplitude_mn = 1.0;
  d.time_constant_s = 125.0;
  d.amplitude_scatter_frac = 0.2;
  d.random_walk_mn_per_sqrt_s = 0.005;  // σ(r(∞)) = 0.005·√62.5 ≈ 0.040 mN
  return d;
}

DriftParams reference_drift_z() {
  DriftParams d;
  d.amplitude_mn = 3.0;
  d.time_constant_s = 125.0;
  d.amplitude_scatter_frac = 0.2;
  d.random_walk_mn_per_sqrt_s = 0.015;  // σ(r(∞)) ≈ 0.119 mN
  return d;
}

void ChannelNoise::Stream::seed(std::uint64_t s) {
  rng_.seed(s);
  has_spare_ = false;
}

double ChannelNoise::Stream::uniform() noexcept {
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

double ChannelNoise::Stream::uniform_open_low() noexcept {
  return static_cast<double>((rng_() >> 11) + 1) * 0x1.0p-53;
}

double ChannelNoise::Stream::normal() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(uniform_open_low()));
  const double angle = kTwoPi * uniform();
  spare_ = r * std::sin(angle);
  has_spare_ = true;
  return r * std::cos(angle);
}

bool ChannelNoise::Stream::coin() noexcept { return (rng_() >> 63) != 0; }

ChannelNoise::ChannelNoise(const NoiseParams& noise, const DriftParams& drift, std::uint64_t seed)
    : noise_(noise), drift_(drift), split_(solve_noise_split(noise)) {
  drift_.validate();
  reset(seed);
}

void ChannelNoise::reset(std::uint64_t seed) {
  std::uint64_t state = seed;
  noise_stream_.seed(splitmix64(state));
  spike_stream_.seed(splitmix64(state));
  drift_stream_.seed(splitmix64(state));

  ar_mn_ = split_.sigma_ar_mn * noise_stream_.normal();  // stationary start
  t_last_s_ = 0.0;
  spike_mn_ = 0.0;
  spike_count_ = 0;
  next_spike_s_ = noise_.spike_rate_hz > 0.0
                      ? -std::log(spike_stream_.uniform_open_low()) / noise_.spike_rate_hz
                      : kInf;
  walk_mn_ = 0.0;
  drift_mn_ = 0.0;
  drift_amplitude_mn_ =
      drift_.enabled
          ? drift_.amplitude_mn * (1.0 + drift_.amplitude_scatter_frac * drift_stream_.normal())
          : 0.0;
}

double ChannelNoise::next(double t_s) noexcept {
  // Also catches NaN and ±inf; t_last_s_ starts at 0.
  if (!(t_s > t_last_s_) || !(t_s < kInf)) t_s = t_last_s_;
  const double t0 = t_last_s_;
  t_last_s_ = t_s;

  ar_mn_ = split_.phi * ar_mn_ + split_.sigma_innovation_mn * noise_stream_.normal();
  double x = ar_mn_ + split_.sigma_white_mn * noise_stream_.normal();

  if (noise_.spike_rate_hz > 0.0) {
    const double tau = noise_.spike_decay_s;
    spike_mn_ *= std::exp(-(t_s - t0) / tau);
    // Arrivals more than kSpikeHorizonDecays·τ_s before t_s no longer matter (< e^−50 of a
    // pulse); skipping them bounds the work after a jump in t_s. Arrivals are memoryless, so
    // restarting the process at the horizon keeps its statistics from there on.
    const double horizon_s = t_s - kSpikeHorizonDecays * tau;
    if (next_spike_s_ < horizon_s) {
      next_spike_s_ = horizon_s - std::log(spike_stream_.uniform_open_low()) / noise_.spike_rate_hz;
    }
    while (next_spike_s_ <= t_s) {
      const double magnitude = noise_.spike_amplitude_mn * (0.5 + spike_stream_.uniform());
      const double signed_mn = spike_stream_.coin() ? magnitude : -magnitude;
      spike_mn_ += signed_mn * std::exp(-(t_s - next_spike_s_) / tau);
      ++spike_count_;
      next_spike_s_ += -std::log(spike_stream_.uniform_open_low()) / noise_.spike_rate_hz;
    }
    x += spike_mn_;
  }

  if (drift_.enabled) {
    const double tau = drift_.time_constant_s;
    const double e1 = std::exp(-t_s / tau);
    if (drift_.random_walk_mn_per_sqrt_s > 0.0 && t_s > t0) {
      const double e0 = std::exp(-t0 / tau);
      const double var = drift_.random_walk_mn_per_sqrt_s * drift_.random_walk_mn_per_sqrt_s * 0.5 *
                         tau * (e0 * e0 - e1 * e1);
      walk_mn_ += std::sqrt(var > 0.0 ? var : 0.0) * drift_stream_.normal();
    }
    drift_mn_ = drift_amplitude_mn_ * (1.0 - e1) + walk_mn_;
    x += drift_mn_;
  }
  return x;
}

}  // namespace ipamacs::model
