// The least-squares polynomial fit against hand-computed coefficients and standard errors, and
// its exactness far from the origin.
#include "identification/polynomial_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "identification/log_table.h"
#include "model/force_calibration.h"

namespace ipamacs::identification {
namespace {

TEST(FitPolynomial, HandComputedLineWithStandardErrors) {
  // (1, 2), (2, 3), (3, 5): x̄ = 2, Sxx = 2, Sxy = 3 → slope 1.5, intercept 10/3 − 3 = 1/3;
  // residuals (1/6, −1/3, 1/6), RSS = 1/6 = σ̂² (one dof): SE(slope) = √(σ̂²/Sxx) = √(1/12),
  // SE(intercept) = √(σ̂²·(1/n + x̄²/Sxx)) = √(7/18).
  const PolynomialFit f = fit_polynomial({1, 2, 3}, {2, 3, 5}, 1);
  ASSERT_EQ(f.coefficients.size(), 2u);
  EXPECT_NEAR(f.coefficients[1], 1.5, 1e-12);
  EXPECT_NEAR(f.coefficients[0], 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(f.standard_errors[1], std::sqrt(1.0 / 12.0), 1e-12);
  EXPECT_NEAR(f.standard_errors[0], std::sqrt(7.0 / 18.0), 1e-12);
  EXPECT_NEAR(f.r_squared, 1.0 - (1.0 / 6.0) / (14.0 / 3.0), 1e-12);
  EXPECT_NEAR(f(4.0), 1.5 * 4 + 1.0 / 3.0, 1e-12);
}

TEST(FitPolynomial, QuadraticFarFromTheOriginIsRecoveredToRoundOff) {
  // The reference k_U (docs/model.md#reference-values) sampled at the protocol's lever arms 21…27
  // mm, 24 mm from y = 0: the centred, scaled abscissa keeps the monomial coefficients exact to
  // ~1e-10.
  const model::ChannelCalibration z = model::reference_calibration_z();
  std::vector<double> y = {21, 23, 25, 27}, k;
  for (double v : y) k.push_back(z.volts_per_mm(v));
  const PolynomialFit f = fit_polynomial(y, k, 2);
  EXPECT_NEAR(f.coefficients[2], z.a2, 1e-10 * std::fabs(z.a2));
  EXPECT_NEAR(f.coefficients[1], z.a1, 1e-10 * std::fabs(z.a1));
  EXPECT_NEAR(f.coefficients[0], z.a0, 1e-10 * std::fabs(z.a0));
  EXPECT_THROW(fit_polynomial({21, 21, 23}, {1, 2, 3}, 2), LogError);  // 2 distinct < 3
}

}  // namespace
}  // namespace ipamacs::identification
