#include "model/low_pass_filter.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace ipamacs::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

LowPassFilter::LowPassFilter(double cutoff_hz, int order) : cutoff_hz_(cutoff_hz), order_(order) {
  if (!(order >= 1 && order <= 8)) {
    throw std::invalid_argument("amplifier filter order " + std::to_string(order) + " outside 1…8");
  }
  if (!(cutoff_hz > 0.0) || !std::isfinite(cutoff_hz)) {
    throw std::invalid_argument("amplifier filter cutoff must be > 0 Hz and finite");
  }
  for (int k = 1; k <= order / 2; ++k) zeta_.push_back(std::sin((2 * k - 1) * kPi / (2 * order)));
  x_.assign(static_cast<std::size_t>(order), 0.0);
}

LowPassFilter::~LowPassFilter() = default;
LowPassFilter::LowPassFilter(const LowPassFilter&) = default;
LowPassFilter& LowPassFilter::operator=(const LowPassFilter&) = default;

void LowPassFilter::reset(double u) {
  // Second-order sections: (y, ẏ/ω_c) = (u, 0); the first-order one: y = u.
  for (std::size_t i = 0; i < x_.size(); ++i) x_[i] = 0.0;
  for (std::size_t k = 0; k < zeta_.size(); ++k) x_[2 * k] = u;
  if (order_ % 2 == 1) x_.back() = u;
}

double LowPassFilter::output() const { return order_ % 2 == 1 ? x_.back() : x_[x_.size() - 2]; }

void LowPassFilter::prepare(double h) {
  const int n = order_;
  const double w = 2.0 * kPi * cutoff_hz_;
  // Augmented [[A, B], [0, 0]]: the input of section k is the output of section k − 1.
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  int in = n;  // column of this section's input: u first, then the previous output
  int row = 0;
  for (double z : zeta_) {
    // y' = ω·s,  s' = −ω·y − 2ζω·s + ω·u_in   (s = ẏ/ω)
    m(row, row + 1) = w;
    m(row + 1, row) = -w;
    m(row + 1, row + 1) = -2.0 * z * w;
    m(row + 1, in) += w;
    in = row;
    row += 2;
  }
  if (n % 2 == 1) {  // y' = −ω·y + ω·u_in
    m(row, row) = -w;
    m(row, in) += w;
  }
  const Eigen::MatrixXd e = (m * h).exp();
  const std::size_t un = x_.size();  // n
  phi_.resize(un * un);
  gamma_.resize(un);
  for (std::size_t i = 0; i < un; ++i) {
    for (std::size_t j = 0; j < un; ++j) {
      phi_[i * un + j] = e(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    }
    gamma_[i] = e(static_cast<Eigen::Index>(i), n);
  }
  h_ = h;
}

double LowPassFilter::step(double u, double h_s) {
  if (!(h_s > 0.0) || !std::isfinite(h_s)) {
    throw std::invalid_argument("amplifier filter step must be > 0 s and finite");
  }
  if (h_s != h_) prepare(h_s);
  const std::size_t n = x_.size();
  double next[8];
  for (std::size_t i = 0; i < n; ++i) {
    double s = gamma_[i] * u;
    for (std::size_t j = 0; j < n; ++j) s += phi_[i * n + j] * x_[j];
    next[i] = s;
  }
  for (std::size_t i = 0; i < n; ++i) x_[i] = next[i];
  return output();
}

double LowPassFilter::gain(double f_hz) const {
  return 1.0 / std::sqrt(1.0 + std::pow(std::fabs(f_hz) / cutoff_hz_, 2.0 * order_));
}

double LowPassFilter::phase_rad(double f_hz) const {
  const double r = f_hz / cutoff_hz_;
  double p = 0.0;
  for (double z : zeta_) p -= std::atan2(2.0 * z * r, 1.0 - r * r);
  if (order_ % 2 == 1) p -= std::atan(r);
  return p;
}

}  // namespace ipamacs::model
