#include "identification/polynomial_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "identification/log_table.h"

namespace ipamacs::identification {

double PolynomialFit::operator()(double x) const {
  double v = 0;
  for (std::size_t k = coefficients.size(); k-- > 0;) v = v * x + coefficients[k];
  return v;
}

PolynomialFit fit_polynomial(const std::vector<double>& x, const std::vector<double>& y,
                             int order) {
  if (order < 0) throw std::invalid_argument("polynomial order must be >= 0");
  if (x.size() != y.size()) throw std::invalid_argument("polynomial fit: x and y differ in size");
  const std::size_t n = x.size();
  const std::size_t p = static_cast<std::size_t>(order) + 1;
  std::vector<double> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  double scale = 0;
  for (double v : x) scale = std::max(scale, std::fabs(v));
  std::size_t distinct = n > 0 ? 1 : 0;
  for (std::size_t k = 1; k < n; ++k) {
    if (sorted[k] - sorted[k - 1] > 1e-9 * std::max(scale, 1.0)) ++distinct;
  }
  if (distinct < p) {
    throw LogError("a polynomial of order " + std::to_string(order) + " needs at least " +
                   std::to_string(p) + " distinct lever arms, found " + std::to_string(distinct));
  }
  double c = 0;
  for (double v : x) c += v;
  c /= static_cast<double>(n);
  double s = 0;
  for (double v : x) s = std::max(s, std::fabs(v - c));
  if (!(s > 0)) s = 1;
  Eigen::MatrixXd V(n, p);
  Eigen::VectorXd Y(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (x[i] - c) / s;
    double pw = 1;
    for (std::size_t k = 0; k < p; ++k, pw *= u) V(i, k) = pw;
    Y(i) = y[i];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(V);
  const Eigen::VectorXd q = qr.solve(Y);
  const double rss = (V * q - Y).squaredNorm();
  const double dof = static_cast<double>(n) - static_cast<double>(p);
  const double sigma2 = dof > 0 ? rss / dof : 0.0;
  // (VᵀV)⁻¹ = P·R⁻¹·R⁻ᵀ·Pᵀ with V·P = Q·R.
  const Eigen::MatrixXd R =
      qr.matrixR().topLeftCorner(p, p).template triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv = R.inverse();
  const Eigen::MatrixXd P = qr.colsPermutation();
  const Eigen::MatrixXd cov_u = sigma2 * (P * Rinv * Rinv.transpose() * P.transpose());
  // Σ_k q_k·((x − c)/s)^k = Σ_m (T·q)_m·x^m with T(m, k) = C(k, m)·(−c)^(k−m)·s^(−k).
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(p, p);
  for (std::size_t k = 0; k < p; ++k) {
    double binom = 1;  // C(k, m), built up over m
    for (std::size_t m = 0; m <= k; ++m) {
      if (m > 0) binom = binom * static_cast<double>(k - m + 1) / static_cast<double>(m);
      T(m, k) =
          binom * std::pow(-c, static_cast<double>(k - m)) / std::pow(s, static_cast<double>(k));
    }
  }
  const Eigen::VectorXd coef = T * q;
  const Eigen::MatrixXd cov = T * cov_u * T.transpose();
  PolynomialFit f;
  f.points = n;
  for (std::size_t k = 0; k < p; ++k) {
    f.coefficients.push_back(coef(k));
    f.standard_errors.push_back(std::sqrt(std::max(cov(k, k), 0.0)));
  }
  const double ybar = Y.mean();
  const double sst = (Y.array() - ybar).square().sum();
  f.r_squared = sst > 0 ? 1.0 - rss / sst : (rss == 0 ? 1.0 : 0.0);
  return f;
}

}  // namespace ipamacs::identification
