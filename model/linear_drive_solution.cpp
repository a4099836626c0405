#include "model/linear_drive_solution.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace ipamacs::model {

std::optional<LinearDriveSolution> LinearDriveSolution::make(const DriveParams& p) {
  LinearDriveSolution s;
  s.r_ = p.resistance_ohm;
  s.l_ = p.inductance_h;
  s.ke_ = p.back_emf_v_s_per_rad;
  s.km_ = p.torque_constant_nm_per_a;
  s.j_ = p.total_inertia_kg_m2();
  s.mu_ = p.friction.viscous_nm_s_per_rad;
  Eigen::Matrix2d a;
  a << -s.r_ / s.l_, -s.ke_ / s.l_, s.km_ / s.j_, -s.mu_ / s.j_;
  Eigen::EigenSolver<Eigen::Matrix2d> eig(a);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector2cd lambda = eig.eigenvalues();
  const Eigen::Matrix2cd vectors = eig.eigenvectors();
  for (int k = 0; k < 2; ++k) {
    if (std::fabs(lambda(k).imag()) > 0.0 || !(lambda(k).real() < 0.0)) return std::nullopt;
  }
  if (std::fabs(lambda(0).real() - lambda(1).real()) <
      1e-9 * std::fabs(lambda(0).real() + lambda(1).real())) {
    return std::nullopt;  // (near-)repeated eigenvalue: the modal form is ill-conditioned
  }
  const Eigen::Matrix2d v = vectors.real();
  const Eigen::Matrix2d v_inv = v.inverse();
  for (int k = 0; k < 2; ++k) {
    s.lambda_[k] = lambda(k).real();
    for (int row = 0; row < 2; ++row) {
      s.v_[row][k] = v(row, k);
      s.v_inv_[k][row] = v_inv(k, row);
    }
  }
  return s;
}

LinearDriveSolution::State LinearDriveSolution::slipping(const State& x0, double u_eff_v,
                                                         double opposing_nm, double h,
                                                         int direction,
                                                         double* min_directed_speed) const {
  // Interval lengths that differ only by the rounding of k·T are the same interval.
  if (std::fabs(h - cached_h_) > 1e-13 * h) {
    cached_h_ = h;
    for (int k = 0; k < 2; ++k) {
      const double lh = lambda_[k] * h;
      cached_exp_[k] = std::exp(lh);
      // (e^{λh} − 1)/λ; expm1 only where the subtraction would cancel.
      cached_int_[k] = (std::fabs(lh) < 0.1 ? std::expm1(lh) : cached_exp_[k] - 1.0) / lambda_[k];
    }
  }
  // Steady state of the (i, ω) subsystem, A·x_ss = −c:
  //   U − Ke·ω − R·i = 0,   Km·i − µ·ω − T = 0.
  const double det = r_ * mu_ + ke_ * km_;
  const double w_ss = (km_ * u_eff_v - r_ * opposing_nm) / det;
  const double i_ss = (u_eff_v - ke_ * w_ss) / r_;
  const double d0 = x0.current_a - i_ss, d1 = x0.omega_rad_s - w_ss;
  State x{i_ss, w_ss, x0.angle_rad + w_ss * h};
  double c[2];
  for (int k = 0; k < 2; ++k) {
    const double z = v_inv_[k][0] * d0 + v_inv_[k][1] * d1;
    c[k] = v_[1][k] * z;
    x.current_a += v_[0][k] * z * cached_exp_[k];
    x.omega_rad_s += c[k] * cached_exp_[k];
    x.angle_rad += c[k] * cached_int_[k];
  }
  if (min_directed_speed) {
    const double s = direction;
    double m = std::min(s * x0.omega_rad_s, s * x.omega_rad_s);
    // An interior extremum needs ω̇ to change sign between the ends.
    const double acc0 = c[0] * lambda_[0] + c[1] * lambda_[1];
    const double acc1 = c[0] * lambda_[0] * cached_exp_[0] + c[1] * lambda_[1] * cached_exp_[1];
    const double ratio = -(c[1] * lambda_[1]) / (c[0] * lambda_[0]);
    if (acc0 * acc1 < 0.0 && ratio > 0.0 && std::isfinite(ratio)) {
      const double t_star = std::log(ratio) / (lambda_[0] - lambda_[1]);
      if (t_star > 0.0 && t_star < h) {
        m = std::min(m, s * (w_ss + c[0] * std::exp(lambda_[0] * t_star) +
                             c[1] * std::exp(lambda_[1] * t_star)));
      }
    }
    *min_directed_speed = m;
  }
  return x;
}

double LinearDriveSolution::stuck_current(double i0, double u_eff_v, double h) const {
  const double i_ss = u_eff_v / r_;
  return i_ss + (i0 - i_ss) * std::exp(-r_ * h / l_);
}

}  // namespace ipamacs::model
