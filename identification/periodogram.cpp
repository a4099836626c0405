#include "identification/periodogram.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <unsupported/Eigen/FFT>

namespace ipamacs::identification {

double dominant_frequency_hz(const std::vector<double>& time_s,
                             const std::vector<double>& voltage_v) {
  // The periodogram's peak: FFT of the mean-free voltage, zero-padded, refined by a
  // parabola through the peak bin and its neighbours (log power).
  const std::size_t n = voltage_v.size();
  if (n < 8) return 0.0;
  double mean = 0;
  for (double u : voltage_v) mean += u;
  mean /= static_cast<double>(n);
  std::size_t padded = 1;
  while (padded < 4 * n) padded *= 2;  // zero-padded to a power of two ≥ 4n
  std::vector<double> x(padded, 0.0);
  for (std::size_t k = 0; k < n; ++k) x[k] = voltage_v[k] - mean;
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, x);
  std::size_t peak = 0;
  double best = 0.0;
  for (std::size_t k = 1; k < x.size() / 2; ++k) {
    const double p = std::norm(spectrum[k]);
    if (p > best) {
      best = p;
      peak = k;
    }
  }
  if (peak == 0) return 0.0;
  double shift = 0.0;
  if (peak + 1 < x.size() / 2) {
    const double a = std::log(std::norm(spectrum[peak - 1]) + 1e-300);
    const double b = std::log(best);
    const double c = std::log(std::norm(spectrum[peak + 1]) + 1e-300);
    const double d = a - 2 * b + c;
    if (d < 0) shift = std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
  }
  const double dt = (time_s.back() - time_s.front()) / static_cast<double>(n - 1);
  const double f0 = (static_cast<double>(peak) + shift) / (static_cast<double>(x.size()) * dt);
  // With few periods the peak is pulled by the negative-frequency image; the least-
  // squares sine u ≈ a·sin(2πft) + b·cos(2πft) + c is not: minimise its residual over
  // f within one bin either side (golden section; the residual is unimodal there).
  auto misfit = [&](double f) {
    Eigen::MatrixXd a(n, 3);
    Eigen::VectorXd u(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double w = 2.0 * M_PI * f * (time_s[k] - time_s.front());
      a(k, 0) = std::sin(w);
      a(k, 1) = std::cos(w);
      a(k, 2) = 1.0;
      u(k) = voltage_v[k];
    }
    const Eigen::VectorXd beta = a.colPivHouseholderQr().solve(u);
    return (a * beta - u).squaredNorm();
  };
  const double bin = 1.0 / (static_cast<double>(n) * dt);
  double lo = std::max(0.25 * f0, f0 - bin), hi = f0 + bin;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = hi - g * (hi - lo), d = lo + g * (hi - lo);
  double fc = misfit(c), fd = misfit(d);
  for (int it = 0; it < 40 && hi - lo > 1e-6 * f0; ++it) {
    if (fc < fd) {
      hi = d;
      d = c;
      fd = fc;
      c = hi - g * (hi - lo);
      fc = misfit(c);
    } else {
      lo = c;
      c = d;
      fc = fd;
      d = lo + g * (hi - lo);
      fd = misfit(d);
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace ipamacs::identification
