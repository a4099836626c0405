#pragma once
// The coefficient of determination of a fit ŷ to data y: the one R² of ipamacs (ARX models,
// motor fits, the sensor calibration's polynomials, the servo replica, the studies).
//
//   R² = 1 − SS_res / SS_tot,   SS_res = Σ (yᵢ − ŷᵢ)²,   SS_tot = Σ (yᵢ − ȳ)²
//
// over the samples used: i ∈ [from, n) for r_squared(), those with use(i) true for
// r_squared_where(). ȳ is their mean, computed in a first pass, so SS_tot carries no
// cancellation when the data sit far from 0 (positions around 100 mm varying by µm).
// 1 is a perfect fit, 0 no better than the mean, negative worse than the mean.
//
// Edge cases:
//  - no sample used (empty input, from ≥ n, use() false everywhere): NaN — there is no figure;
//  - constant y (SS_tot = 0): 1 if ŷ reproduces y exactly (SS_res = 0), else 0 (the fit
//    explains none of a variance that is not there, but misses the data);
//  - y and ŷ of different lengths: std::invalid_argument.
// A non-finite y or ŷ gives a non-finite or NaN R², as the arithmetic does.
//
//   double r2 = core::r_squared({1, 2, 3, 4}, {1, 2, 3, 5});   // 1 − 1/5 = 0.8
//   double r2u = core::r_squared_where(y, y_hat, [&](std::size_t i) { return use[i] != 0; });

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

namespace ipamacs::core {

template <typename Use>
double r_squared_where(const std::vector<double>& y, const std::vector<double>& y_hat, Use use) {
  if (y.size() != y_hat.size()) {
    throw std::invalid_argument("r_squared: y and y_hat differ in length");
  }
  double n = 0, sum = 0, first = 0;
  bool constant = true;  // exactly, not as the rounded mean would suggest
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!use(i)) continue;
    if (n == 0) first = y[i];
    constant = constant && y[i] == first;
    n += 1;
    sum += y[i];
  }
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  const double mean = sum / n;
  double ss_res = 0, ss_tot = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!use(i)) continue;
    const double e = y[i] - y_hat[i], d = y[i] - mean;
    ss_res += e * e;
    ss_tot += d * d;
  }
  if (constant || ss_tot == 0) return ss_res == 0 ? 1.0 : 0.0;
  return 1.0 - ss_res / ss_tot;
}

inline double r_squared(const std::vector<double>& y, const std::vector<double>& y_hat,
                        std::size_t from = 0) {
  return r_squared_where(y, y_hat, [from](std::size_t i) { return i >= from; });
}

/// The system-identification "fit" of the same ŷ (as MATLAB's compare shows it), from its R²:
/// 100·(1 − ‖y − ŷ‖/‖y − ȳ‖) = 100·(1 − √(1 − R²)) [%]; 100 is a perfect fit, 0 the mean.
inline double fit_percent(double r2) { return 100.0 * (1.0 - std::sqrt(std::max(0.0, 1.0 - r2))); }

}  // namespace ipamacs::core
