#include "model/sensor_noise.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace ipamacs::model {
namespace {

constexpr std::uint64_t kSeed = 20080607;
constexpr double kRate = 1000.0;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr int kLongRun = 1000000;  // 10⁶ samples = 10⁵ non-overlapping 10-sample means

struct Observed {
  double raw_sigma;
  double mean10_sigma;
  double rho1;
  double rho3;
};

std::vector<double> run(ChannelNoise& c, int n, double rate_hz = kRate) {
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[i] = c.next(i / rate_hz);
  return x;
}

double mean_of(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v;
  return s / x.size();
}

double sigma_of(const std::vector<double>& x) {
  const double m = mean_of(x);
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / (x.size() - 1));
}

double autocorrelation(const std::vector<double>& x, int lag) {
  const double m = mean_of(x);
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    den += (x[i] - m) * (x[i] - m);
    if (i + lag < x.size()) num += (x[i] - m) * (x[i + lag] - m);
  }
  return num / den;
}

Observed observe(const NoiseParams& p, std::uint64_t seed = kSeed) {
  ChannelNoise c(p, DriftParams{}, seed);
  const std::vector<double> x = run(c, kLongRun);
  std::vector<double> means(x.size() / kMeanWindowSamples);
  for (std::size_t j = 0; j < means.size(); ++j) {
    double s = 0.0;
    for (int k = 0; k < kMeanWindowSamples; ++k) s += x[j * kMeanWindowSamples + k];
    means[j] = s / kMeanWindowSamples;
  }
  return {sigma_of(x), sigma_of(means), autocorrelation(x, 1), autocorrelation(x, 3)};
}

NoiseParams white(double sigma_mn) {
  NoiseParams p;
  p.sigma_mn = sigma_mn;
  p.mean10_reduction = std::sqrt(10.0);
  return p;
}

// The issue's acceptance criterion, and a tighter bound from sampling statistics: with 10⁶
// samples the standard error of the raw σ is ≤ 0.2 % and of the 10⁵-mean σ ≤ 0.5 % even for
// the most correlated case here (fallback φ ≈ 0.94), so 2 % is ≥ 4 standard errors.
constexpr double kIssueTolerance = 0.10;
constexpr double kStatisticalTolerance = 0.02;

void expect_sigmas(const NoiseParams& p, const Observed& o) {
  const double mean10 = p.sigma_mn / p.mean10_reduction;
  EXPECT_NEAR(o.raw_sigma, p.sigma_mn, kIssueTolerance * p.sigma_mn);
  EXPECT_NEAR(o.mean10_sigma, mean10, kIssueTolerance * mean10);
  EXPECT_NEAR(o.raw_sigma, p.sigma_mn, kStatisticalTolerance * p.sigma_mn);
  EXPECT_NEAR(o.mean10_sigma, mean10, kStatisticalTolerance * mean10);
}

TEST(SensorNoise, WhiteReductionConstantIsSqrt10) {
  EXPECT_EQ(kWhiteMean10Reduction, std::sqrt(10.0));
}

TEST(SensorNoise, MeanVarianceFactorMatchesClosedForm) {
  // h_10(0.5) by hand: (3 − 2·0.5·(1 − 2⁻¹⁰)/(10·0.25)) / 10 = 0.2600390625.
  EXPECT_NEAR(ar_mean_variance_factor(0.5, 10), 0.2600390625, 1e-15);
  EXPECT_DOUBLE_EQ(ar_mean_variance_factor(0.0, 10), 0.1);  // white
  EXPECT_DOUBLE_EQ(ar_mean_variance_factor(1.0, 10), 1.0);  // fully correlated
  for (double phi : {0.1, 0.6, 0.9, 0.99}) {
    const double closed =
        ((1 + phi) / (1 - phi) - 2 * phi * (1 - std::pow(phi, 10)) / (10 * (1 - phi) * (1 - phi))) /
        10;
    EXPECT_NEAR(ar_mean_variance_factor(phi, 10), closed, 1e-12) << "phi " << phi;
  }
}

