#include "model/low_pass_filter.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

// e^w − 1 without the cancellation of exp(w) − 1 for small |w|:
// Re = e^a·cos b − 1 = expm1(a)·cos b − 2·sin²(b/2),  Im = e^a·sin b.
std::complex<double> expm1(std::complex<double> w) {
  const double a = w.real(), b = w.imag();
  const double s = std::sin(0.5 * b);
  return {std::expm1(a) * std::cos(b) - 2.0 * s * s, std::exp(a) * std::sin(b)};
}

}  // namespace

double group_delay_s(double cutoff_hz, int order) {
  if (!(order >= 1 && order <= 8)) {
    throw std::invalid_argument("amplifier filter order " + std::to_string(order) + " outside 1…8");
  }
  if (!(cutoff_hz > 0.0) || !std::isfinite(cutoff_hz)) return 0.0;
  // Each pole pair's section delays by 2ζ_k/ω_c at DC, the odd pole by 1/ω_c.
  double sum = order % 2;
  for (int k = 1; k <= order / 2; ++k) sum += 2.0 * std::sin((2 * k - 1) * kPi / (2 * order));
  return sum / (2.0 * kPi * cutoff_hz);
}

LowPassFilter::LowPassFilter(double cutoff_hz, int order) : cutoff_hz_(cutoff_hz), order_(order) {
  if (!(order >= 1 && order <= 8)) {
    throw std::invalid_argument("amplifier filter order " + std::to_string(order) + " outside 1…8");
  }
  if (!(cutoff_hz > 0.0) || !std::isfinite(cutoff_hz)) {
    throw std::invalid_argument("amplifier filter cutoff must be > 0 Hz and finite");
  }
  for (int k = 1; k <= order / 2; ++k) zeta_.push_back(std::sin((2 * k - 1) * kPi / (2 * order)));
  // Normalised poles (ω_c = 1), all n of them; j < n/2 are the upper-half-plane ones.
  std::vector<std::complex<double>> p;
  for (int j = 1; j <= order; ++j) {
    p.push_back(std::polar(1.0, 0.5 * kPi + (2 * j - 1) * kPi / (2 * order)));
  }
  if (order % 2 == 1) p[static_cast<std::size_t>(order / 2)] = {-1.0, 0.0};  // exactly real
  const double w = 2.0 * kPi * cutoff_hz;
  auto residue = [&](std::size_t j) {
    std::complex<double> d = 1.0;
    for (std::size_t l = 0; l < p.size(); ++l) {
      if (l != j) d *= p[j] - p[l];
    }
    return w / d;
  };
  for (std::size_t j = 0; j < static_cast<std::size_t>(order / 2); ++j) {
    pole_.push_back(w * p[j]);
    resid_.push_back(residue(j));
  }
  if (order % 2 == 1) {
    real_pole_ = -w;
    real_resid_ = residue(static_cast<std::size_t>(order / 2)).real();
  }
  z_.assign(pole_.size(), 0.0);
}

LowPassFilter::~LowPassFilter() = default;
LowPassFilter::LowPassFilter(const LowPassFilter&) = default;
LowPassFilter& LowPassFilter::operator=(const LowPassFilter&) = default;

void LowPassFilter::reset(double u) {
  // ż = p·z + r·u = 0  →  z = −r·u/p; Σ −r/p = H(0) = 1.
  for (std::size_t j = 0; j < z_.size(); ++j) z_[j] = -resid_[j] * u / pole_[j];
  real_z_ = order_ % 2 == 1 ? -real_resid_ * u / real_pole_ : 0.0;
}

double LowPassFilter::output() const {
  double y = real_z_;
  for (const std::complex<double>& z : z_) y += 2.0 * z.real();
  return y;
}

double LowPassFilter::step(double u, double h_s) {
  if (!(h_s > 0.0) || !std::isfinite(h_s)) {
    throw std::invalid_argument("amplifier filter step must be > 0 s and finite");
  }
  for (std::size_t j = 0; j < z_.size(); ++j) {
    const std::complex<double> em1 = expm1(pole_[j] * h_s);
    z_[j] += em1 * z_[j] + resid_[j] * em1 / pole_[j] * u;  // z·e^{ph} + r·(e^{ph} − 1)/p·u
  }
  if (order_ % 2 == 1) {
    const double em1 = std::expm1(real_pole_ * h_s);
    real_z_ += em1 * real_z_ + real_resid_ * em1 / real_pole_ * u;
  }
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
