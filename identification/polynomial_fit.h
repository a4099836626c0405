#pragma once
// Least-squares polynomial fit, as the sensor calibration uses it for U/F in the lever arm
// and for the spring constant k_U(y) (identification/sensor_calibration.h):
//
//   y ≈ Σ c_k·x^k  (k = 0…order),  solved by column-pivoted QR on the centred, scaled
//   abscissa u = (x − x̄)/max|x − x̄| and converted back to monomials in x, so a quadratic
//   24 mm from the origin keeps its coefficients to round-off.
//
// Standard errors σ̂·√diag((VᵀV)⁻¹) with σ̂² = RSS/(n − order − 1) (0 when n = order + 1);
// R² = 1 − RSS/Σ(y − ȳ)² (1 when all y are equal and fitted exactly, else 0 then).
//
// Bad input: std::invalid_argument for order < 0 or x and y of different sizes; LogError
// (identification/log_table.h) if there are fewer distinct x than order + 1 (the message
// speaks of lever arms, the calibration's abscissa).
//
//   PolynomialFit f = fit_polynomial({1, 2, 3}, {2, 3, 5}, 1);   // 1/3 + 1.5·x
//   double at4 = f(4.0);                                           // 6.333…

#include <cstddef>
#include <vector>

namespace ipamacs::identification {

/// Least squares y ≈ Σ c_k·x^k (k = 0…order) by QR on a centred, scaled abscissa;
/// coefficients ascending, with standard errors σ̂·√diag((VᵀV)⁻¹), σ̂² = RSS/(n − order − 1)
/// (0 when n = order + 1). Throws LogError if there are fewer distinct x than order + 1.
struct PolynomialFit {
  std::vector<double> coefficients, standard_errors;
  double r_squared = 0;  ///< 1 − RSS/Σ(y − ȳ)² (1 when all y are equal and fitted)
  std::size_t points = 0;
  /// Σ c_k·x^k (Horner).
  double operator()(double x) const;
};
PolynomialFit fit_polynomial(const std::vector<double>& x, const std::vector<double>& y, int order);

}  // namespace ipamacs::identification