TEST(SensorNoise, SplitSatisfiesBothTargetsExactly) {
  for (const NoiseParams& p : {reference_noise_x(), reference_noise_z()}) {
    const NoiseSplit s = solve_noise_split(p);
    const double var_a = s.sigma_ar_mn * s.sigma_ar_mn;
    const double var_w = s.sigma_white_mn * s.sigma_white_mn;
    EXPECT_NEAR(var_a + var_w, p.sigma_mn * p.sigma_mn, 1e-15);
    const double var_mean10 = var_w / 10 + var_a * ar_mean_variance_factor(s.phi, 10);
    const double target = p.sigma_mn / p.mean10_reduction;
    EXPECT_NEAR(std::sqrt(var_mean10), target, 1e-12);
    EXPECT_NEAR(s.sigma_innovation_mn, s.sigma_ar_mn * std::sqrt(1 - s.phi * s.phi), 1e-15);
    EXPECT_DOUBLE_EQ(s.phi, 0.9);  // the preferred pole reaches both references
  }
  // f = (1/r² − 1/10)/(h_10(0.9) − 1/10), h_10(0.9) = 0.72762119218 (computed independently).
  EXPECT_NEAR(solve_noise_split(reference_noise_x()).ar_fraction, 0.0763661181, 1e-9);
  EXPECT_NEAR(solve_noise_split(reference_noise_z()).ar_fraction, 0.3919892513, 1e-9);
  EXPECT_DOUBLE_EQ(solve_noise_split(white(0.04)).ar_fraction, 0.0);
}

TEST(SensorNoise, ReferenceXMatchesConfiguredSigmas) {
  const NoiseParams p = reference_noise_x();
  expect_sigmas(p, observe(p));
}

TEST(SensorNoise, ReferenceZMatchesConfiguredSigmas) {
  const NoiseParams p = reference_noise_z();
  expect_sigmas(p, observe(p));
}

TEST(SensorNoise, WhiteLimitReducesBySqrt10) {
  const NoiseParams p = white(0.043);
  expect_sigmas(p, observe(p));
}

TEST(SensorNoise, SmallReductionFallsBackToPureAr1) {
  NoiseParams p = reference_noise_z();
  p.mean10_reduction = 1.1;  // below 1/√h_10(0.9) ≈ 1.172: not reachable with φ = 0.9
  const NoiseSplit s = solve_noise_split(p);
  EXPECT_DOUBLE_EQ(s.ar_fraction, 1.0);
  EXPECT_GT(s.phi, 0.9);
  EXPECT_LT(s.phi, 1.0);
  EXPECT_NEAR(ar_mean_variance_factor(s.phi, 10), 1 / (1.1 * 1.1), 1e-12);
  expect_sigmas(p, observe(p));
}

// Bartlett: the standard error of a sample autocorrelation from 10⁶ samples is
// √(Σρ_k²/n) ≤ 0.003 for these processes; 0.01 is > 3 standard errors.
TEST(SensorNoise, AutocorrelationMatchesClosedForm) {
  NoiseParams fallback = reference_noise_z();
  fallback.mean10_reduction = 1.1;
  for (const NoiseParams& p : {reference_noise_x(), reference_noise_z(), white(0.043), fallback}) {
    const NoiseSplit s = solve_noise_split(p);
    const Observed o = observe(p);
    EXPECT_NEAR(o.rho1, s.ar_fraction * s.phi, 0.01) << "reduction " << p.mean10_reduction;
    EXPECT_NEAR(o.rho3, s.ar_fraction * std::pow(s.phi, 3), 0.01)
        << "reduction " << p.mean10_reduction;
    EXPECT_DOUBLE_EQ(s.autocorrelation(1), s.ar_fraction * s.phi);
  }
}

