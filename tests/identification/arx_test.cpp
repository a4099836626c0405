// ARX against seeded synthetic data of a known system, and the R² formula by hand.
#include "identification/arx.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ipamacs::identification {
namespace {

// y(t) = 1.5·y(t−1) − 0.7·y(t−2) + 1.0·u(t−1) + 0.5·u(t−2) + e(t):
// A = 1 − 1.5q⁻¹ + 0.7q⁻², B = 1 + 0.5q⁻¹, nk = 1 (stable: poles at |z| ≈ 0.84).
Experiment synthetic(unsigned seed, std::size_t n, double noise_sd, bool equation_error = true) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> input(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_sd);  // fine in a test: only statistics matter
  Experiment e;
  e.u.resize(n);
  e.y.assign(n, 0.0);
  std::vector<double> clean(n, 0.0);
  for (std::size_t t = 0; t < n; ++t) e.u[t] = input(rng);
  for (std::size_t t = 2; t < n; ++t) {
    const double past = equation_error ? e.y[t - 1] : clean[t - 1];
    const double past2 = equation_error ? e.y[t - 2] : clean[t - 2];
    clean[t] = 1.5 * past - 0.7 * past2 + 1.0 * e.u[t - 1] + 0.5 * e.u[t - 2];
    e.y[t] = clean[t] + (equation_error ? noise(rng) : 0.0);
    if (equation_error) clean[t] = e.y[t];
  }
  if (!equation_error) {
    for (std::size_t t = 0; t < n; ++t) e.y[t] = clean[t] + noise(rng);
  }
  return e;
}

TEST(Arx, RecoversKnownCoefficientsWithinTheirStandardErrors) {
  const ArxModel m = fit_arx({synthetic(1, 5000, 0.1)}, {2, 2, 1});
  const double a[2] = {-1.5, 0.7}, b[2] = {1.0, 0.5};
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(m.a[i], a[i], 3 * m.a_se[i]) << "a" << i + 1;
    EXPECT_NEAR(m.b[i], b[i], 3 * m.b_se[i]) << "b" << i + 1;
    EXPECT_LT(m.a_se[i], 0.02);  // and the errors are small
  }
  EXPECT_NEAR(m.noise_variance, 0.01, 0.001);
  EXPECT_FALSE(m.rank_deficient());
}

TEST(Arx, SeveralExperimentsInOneFit) {
  const ArxModel m = fit_arx(
      {synthetic(2, 1500, 0.1), synthetic(3, 1500, 0.1), synthetic(4, 1500, 0.1)}, {2, 2, 1});
  EXPECT_EQ(m.rows, 3 * (1500 - 2));  // no regression row spans two experiments
  EXPECT_NEAR(m.a[0], -1.5, 3 * m.a_se[0]);
  EXPECT_NEAR(m.b[1], 0.5, 3 * m.b_se[1]);
}

TEST(Arx, RSquaredByHand) {
  // e²/n = 0.25, yᵀy/n = 7.5, ȳ = 2.5: R² = 1 − 0.25 / (7.5 − 6.25) = 0.8
  EXPECT_DOUBLE_EQ(r_squared({1, 2, 3, 4}, {1, 2, 3, 5}), 0.8);
  EXPECT_DOUBLE_EQ(r_squared({1, 2, 3, 4}, {1, 2, 3, 4}), 1.0);
}

TEST(Arx, PredictionAndSimulationDifferWhereTheyShould) {
  // Output-error noise: the one-step predictor sees the noisy past and does worse in
  // the ARX sense of fit, the free run ignores it; both are reported, and differ.
  const Experiment e = synthetic(5, 4000, 0.5, /*equation_error=*/false);
  const ArxModel m = fit_arx({e}, {2, 2, 1});
  const double r2_pred = r_squared(e.y, predict(m, e), m.first_row());
  const double r2_sim = r_squared(e.y, simulate(m, e), m.first_row());
  EXPECT_GT(std::fabs(r2_pred - r2_sim), 0.01);
  // Without noise both are perfect and equal.
  const Experiment exact = synthetic(6, 500, 0.0);
  const ArxModel p = fit_arx({exact}, {2, 2, 1});
  EXPECT_NEAR(r_squared(exact.y, predict(p, exact), 2), 1.0, 1e-12);
  EXPECT_NEAR(r_squared(exact.y, simulate(p, exact), 2), 1.0, 1e-9);
}

TEST(Arx, ResidualsOfTheTrueOrderAreWhiteAndOfAnUnderfitAreNot) {
  int white = 0;
  for (unsigned seed = 20; seed < 30; ++seed) {  // a 1 % test: about 0 of 10 may fail
    const Experiment e = synthetic(seed, 5000, 0.1);
    white += analyse_residuals(fit_arx({e}, {2, 2, 1}), {e}).white();
    EXPECT_FALSE(analyse_residuals(fit_arx({e}, {1, 1, 1}), {e}).white()) << seed;
  }
  EXPECT_GE(white, 9);
}

TEST(Arx, OrderSelectionFindsTheTrueOrder) {
  const auto ranked =
      select_orders({synthetic(8, 4000, 0.1)}, {synthetic(9, 4000, 0.1)}, {4, 4, 2});
  ASSERT_FALSE(ranked.empty());
  const OrderCandidate* best_mdl = &ranked[0];
  for (const OrderCandidate& c : ranked) {
    if (c.mdl < best_mdl->mdl) best_mdl = &c;
  }
  EXPECT_EQ(best_mdl->orders.na, 2);
  EXPECT_EQ(best_mdl->orders.nb, 2);
  EXPECT_EQ(best_mdl->orders.nk, 1);
  // The validation ranking puts a model at least as rich as the truth first.
  EXPECT_GE(ranked[0].orders.na, 2);
  // Free run on fresh data: the equation noise (σ = 0.1) passed through 1/A is the
  // unexplained part, about 1 % of the output variance here.
  EXPECT_GT(ranked[0].validation_r2, 0.97);
}

TEST(Arx, ConstantInputIsNotPersistentlyExciting) {
  Experiment e = synthetic(10, 1000, 0.1);
  for (double& u : e.u) u = 1.0;
  EXPECT_TRUE(fit_arx({e}, {1, 2, 1}).rank_deficient());
}

TEST(Arx, RejectsBadInput) {
  EXPECT_THROW(fit_arx({synthetic(11, 5, 0.1)}, {2, 2, 1}), std::invalid_argument);
  EXPECT_THROW(fit_arx({synthetic(11, 100, 0.1)}, {-1, 2, 1}), std::invalid_argument);
  Experiment bad = synthetic(12, 100, 0.1);
  bad.u.pop_back();
  EXPECT_THROW(fit_arx({bad}, {1, 1, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::identification
