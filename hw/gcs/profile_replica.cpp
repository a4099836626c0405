#include "hw/gcs/profile_replica.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ipamacs::hw {

ProfileReplica::ProfileReplica(double t_s, double position_mm)
    : t_(t_s), p_(position_mm), target_(position_mm) {}

void ProfileReplica::reset(double t_s, double position_mm) {
  t_ = std::max(t_, t_s);
  p_ = target_ = position_mm;
  v_ = 0.0;
  rest_ = true;
}

void ProfileReplica::move(double t_s, double target_mm, double v_max_mm_s, double a_mm_s2,
                          double d_mm_s2) {
  if (!std::isfinite(target_mm) || !(v_max_mm_s > 0) || !(a_mm_s2 > 0) || !(d_mm_s2 > 0) ||
      !std::isfinite(v_max_mm_s) || !std::isfinite(a_mm_s2) || !std::isfinite(d_mm_s2)) {
    throw std::invalid_argument("ProfileReplica::move: need a finite target and v, a, d > 0");
  }
  advance(t_s);
  target_ = target_mm;
  v_max_ = v_max_mm_s;
  a_ = a_mm_s2;
  d_ = d_mm_s2;
  rest_ = p_ == target_ && v_ == 0.0;
}

void ProfileReplica::advance(double t_s) {
  constexpr double kEps = 1e-12;  // mm, mm/s: below any encoder count or velocity register
  for (int phase = 0; phase < 64 && t_ < t_s && !rest_; ++phase) {
    const double r = target_ - p_;
    double s = r > 0 ? 1.0 : -1.0;
    if (r == 0.0) s = v_ > 0 ? -1.0 : 1.0;  // on the target but moving: "moving away"
    const double w = s * v_;
    const double R = std::fabs(r);
    const double stop = w > 0 ? w * w / (2.0 * d_) : 0.0;
    double acc = 0.0, duration = 0.0;
    bool lands = false;
    if (w < 0.0) {
      acc = d_;
      duration = -w / d_;
    } else if (w > 0.0 && stop >= R * (1.0 - 1e-9) - kEps) {
      if (R <= kEps) {
        p_ = target_;
        v_ = 0.0;
        rest_ = true;
        break;
      }
      acc = -w * w / (2.0 * R);
      duration = 2.0 * R / w;
      lands = true;
    } else if (w > v_max_ + kEps) {
      acc = -d_;
      duration = (w - v_max_) / d_;
    } else if (w < v_max_ - kEps) {
      // Speed up until v_max or until the braking point, where travelled + stop(w) = R:
      // (a/2)(1 + a/d)·t² + w(1 + a/d)·t + (w²/(2d) − R) = 0.
      acc = a_;
      const double A = 0.5 * a_ * (1.0 + a_ / d_), B = w * (1.0 + a_ / d_), C = stop - R;
      const double t_brake = (-B + std::sqrt(B * B - 4.0 * A * C)) / (2.0 * A);
      duration = std::min((v_max_ - w) / a_, t_brake);
    } else {
      duration = (R - stop) / w;  // cruise (w ≈ v_max > 0)
    }
    duration = std::max(duration, 0.0);
    const double h = std::min(duration, t_s - t_);
    p_ += s * (w * h + 0.5 * acc * h * h);
    v_ = s * (w + acc * h);
    t_ += h;
    if (h == duration) {
      if (lands) {
        p_ = target_;
        v_ = 0.0;
        rest_ = true;
      } else if (acc == -d_ && w > v_max_) {
        v_ = s * v_max_;
      } else if (acc == a_ && std::fabs(s * v_ - v_max_) < 1e-9) {
        v_ = s * v_max_;
      } else if (acc == d_ && w < 0.0) {
        v_ = 0.0;
      }
    }
  }
  t_ = std::max(t_, t_s);
}

}  // namespace ipamacs::hw