TEST(SensorNoise, FirstSampleIsDrawnFromStationaryDistribution) {
  // Over 20000 switch-ons the first sample's σ is the raw σ (standard error 0.5 %). Starting
  // the AR state at 0 would give σ·√(1 − f·φ²) ≈ 0.83·σ on Z, far outside the 3 % tolerance.
  const NoiseParams p = reference_noise_z();
  std::vector<double> first;
  for (std::uint64_t seed = 1; seed <= 20000; ++seed) {
    ChannelNoise c(p, DriftParams{}, seed);
    first.push_back(c.next(0.0));
  }
  EXPECT_NEAR(sigma_of(first), p.sigma_mn, 0.03 * p.sigma_mn);
}

TEST(SensorNoise, SameSeedRepeatsBitForBitDifferentSeedDiffers) {
  NoiseParams p = reference_noise_z();
  p.spike_rate_hz = 5.0;
  DriftParams d = reference_drift_z();
  d.enabled = true;
  ChannelNoise a(p, d, 7), b(p, d, 7), other(p, d, 8);
  const std::vector<double> xa = run(a, 20000), xb = run(b, 20000), xo = run(other, 20000);
  EXPECT_EQ(xa, xb);  // exact equality of every double
  a.reset(7);
  EXPECT_EQ(run(a, 20000), xa);

  // The other seed: no sample coincides, and the background noise is uncorrelated.
  int equal = 0;
  for (std::size_t i = 0; i < xa.size(); ++i) equal += xa[i] == xo[i];
  EXPECT_EQ(equal, 0);
  const NoiseParams w = white(1.0);
  ChannelNoise w7(w, DriftParams{}, 7), w8(w, DriftParams{}, 8);
  const std::vector<double> u = run(w7, 20000), v = run(w8, 20000);
  double uv = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) uv += u[i] * v[i];
  EXPECT_LT(std::abs(uv / u.size()), 5.0 / std::sqrt(20000.0));  // 5 standard errors
  // Adjacent seeds give unrelated streams too (splitmix64 seeding).
  EXPECT_NE(ChannelNoise(w, DriftParams{}, 0).next(0.0),
            ChannelNoise(w, DriftParams{}, 1).next(0.0));
}

TEST(SensorNoise, DisabledDriftIsExactlyZero) {
  DriftParams off = reference_drift_z();
  off.amplitude_mn = 5.0;
  ASSERT_FALSE(off.enabled);  // the reference drift is off until switched on
  ASSERT_FALSE(DriftParams{}.enabled);

  ChannelNoise silent(NoiseParams{}, off, kSeed);  // σ = 0, no spikes, drift off
  for (int i = 0; i <= 600000; i += 100) {
    ASSERT_EQ(silent.next(i / kRate), 0.0) << "t = " << i / kRate;
    ASSERT_EQ(silent.drift_mn(), 0.0);
  }
  EXPECT_EQ(silent.drift_amplitude_mn(), 0.0);

  ChannelNoise a(reference_noise_x(), off, kSeed), b(reference_noise_x(), DriftParams{}, kSeed);
  EXPECT_EQ(run(a, 10000), run(b, 10000));
}

TEST(SensorNoise, DriftFollowsSettlingTrend) {
  DriftParams d;
  d.enabled = true;
  d.amplitude_mn = 3.0;
  d.time_constant_s = 125.0;
  ChannelNoise c(NoiseParams{}, d, kSeed);  // no noise, no scatter, no walk: pure trend
  double late_sum = 0.0;
  int late_n = 0;
  for (int i = 0; i <= 600000; ++i) {  // 600 s at 1 kHz
    const double t = i / kRate;
    const double x = c.next(t);
    ASSERT_NEAR(x, 3.0 * (1.0 - std::exp(-t / 125.0)), 1e-12) << "t = " << t;
    if (t >= 500.0) {
      late_sum += x;
      ++late_n;
    }
  }
  // Settled by ~500 s: over 500…600 s the trend is within A·e^(−500/125) = 1.8 % of A.
  EXPECT_NEAR(late_sum / late_n, 3.0, 3.0 * std::exp(-4.0));
  EXPECT_LT(late_sum / late_n, 3.0);  // approached from below, never overshooting
}

