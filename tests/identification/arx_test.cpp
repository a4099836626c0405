// ARX against seeded synthetic data of a known system, and the R² formula by hand.
#include "identification/arx.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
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

// The reference: the N×d regressor matrix built row by row and solved by one dense
// column-pivoted Householder QR (what fit_arx did before it streamed).
struct DenseFit {
  Eigen::VectorXd theta, se;
  double rss = 0.0;
  int rank = 0;
};
DenseFit dense_fit(const std::vector<Experiment>& data, const ArxOrders& o) {
  const int d = o.na + o.nb;
  const int start = std::max(o.na, o.nk + o.nb - 1);
  std::vector<std::vector<double>> rows;
  std::vector<double> target;
  for (const Experiment& e : data) {
    for (std::size_t t = start; t < e.y.size(); ++t) {
      std::vector<double> row;
      for (int i = 0; i < o.na; ++i) row.push_back(-e.y[t - 1 - i]);
      for (int j = 0; j < o.nb; ++j) row.push_back(e.u[t - o.nk - j]);
      rows.push_back(row);
      target.push_back(e.y[t]);
    }
  }
  const long n = static_cast<long>(rows.size());
  Eigen::MatrixXd phi(n, d);
  for (long r = 0; r < n; ++r) {
    for (int c = 0; c < d; ++c) phi(r, c) = rows[r][c];
  }
  const Eigen::Map<const Eigen::VectorXd> y(target.data(), n);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(phi);
  DenseFit f;
  f.rank = static_cast<int>(qr.rank());
  f.theta = qr.solve(y);
  f.rss = (y - phi * f.theta).squaredNorm();
  const Eigen::MatrixXd r_inv =
      qr.matrixR().topLeftCorner(d, d).triangularView<Eigen::Upper>().solve(
          Eigen::MatrixXd::Identity(d, d));
  const Eigen::MatrixXd p = qr.colsPermutation();
  const Eigen::MatrixXd cov = f.rss / (n - d) * p * r_inv * r_inv.transpose() * p.transpose();
  f.se = cov.diagonal().cwiseSqrt();
  return f;
}

TEST(Arx, StreamingQrEqualsOneDenseQr) {
  // Three experiments of awkward lengths (the last one only 3 rows), so blocks of 1, 7 and
  // 64 rows straddle experiment boundaries, and the default block takes all rows at once.
  const std::vector<Experiment> data = {synthetic(40, 1000, 0.1), synthetic(41, 333, 0.1),
                                        synthetic(42, 6, 0.1)};
  const ArxOrders o{2, 3, 1};
  const DenseFit ref = dense_fit(data, o);
  ASSERT_EQ(ref.rank, 5);
  // Both are backward-stable orthogonal factorisations of the same matrix, so they agree
  // to about κ(Φ)·ε ≈ 1e-13 here; 1e-10 (relative) leaves room for that and still fails
  // for a lost or repeated row, which moves θ by ~1e-3.
  constexpr double kRel = 1e-10;
  for (long block : {1L, 7L, 64L, kArxBlockRows}) {
    const ArxModel m = detail::fit_arx_blocked(data, o, block);
    EXPECT_EQ(m.rows, 1000 - 3 + 333 - 3 + 6 - 3) << block;
    EXPECT_EQ(m.rank, 5) << block;
    for (int i = 0; i < o.na; ++i) {
      EXPECT_NEAR(m.a[i], ref.theta(i), kRel * std::fabs(ref.theta(i))) << block;
      EXPECT_NEAR(m.a_se[i], ref.se(i), kRel * ref.se(i)) << block;
    }
    for (int j = 0; j < o.nb; ++j) {
      EXPECT_NEAR(m.b[j], ref.theta(o.na + j), kRel * std::fabs(ref.theta(o.na + j))) << block;
      EXPECT_NEAR(m.b_se[j], ref.se(o.na + j), kRel * ref.se(o.na + j)) << block;
    }
    EXPECT_NEAR(m.loss * m.rows, ref.rss, kRel * ref.rss) << block;
    EXPECT_NEAR(m.noise_variance, ref.rss / (m.rows - 5), kRel * ref.rss / (m.rows - 5));
  }
  EXPECT_THROW(detail::fit_arx_blocked(data, o, 0), std::invalid_argument);
}

TEST(Arx, ConstantInputRankIsExact) {
  // u ≡ 1: the nb input columns are identical, so they add exactly one to the rank.
  Experiment e = synthetic(13, 5000, 0.1);
  for (double& u : e.u) u = 1.0;
  for (int nb = 2; nb <= 4; ++nb) {
    const ArxModel m = fit_arx({e}, {2, nb, 1});
    EXPECT_EQ(m.rank, 2 + 1) << "nb = " << nb;
  }
  EXPECT_FALSE(fit_arx({e}, {2, 1, 1}).rank_deficient());
}

TEST(Arx, SingleSineExcitesTwoInputParametersOnly) {
  // u(t) = sin(ωt) satisfies u(t) − 2cos(ω)·u(t−1) + u(t−2) = 0, so any nb > 2 input
  // columns span only two dimensions: rank = na + 2 (the y columns carry the noise and
  // stay independent). The column space, hence the least-squares residual, is that of
  // nb = 2; the minimum-norm coefficients still reproduce it.
  std::mt19937_64 rng(20080607);
  std::normal_distribution<double> noise(0.0, 0.1);
  Experiment e;
  const std::size_t n = 20000;
  e.u.resize(n);
  e.y.assign(n, 0.0);
  for (std::size_t t = 0; t < n; ++t) e.u[t] = std::sin(0.05 * static_cast<double>(t));
  for (std::size_t t = 2; t < n; ++t) {
    e.y[t] = 1.5 * e.y[t - 1] - 0.7 * e.y[t - 2] + e.u[t - 1] + 0.5 * e.u[t - 2] + noise(rng);
  }
  const ArxModel full = fit_arx({e}, {2, 2, 1});
  EXPECT_FALSE(full.rank_deficient());
  for (int nb = 3; nb <= 5; ++nb) {
    const ArxModel m = fit_arx({e}, {2, nb, 1});
    EXPECT_EQ(m.rank, 2 + 2) << "nb = " << nb;
    EXPECT_TRUE(m.rank_deficient());
    // Same column space (rows differ only by the nb − 2 dropped first samples of 20000:
    // a relative change of the residual of order 1e-4).
    EXPECT_NEAR(m.loss, full.loss, 1e-3 * full.loss) << "nb = " << nb;
    EXPECT_NEAR(m.a[0], full.a[0], 1e-3) << "nb = " << nb;
  }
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
