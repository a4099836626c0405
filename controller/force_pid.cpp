#include "controller/force_pid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::controller {
namespace {

void require_positive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0)) {
    throw std::invalid_argument(std::string(field) + " must be a finite number > 0, got " +
                                std::to_string(value));
  }
}

}  // namespace

void ForcePidGains::validate() const {
  require_positive(g, "force PID gain g");
  if (!(ti > 0)) {  // +inf allowed: no integral action; NaN fails the comparison
    throw std::invalid_argument("force PID integral time ti must be > 0 (reference periods), got " +
                                std::to_string(ti));
  }
  if (!(std::isfinite(td) && td >= 0)) {
    throw std::invalid_argument(
        "force PID derivative time td must be a finite number >= 0 s, got " + std::to_string(td));
  }
  if (!(std::isfinite(schedule_factor) && schedule_factor >= 1)) {
    throw std::invalid_argument("force PID schedule_factor must be a finite number >= 1, got " +
                                std::to_string(schedule_factor));
  }
  require_positive(schedule_band_mn, "force PID schedule_band_mn");
  if (!(setpoint_weight >= 0 && setpoint_weight <= 1)) {
    throw std::invalid_argument("force PID setpoint_weight must be in [0, 1], got " +
                                std::to_string(setpoint_weight));
  }
  if (!(feedforward_gain >= 0 && feedforward_gain <= 2)) {
    throw std::invalid_argument("force PID feedforward_gain must be in [0, 2], got " +
                                std::to_string(feedforward_gain));
  }
  require_positive(feedforward_window_s, "force PID feedforward_window_s");
  if (!(std::isfinite(braking_margin) && braking_margin >= 0)) {
    throw std::invalid_argument("force PID braking_margin must be a finite number >= 0, got " +
                                std::to_string(braking_margin));
  }
  if (!(braking_band > 0 && braking_band <= 1)) {
    throw std::invalid_argument("force PID braking_band must be in (0, 1], got " +
                                std::to_string(braking_band));
  }
  if (!(std::isfinite(integral_band) && integral_band >= 0)) {
    throw std::invalid_argument("force PID integral_band must be a finite number >= 0, got " +
                                std::to_string(integral_band));
  }
}

ForcePid::ForcePid(const ForcePidGains& gains, PidForm form, double period_s,
                   double reference_period_s, DerivativeStart start)
    : gains_(gains), form_(form), period_s_(period_s), start_(start) {
  gains_.validate();
  require_positive(period_s, "force PID period_s");
  require_positive(reference_period_s, "force PID reference_period_s");
  if (form_ == PidForm::kPublished) {
    sum_step_ = 1;
    out_period_ = period_s;
  } else {
    sum_step_ = period_s / reference_period_s;
    out_period_ = reference_period_s;
  }
}

double ForcePid::update(double f_ref_mn, double f_sense_mn, double k_mn_per_mm, double v_limit_mm_s,
                        double lead_mm, BrakingUnseen unseen) {
  const double err = f_ref_mn - f_sense_mn;
  if (!std::isfinite(err) || !(std::isfinite(k_mn_per_mm) && k_mn_per_mm > 0)) return 0;
  // The 2-DOF form: P on b·r − y, D on c·r − y (c = 0 with derivative_on_measurement); with
  // b = c = 1 these are the error itself, bit for bit.
  const double p_err =
      gains_.setpoint_weight == 1.0 ? err : gains_.setpoint_weight * f_ref_mn - f_sense_mn;
  const double d_err = gains_.derivative_on_measurement ? -f_sense_mn : err;
  // A measurement derivative starts bumpless (there is no earlier reading to difference
  // against; the published error derivative keeps its first-period kick unless kBumpless).
  if (first_ && (start_ == DerivativeStart::kBumpless || gains_.derivative_on_measurement)) {
    error_prev_ = d_err;
  }
  first_ = false;
  double g = gains_.g;
  if (gains_.schedule_factor > 1) {
    g *= 1 + (gains_.schedule_factor - 1) * std::min(1.0, std::abs(err) / gains_.schedule_band_mn);
  }
  const double sum_before = error_sum_;
  // Integral separation: no integration while the error is beyond the band.
  if (gains_.integral_band == 0.0 || std::abs(err) <= gains_.integral_band * std::abs(f_ref_mn)) {
    error_sum_ += err * sum_step_;
  }
  const double d_term = gains_.td * (d_err - error_prev_) / period_s_;
  error_prev_ = d_err;
  double v = g * (p_err + error_sum_ / gains_.ti + d_term) / k_mn_per_mm / out_period_;
  if (gains_.anti_windup && std::abs(v) > v_limit_mm_s && v * err > 0) {
    error_sum_ = sum_before;  // saturated the way the error pushes: do not integrate
    v = g * (p_err + error_sum_ / gains_.ti + d_term) / k_mn_per_mm / out_period_;
  }
  if (gains_.braking_curve && brake_acceleration_ > 0 && f_ref_mn != 0.0) {
    const double s = f_ref_mn > 0 ? 1.0 : -1.0;  // the velocity's sign towards the reference
    const double r = std::abs(f_ref_mn), p = f_sense_mn * s;  // pressing magnitudes
    const double lead = std::isfinite(lead_mm) ? lead_mm : 0.0;
    const double u = std::isfinite(unseen.velocity_mm_s) ? unseen.velocity_mm_s : 0.0;
    const double delta = std::isfinite(unseen.delay_s) ? std::max(0.0, unseen.delay_s) : 0.0;
    // v = v_b(B − lead − max(u, v)·δ; D): explicit on either side of v = u (the header).
    const double b = ((1 + gains_.braking_margin) * r - p) / k_mn_per_mm - lead;
    double v_b = braking_velocity(std::max(0.0, b), brake_acceleration_, brake_delay_ + delta);
    if (v_b < u) {
      v_b = braking_velocity(std::max(0.0, b - u * delta), brake_acceleration_, brake_delay_);
    }
    double curbed = v;
    if (r - p > gains_.braking_band * r) {
      curbed = s * v_b;  // far below the reference: the curve drives
    } else if (v * s > v_b) {
      curbed = s * v_b;  // towards the reference, never faster than the curve
    }
    if (curbed != v) {
      error_sum_ = sum_before;  // the curve decided this period
      v = curbed;
    }
  }
  return v;
}

double ForcePid::braking_velocity(double distance_mm, double acceleration_mm_s2, double delay_s) {
  // v·D + v²/(2a) = d, the positive root without cancellation: 2d / (D + √(D² + 2d/a)).
  if (!(distance_mm > 0)) return 0.0;
  return 2 * distance_mm /
         (delay_s + std::sqrt(delay_s * delay_s + 2 * distance_mm / acceleration_mm_s2));
}

void ForcePid::set_braking(double acceleration_mm_s2, double delay_s) {
  if (!(std::isfinite(acceleration_mm_s2) && acceleration_mm_s2 >= 0)) {
    throw std::invalid_argument("force PID braking acceleration must be finite and >= 0, got " +
                                std::to_string(acceleration_mm_s2));
  }
  if (!(std::isfinite(delay_s) && delay_s >= 0)) {
    throw std::invalid_argument("force PID braking delay must be finite and >= 0 s, got " +
                                std::to_string(delay_s));
  }
  brake_acceleration_ = acceleration_mm_s2;
  brake_delay_ = delay_s;
}

void ForcePid::reset() {
  error_sum_ = 0;
  error_prev_ = 0;
  first_ = true;
}

}  // namespace ipamacs::controller