TEST(SensorNoise, DriftAmplitudeScattersPerSeed) {
  DriftParams d = reference_drift_z();
  d.enabled = true;
  d.random_walk_mn_per_sqrt_s = 0.0;
  constexpr int kSeeds = 2000;
  std::vector<double> settled;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    ChannelNoise c(NoiseParams{}, d, seed);
    const double at_tau = c.next(d.time_constant_s);
    // Every switch-on has the trend's shape; only A differs.
    ASSERT_NEAR(at_tau, c.drift_amplitude_mn() * (1 - std::exp(-1.0)), 1e-12);
    settled.push_back(c.next(3000.0));
  }
  // Standard errors over 2000 seeds: mean 0.2·A/√2000 = 0.45 % of A, σ 1/√4000 = 1.6 %
  // relative; the tolerances are 4 standard errors.
  EXPECT_NEAR(mean_of(settled), d.amplitude_mn, 4 * 0.0045 * d.amplitude_mn);
  const double scatter = d.amplitude_scatter_frac * d.amplitude_mn;
  EXPECT_NEAR(sigma_of(settled), scatter, 4 * 0.016 * scatter);
}

TEST(SensorNoise, DriftRandomWalkHasClosedFormVarianceAtAnySampling) {
  DriftParams d;
  d.enabled = true;
  d.random_walk_mn_per_sqrt_s = 0.015;
  d.time_constant_s = 125.0;
  const double var_inf = 0.015 * 0.015 * 125.0 / 2;  // σ_rw²·τ/2
  const double var_tau = var_inf * (1 - std::exp(-2.0));
  constexpr int kSeeds = 2000;
  std::vector<double> coarse_tau, coarse_inf, fine_tau, fine_inf;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    ChannelNoise coarse(NoiseParams{}, d, seed);  // two calls
    coarse_tau.push_back(coarse.next(125.0));
    coarse_inf.push_back(coarse.next(2000.0));
    ChannelNoise fine(NoiseParams{}, d, seed + 100000);  // 1 s steps
    for (int t = 1; t <= 2000; ++t) {
      const double x = fine.next(t);
      if (t == 125) fine_tau.push_back(x);
    }
    fine_inf.push_back(fine.drift_mn());
  }
  // Standard error of a variance over 2000 seeds: √(2/2000) = 3.2 %; tolerance 4 of them.
  for (const auto* v : {&coarse_tau, &fine_tau}) {
    EXPECT_NEAR(sigma_of(*v) * sigma_of(*v), var_tau, 0.13 * var_tau);
  }
  for (const auto* v : {&coarse_inf, &fine_inf}) {
    EXPECT_NEAR(sigma_of(*v) * sigma_of(*v), var_inf, 0.13 * var_inf);
  }
}

TEST(SensorNoise, NoSpikesAtZeroRate) {
  const NoiseParams p = reference_noise_z();  // typical spike shape, rate 0
  ASSERT_EQ(p.spike_rate_hz, 0.0);
  ASSERT_GT(p.spike_amplitude_mn, 0.0);
  ChannelNoise c(p, DriftParams{}, kSeed);
  const std::vector<double> x = run(c, kLongRun);
  EXPECT_EQ(c.spike_count(), 0u);
  double peak = 0.0;
  for (double v : x) peak = std::max(peak, std::abs(v));
  EXPECT_LT(peak, 6 * p.sigma_mn);  // a 0.1…0.3 mN spike would be ≥ 4σ above this
  NoiseParams no_shape = p;
  no_shape.spike_amplitude_mn = 0.0;
  ChannelNoise plain(no_shape, DriftParams{}, kSeed);
  EXPECT_EQ(run(plain, kLongRun), x);
}

