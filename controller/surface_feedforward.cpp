#include "controller/surface_feedforward.h"

#include <cmath>
#include <stdexcept>

namespace ipamacs::controller {

namespace {
constexpr double kEpsilon = 1e-6 * 1e-6;  // (1 µm)² [mm²]
}

SurfaceFeedforward::SurfaceFeedforward(double window_s, double period_s, double gain)
    : lambda_(0.0), gain_(gain) {
  if (!(std::isfinite(window_s) && window_s > 0 && std::isfinite(period_s) && period_s > 0)) {
    throw std::invalid_argument("surface feedforward: window and period must be > 0 s");
  }
  if (!(std::isfinite(gain) && gain >= 0)) {
    throw std::invalid_argument("surface feedforward: gain must be >= 0");
  }
  lambda_ = std::exp(-period_s / window_s);
}

void SurfaceFeedforward::observe(double x, double y, double z, double f, double k) {
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && std::isfinite(f) &&
        std::isfinite(k) && k > 0)) {
    return;
  }
  const double h = z - f / k;
  if (!have_) {
    have_ = true;
    x_ = x, y_ = y, h_ = h;
    return;
  }
  const double dx = x - x_, dy = y - y_, dh = h - h_;
  x_ = x, y_ = y, h_ = h;
  sxx_ = lambda_ * sxx_ + dx * dx;
  sxy_ = lambda_ * sxy_ + dx * dy;
  syy_ = lambda_ * syy_ + dy * dy;
  bx_ = lambda_ * bx_ + dx * dh;
  by_ = lambda_ * by_ + dy * dh;
  const double a = sxx_ + kEpsilon, b = sxy_, d = syy_ + kEpsilon;
  const double det = a * d - b * b;
  sx_ = (d * bx_ - b * by_) / det;
  sy_ = (a * by_ - b * bx_) / det;
}

double SurfaceFeedforward::velocity(double vx, double vy) const {
  const double v = gain_ * (sx_ * vx + sy_ * vy);
  return std::isfinite(v) ? v : 0.0;
}

void SurfaceFeedforward::reset() {
  have_ = false;
  sxx_ = sxy_ = syy_ = bx_ = by_ = 0;
  sx_ = sy_ = 0;
}

}  // namespace ipamacs::controller
