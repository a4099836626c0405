#include "model/damped_oscillator.h"

#include <cmath>

namespace ipamacs::model {

void DampedOscillatorStep::prepare(double m, double c, double k, double h) {
  m_ = m;
  c_ = c;
  k_ = k;
  h_ = h;
  const double alpha = 0.5 * c / m, w0_sq = k / m;
  const double disc = alpha * alpha - w0_sq;
  const double decay = std::exp(-alpha * h);
  if (std::fabs(disc) <= 1e-10 * w0_sq) {  // critical
    a_ = decay * (1.0 + alpha * h);
    b_ = decay * h;
    p_ = -decay * alpha * alpha * h;
    q_ = decay * (1.0 - alpha * h);
  } else if (disc < 0.0) {  // under-damped
    const double wd = std::sqrt(-disc);
    const double cs = std::cos(wd * h), sn = std::sin(wd * h);
    a_ = decay * (cs + alpha / wd * sn);
    b_ = decay * sn / wd;
    p_ = -decay * w0_sq / wd * sn;
    q_ = decay * (cs - alpha / wd * sn);
  } else {  // over-damped
    const double r = std::sqrt(disc);
    const double l1 = -alpha + r, l2 = -alpha - r;
    const double e1 = std::exp(l1 * h), e2 = std::exp(l2 * h);
    // e = c₁e^{λ₁t} + c₂e^{λ₂t}, c₁ = (v₀ − λ₂e₀)/(λ₁ − λ₂), c₂ = (λ₁e₀ − v₀)/(λ₁ − λ₂)
    const double inv = 1.0 / (l1 - l2);
    a_ = (-l2 * e1 + l1 * e2) * inv;
    b_ = (e1 - e2) * inv;
    p_ = (-l2 * l1 * e1 + l1 * l2 * e2) * inv;
    q_ = (l1 * e1 - l2 * e2) * inv;
  }
}

void DampedOscillatorStep::advance(double& x, double& v, double m, double c, double k, double f,
                                   double h) {
  if (m != m_ || c != c_ || k != k_ || std::fabs(h - h_) > 1e-13 * h) prepare(m, c, k, h);
  const double eq = f / k;
  const double e0 = x - eq, v0 = v;
  x = eq + a_ * e0 + b_ * v0;
  v = p_ * e0 + q_ * v0;
}

}  // namespace ipamacs::model