TEST(SensorNoise, SpikesArriveAtConfiguredRate) {
  NoiseParams p = reference_noise_z();
  p.spike_rate_hz = 2.0;
  p.spike_amplitude_mn = 1.0;
  p.spike_decay_s = 0.01;
  ChannelNoise spiky(p, DriftParams{}, kSeed);
  NoiseParams quiet = p;
  quiet.spike_rate_hz = 0.0;
  ChannelNoise plain(quiet, DriftParams{}, kSeed);  // same background (separate streams)
  const std::vector<double> x = run(spiky, kLongRun), bg = run(plain, kLongRun);

  // Poisson count over 1000 s: mean 2000, σ = √2000 ≈ 45; tolerance 4σ.
  const double expected = p.spike_rate_hz * kLongRun / kRate;
  EXPECT_NEAR(static_cast<double>(spiky.spike_count()), expected, 4 * std::sqrt(expected));

  // Onsets in the output itself: a jump > 0.25 mN. Spikes are ≥ 0.5·e^(−0.1) = 0.45 mN at
  // their first sample, the background's sample-to-sample σ is 0.028 mN (9σ below the
  // threshold) and a decaying pulse falls by at most 1.5·(1 − e^(−0.1)) = 0.14 mN per sample.
  int onsets = 0, positive = 0;
  double onset_sum = 0.0;
  std::vector<double> decay_ratio;
  for (int i = 1; i + 1 < kLongRun; ++i) {
    const double jump = x[i] - x[i - 1];
    if (std::abs(jump) > 0.25) {
      ++onsets;
      positive += jump > 0;
      onset_sum += std::abs(x[i] - bg[i]);
      decay_ratio.push_back((x[i + 1] - bg[i + 1]) / (x[i] - bg[i]));
    }
  }
  // Two arrivals within one sample would merge into one onset: expected 2000²/10⁶ = 4 pairs.
  EXPECT_LE(onsets, static_cast<int>(spiky.spike_count()));
  EXPECT_GE(onsets, static_cast<int>(spiky.spike_count()) - 15);
  // Random sign: fraction positive 0.5 ± 4·√(0.25/2000) = ±0.045.
  EXPECT_NEAR(static_cast<double>(positive) / onsets, 0.5, 0.045);
  // |A| ~ U[0.5, 1.5] mN, seen a uniform fraction of one sample after arrival:
  // E|pulse| = 1 mN·(1 − e^(−0.1))/0.1 = 0.9516 mN; standard error 0.29/√2000 = 0.0065.
  EXPECT_NEAR(onset_sum / onsets, 0.9516, 0.03);
  // Exponential decay, one sample = 0.1 τ_s (median: robust to the rare arrival right after).
  std::nth_element(decay_ratio.begin(), decay_ratio.begin() + decay_ratio.size() / 2,
                   decay_ratio.end());
  EXPECT_NEAR(decay_ratio[decay_ratio.size() / 2], std::exp(-0.1), 1e-9);
}

TEST(SensorNoise, OddTimesNeitherThrowNorBreakTheSequence) {
  NoiseParams p = reference_noise_z();
  p.spike_rate_hz = 100.0;
  DriftParams d = reference_drift_z();
  d.enabled = true;
  ChannelNoise c(p, d, kSeed);
  EXPECT_TRUE(std::isfinite(c.next(-1.0)));  // before switch-on: t = 0
  EXPECT_EQ(c.drift_mn(), 0.0);
  EXPECT_TRUE(std::isfinite(c.next(10.0)));
  const double drift_10 = c.drift_mn();
  EXPECT_TRUE(std::isfinite(c.next(kNan)));
  EXPECT_TRUE(std::isfinite(c.next(5.0)));  // backwards: held at 10 s
  EXPECT_TRUE(std::isfinite(c.next(std::numeric_limits<double>::infinity())));
  EXPECT_NEAR(c.drift_mn(), drift_10, 1e-12);
  // A jump of 10⁹ s costs O(1) spike draws (arrivals long decayed are skipped).
  EXPECT_TRUE(std::isfinite(c.next(1e9)));
  EXPECT_LT(c.spike_count(), 100000u);
}

void expect_rejected(const std::function<void()>& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(SensorNoise, ValidateRejectsBadValues) {
  EXPECT_NO_THROW(NoiseParams{}.validate());
  EXPECT_NO_THROW(DriftParams{}.validate());
  EXPECT_NO_THROW(reference_noise_x().validate());
  EXPECT_NO_THROW(reference_noise_z().validate());
  EXPECT_NO_THROW(reference_drift_x().validate());
  EXPECT_NO_THROW(reference_drift_z().validate());
  EXPECT_NO_THROW(white(1.0).validate());  // r = √10 exactly is allowed
  NoiseParams almost_flat;
  almost_flat.mean10_reduction = 1.0001;  // allowed: pure AR(1) with φ close to 1
  EXPECT_NO_THROW(almost_flat.validate());

  auto noise = [](auto mutate) {
    return [mutate] {
      NoiseParams p = reference_noise_z();
      mutate(p);
      p.validate();
    };
  };
  expect_rejected(noise([](NoiseParams& p) { p.sigma_mn = -0.01; }), "sigma_mn");
  expect_rejected(noise([](NoiseParams& p) { p.sigma_mn = kNan; }), "sigma_mn");
  for (double r : {1.0, 0.5, 3.17, -2.0, kNan}) {
    expect_rejected(noise([r](NoiseParams& p) { p.mean10_reduction = r; }), "mean10_reduction");
  }
  expect_rejected(noise([](NoiseParams& p) { p.sample_rate_hz = 0.0; }), "sample_rate_hz");
  expect_rejected(noise([](NoiseParams& p) { p.ar_coefficient = 1.0; }), "ar_coefficient");
  expect_rejected(noise([](NoiseParams& p) { p.ar_coefficient = -0.1; }), "ar_coefficient");
  expect_rejected(noise([](NoiseParams& p) { p.spike_rate_hz = -1.0; }), "spike_rate_hz");
  expect_rejected(noise([](NoiseParams& p) { p.spike_rate_hz = 2000.0; }), "spike_rate_hz");
  expect_rejected(noise([](NoiseParams& p) { p.spike_amplitude_mn = -1.0; }), "spike_amplitude_mn");
  expect_rejected(noise([](NoiseParams& p) { p.spike_decay_s = 0.0; }), "spike_decay_s");

  auto drift = [](auto mutate) {
    return [mutate] {
      DriftParams d = reference_drift_z();
      mutate(d);
      d.validate();
    };
  };
  expect_rejected(drift([](DriftParams& d) { d.amplitude_mn = kNan; }), "amplitude_mn");
  expect_rejected(drift([](DriftParams& d) { d.time_constant_s = 0.0; }), "time_constant_s");
  expect_rejected(drift([](DriftParams& d) { d.amplitude_scatter_frac = -0.1; }),
                  "amplitude_scatter_frac");
  expect_rejected(drift([](DriftParams& d) { d.random_walk_mn_per_sqrt_s = -1.0; }),
                  "random_walk_mn_per_sqrt_s");

  // The constructor validates both.
  NoiseParams bad_noise;
  bad_noise.mean10_reduction = 4.0;
  expect_rejected([&] { ChannelNoise c(bad_noise, DriftParams{}, 1); }, "mean10_reduction");
  DriftParams bad_drift;
  bad_drift.time_constant_s = -5.0;
  expect_rejected([&] { ChannelNoise c(NoiseParams{}, bad_drift, 1); }, "time_constant_s");
}

}  // namespace
}  // namespace ipamacs::model
