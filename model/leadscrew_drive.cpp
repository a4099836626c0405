#include "model/leadscrew_drive.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "model/backlash.h"
#include "model/linear_drive_solution.h"

namespace ipamacs::model {
namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kRootCount = 4;

void require_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("drive parameter ") + name +
                                " must be finite and > 0 (got " + std::to_string(value) + ")");
  }
}
void require_non_negative(double value, const char* name) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("drive parameter ") + name +
                                " must be finite and >= 0 (got " + std::to_string(value) + ")");
  }
}

}  // namespace

double DriveParams::total_inertia_kg_m2() const {
  const double r = 1.0 / (kTwoPi * pitch_rev_per_mm * 1000.0);  // m per rad
  return rotor_inertia_kg_m2 + 0.5 * screw_mass_kg * screw_radius_m * screw_radius_m +
         carried_mass_kg * r * r;
}

double DriveParams::mm_per_rad() const { return 1.0 / (kTwoPi * pitch_rev_per_mm); }

void DriveParams::validate() const {
  require_positive(resistance_ohm, "resistance_ohm");
  require_positive(inductance_h, "inductance_h");
  require_positive(back_emf_v_s_per_rad, "back_emf_v_s_per_rad");
  require_positive(torque_constant_nm_per_a, "torque_constant_nm_per_a");
  require_positive(rotor_inertia_kg_m2, "rotor_inertia_kg_m2");
  require_non_negative(screw_mass_kg, "screw_mass_kg");
  require_non_negative(screw_radius_m, "screw_radius_m");
  require_non_negative(carried_mass_kg, "carried_mass_kg");
  require_positive(pitch_rev_per_mm, "pitch_rev_per_mm");
  require_non_negative(gravity_m_s2, "gravity_m_s2");
  require_non_negative(velocity_backlash_rad_s, "velocity_backlash_rad_s");
  require_non_negative(lost_motion_mm, "lost_motion_mm");
  require_non_negative(carriage_hold_force_n, "carriage_hold_force_n");
  friction.validate();
  dead_zone.validate();
}

void DriveIntegratorOptions::validate() const {
  if (!(relative_tolerance > 0.0) || !(atol_current_a > 0.0) || !(atol_omega_rad_s > 0.0) ||
      !(atol_angle_rad > 0.0) || !(max_step_s >= 0.0)) {
    throw std::invalid_argument("drive integrator tolerances must be positive");
  }
}

// The ODE as CVODE sees it, for the drive's current mode. Smooth within a mode.
class LeadscrewDrive::System final : public OdeSystem {
 public:
  explicit System(const LeadscrewDrive& drive) : d_(drive) {}

  void rhs(double t, const double* y, double* ydot) override {
    const DriveParams& p = d_.params_;
    const double u_eff = p.dead_zone.apply(d_.input_v(t));
    const double i = y[kCurrent];
    const double omega = d_.stuck_ ? 0.0 : y[kOmega];
    ydot[kCurrent] =
        (u_eff - p.back_emf_v_s_per_rad * omega - p.resistance_ohm * i) / p.inductance_h;
    if (d_.stuck_) {
      ydot[kOmega] = 0.0;
      ydot[kAngle] = 0.0;
    } else {
      ydot[kOmega] = (p.torque_constant_nm_per_a * i -
                      slip_friction_nm(p.friction, omega, d_.direction_) - d_.load_torque_nm()) /
                     d_.inertia_;
      ydot[kAngle] = omega;
    }
    ydot[kMeasuredAngle] =
        PlayOperator::engaged_output(d_.velocity_play_y0_, omega, 0.5 * p.velocity_backlash_rad_s);
  }

  void jacobian(double /*t*/, const double* y, double* jac) override {
    const DriveParams& p = d_.params_;
    for (int k = 0; k < kStates * kStates; ++k) jac[k] = 0.0;
    auto at = [jac](int row, int col) -> double& { return jac[row + kStates * col]; };
    at(kCurrent, kCurrent) = -p.resistance_ohm / p.inductance_h;
    if (d_.stuck_) return;
    at(kCurrent, kOmega) = -p.back_emf_v_s_per_rad / p.inductance_h;
    at(kOmega, kCurrent) = p.torque_constant_nm_per_a / d_.inertia_;
    at(kOmega, kOmega) = -p.friction.viscous_nm_s_per_rad / d_.inertia_;
    at(kAngle, kOmega) = 1.0;
    const double gap = y[kOmega] - d_.velocity_play_y0_;
    const bool engaged =
        std::fabs(gap) > 0.5 * p.velocity_backlash_rad_s || p.velocity_backlash_rad_s == 0.0;
    at(kMeasuredAngle, kOmega) = engaged ? 1.0 : 0.0;
  }

  void roots(double t, const double* y, double* g) override {
    const DriveParams& p = d_.params_;
    if (d_.stuck_) {
      const double tau = p.torque_constant_nm_per_a * y[kCurrent] - d_.load_torque_nm();
      g[0] = tau - p.friction.static_nm;  // breakaway forwards
      g[1] = tau + p.friction.static_nm;  // breakaway backwards
    } else {
      g[0] = y[kOmega];  // reversal or stop
      if (p.velocity_backlash_rad_s > 0.0) {
        double ydot[kStates];
        rhs(t, y, ydot);
        g[1] = ydot[kOmega];  // extremum of ω: the velocity play starts a new segment
      } else {
        g[1] = 1.0;
      }
    }
    if (d_.u_function_) {
      const double u = d_.u_function_(t);
      g[2] = u - p.dead_zone.upper_v;
      g[3] = u - p.dead_zone.lower_v;
    } else {
      g[2] = g[3] = 1.0;
    }
  }

 private:
  const LeadscrewDrive& d_;
};

LeadscrewDrive::LeadscrewDrive(const DriveParams& params, const DriveIntegratorOptions& options,
                               double position_mm)
    : params_(params) {
  params_.validate();
  options.validate();
  // Without static friction there is no stuck mode: the motor moves under any torque.
  stuck_ = params_.friction.static_nm > 0.0;
  inertia_ = params_.total_inertia_kg_m2();
  mm_per_rad_ = params_.mm_per_rad();
  m_per_rad_ = mm_per_rad_ * 1e-3;
  y_[kAngle] = y_[kMeasuredAngle] = position_mm / mm_per_rad_;
  carriage_mm_ = carriage_play_mm_ = position_mm;
  update_carriage();

  OdeOptions ode;
  ode.size = kStates;
  ode.relative_tolerance = options.relative_tolerance;
  ode.absolute_tolerance = {options.atol_current_a, options.atol_omega_rad_s,
                            options.atol_angle_rad, options.atol_angle_rad};
  ode.root_count = kRootCount;
  ode.max_step_s = options.max_step_s;
  // Restarts happen at switching points and input steps, where the fast electrical
  // transient starts: a first step of 1 % of L/R saves CVODE its step estimate.
  ode.initial_step_s = 0.01 * params_.inductance_h / params_.resistance_ohm;
  if (options.exact_linear_segments) {
    if (auto exact = LinearDriveSolution::make(params_)) {
      exact_ = std::make_unique<LinearDriveSolution>(*exact);
    }
  }
  system_ = std::make_unique<System>(*this);
  solver_ = std::make_unique<OdeSolver>(*system_, ode);
}

LeadscrewDrive::~LeadscrewDrive() = default;

void LeadscrewDrive::set_voltage(double u_v) {
  if (!u_function_ && u_v == u_held_) return;  // nothing changes: keep the history
  u_function_ = nullptr;
  u_held_ = u_v;
  needs_restart_ = true;
}

void LeadscrewDrive::set_voltage_function(std::function<double(double)> u_of_t) {
  u_function_ = std::move(u_of_t);
  needs_restart_ = true;
}

void LeadscrewDrive::set_external_force_n(double force_n) {
  if (force_n == external_force_n_) return;
  external_force_n_ = force_n;
  needs_restart_ = true;
}

double LeadscrewDrive::voltage_v() const { return input_v(t_); }

double LeadscrewDrive::encoder_omega_rad_s() const {
  return PlayOperator::engaged_output(velocity_play_y0_, stuck_ ? 0.0 : y_[kOmega],
                                      0.5 * params_.velocity_backlash_rad_s);
}

double LeadscrewDrive::load_torque_nm() const {
  return -(external_force_n_ + params_.gravity_force_n()) * m_per_rad_;
}

OdeStats LeadscrewDrive::solver_stats() const { return solver_->stats(); }

// Puts the mode machine in the state the current (t, y) demands, for the cases the
// root finder cannot see: a restart exactly on a switching surface.
void LeadscrewDrive::resolve_mode() {
  const DriveParams& p = params_;
  if (!stuck_) return;
  const double tau = p.torque_constant_nm_per_a * y_[kCurrent] - load_torque_nm();
  int dir = breakaway_direction(p.friction, tau);
  if (dir == 0 && std::fabs(tau) >= p.friction.static_nm) {
    // On the boundary |τ| = Ms: break away if τ is growing outwards.
    const double u_eff = p.dead_zone.apply(input_v(t_));
    const double tau_dot =
        p.torque_constant_nm_per_a * (u_eff - p.resistance_ohm * y_[kCurrent]) / p.inductance_h;
    if (tau_dot * tau > 0.0 || (tau == 0.0 && tau_dot != 0.0)) dir = tau_dot > 0.0 ? 1 : -1;
  }
  if (dir != 0) {
    stuck_ = false;
    direction_ = dir;
  }
}

void LeadscrewDrive::restart() {
  if (stuck_) y_[kOmega] = 0.0;
  velocity_play_y0_ = PlayOperator::engaged_output(velocity_play_y0_, y_[kOmega],
                                                   0.5 * params_.velocity_backlash_rad_s);
  const int directions[kRootCount] = {stuck_ ? 1 : -direction_, stuck_ ? -1 : 0, 0, 0};
  solver_->set_root_directions(directions);
  solver_->reset(t_, y_);
  needs_restart_ = false;
}

// ω has reached zero while slipping: stop (stuck) or go on the other way.
void LeadscrewDrive::switch_at_zero_speed() {
  const DriveParams& p = params_;
  if (p.friction.static_nm == 0.0) {
    // No stiction: ω passes through zero; only the sign of Mc (= 0 here) would change.
    direction_ = -direction_;
    return;
  }
  y_[kOmega] = 0.0;
  const double tau = p.torque_constant_nm_per_a * y_[kCurrent] - load_torque_nm();
  const int dir = breakaway_direction(p.friction, tau);
  if (dir == 0) {
    stuck_ = true;
  } else {
    direction_ = dir;
  }
}

void LeadscrewDrive::handle_root(const std::vector<int>& flags) {
  if (stuck_) {
    // A breakaway root fired: trust it rather than re-testing |τ| > Ms at a point
    // the root finder located only to within its tolerance.
    if (flags[0] != 0) {
      stuck_ = false;
      direction_ = 1;
    } else if (flags[1] != 0) {
      stuck_ = false;
      direction_ = -1;
    }
    return;
  }
  if (flags[0] != 0) switch_at_zero_speed();
  // flags[1] (extremum of ω) and flags[2..3] (dead-zone edges) need only the restart,
  // which also closes the velocity-play segment.
}

void LeadscrewDrive::update_carriage() {
  const double nut_mm = y_[kAngle] * mm_per_rad_;
  const double b = params_.lost_motion_mm;
  if (b == 0.0) {
    carriage_mm_ = carriage_play_mm_ = nut_mm;
    return;
  }
  const double force = external_force_n_ + params_.gravity_force_n();
  if (std::fabs(force) > params_.carriage_hold_force_n) {
    carriage_play_mm_ = nut_mm + (force > 0.0 ? 0.5 * b : -0.5 * b);
  } else {
    carriage_play_mm_ = PlayOperator::engaged_output(carriage_play_mm_, nut_mm, 0.5 * b);
  }
  carriage_mm_ = carriage_play_mm_;
}

// The encoder-side angle θm over a closed-form interval from the current state: θm = θ
// without the published velocity backlash, else the integral of its output (the play
// state velocity_play_y0_ is brought to the interval's end, as restart() does for
// CVODE). Called before the state is advanced.
void LeadscrewDrive::advance_stuck_play(double h) {
  const double half_width = 0.5 * params_.velocity_backlash_rad_s;
  if (half_width == 0.0) return;  // θ does not move, nor does θm
  velocity_play_y0_ = PlayOperator::engaged_output(velocity_play_y0_, 0.0, half_width);
  y_[kMeasuredAngle] += velocity_play_y0_ * h;
}

void LeadscrewDrive::advance_slipping_play(double angle_end_rad, double u_eff, double opposing,
                                           double h) {
  const double half_width = 0.5 * params_.velocity_backlash_rad_s;
  if (half_width == 0.0) {
    y_[kMeasuredAngle] = angle_end_rad;
    return;
  }
  const LinearDriveSolution::State x0{y_[kCurrent], y_[kOmega], y_[kAngle]};
  y_[kMeasuredAngle] +=
      exact_->played_angle(x0, u_eff, opposing, h, half_width, &velocity_play_y0_);
}

// Closed-form advance over [t_, t_s] when the interval provably holds no mode
// switch; false (state untouched) otherwise.
bool LeadscrewDrive::advance_exactly(double t_s, int depth) {
  if (!exact_ || u_function_) return false;
  const DriveParams& p = params_;
  resolve_mode();
  const double h = t_s - t_;
  const double u_eff = p.dead_zone.apply(u_held_);
  const double load = load_torque_nm();
  if (stuck_) {
    const double i1 = exact_->stuck_current(y_[kCurrent], u_eff, h);
    // i(t) is monotone, so |τ| ≤ Ms at both ends means it held all along.
    const int dir = breakaway_direction(p.friction, p.torque_constant_nm_per_a * i1 - load);
    if (dir != 0) {
      // Breakaway inside the interval: i(t) = i_ss + (i₀ − i_ss)·e^{−R·t/L} reaches
      // i* = (ML ± Ms)/Km at t* = −(L/R)·ln((i* − i_ss)/(i₀ − i_ss)), in closed form.
      const double i_star = (load + dir * p.friction.static_nm) / p.torque_constant_nm_per_a;
      const double i_ss = u_eff / p.resistance_ohm;
      const double ratio = (i_star - i_ss) / (y_[kCurrent] - i_ss);
      if (!(ratio > 0.0 && ratio <= 1.0)) return false;  // not bracketed: let CVODE find it
      const double t_star = -p.inductance_h / p.resistance_ohm * std::log(ratio);
      if (!(t_star >= 0.0 && t_star < h)) return false;
      advance_stuck_play(t_star);
      y_[kCurrent] = i_star;
      y_[kOmega] = 0.0;
      t_ += t_star;
      stuck_ = false;
      direction_ = dir;
      needs_restart_ = true;
      ++exact_segments_;
      ++mode_switches_;
      // The rest of the interval slips; in closed form too if it stays linear.
      if (t_s > t_ && advance_exactly(t_s, depth + 1)) return true;
      return t_s <= t_;  // else CVODE continues from the breakaway (state is consistent)
    }
    advance_stuck_play(h);
    y_[kCurrent] = i1;
  } else {
    const double opposing = p.friction.coulomb_nm * direction_ + load;
    const LinearDriveSolution::State x0{y_[kCurrent], y_[kOmega], y_[kAngle]};
    double min_speed = 0.0;
    const LinearDriveSolution::State x1 =
        exact_->slipping(x0, u_eff, opposing, h, direction_, &min_speed);
    // No switch iff ω keeps the slip direction over the whole interval (then θ is
    // also monotone, as the lost-motion play requires). At the start ω may be 0
    // (just broke away) as long as it moves off in the slip direction.
    bool crosses = false;
    if (x0.omega_rad_s == 0.0) {
      const double a0 = exact_->angular_acceleration(x0.current_a, 0.0, opposing);
      if (!(a0 * direction_ > 0.0)) return false;
      // ω leaves 0 the right way; it returns to 0 inside only if it ends on the other
      // side (two exponentials make at most one extremum).
      crosses = !(x1.omega_rad_s * direction_ > 0.0);
    } else {
      crosses = !(min_speed > 0.0);
    }
    if (crosses) {
      // The motor stops (or reverses) inside: advance in closed form to that instant
      // and switch the friction mode there, as the root finder would.
      if (depth > 64) return false;
      const double t_stop = exact_->stop_time(x0, u_eff, opposing, h, direction_);
      if (!(t_stop >= 0.0 && t_stop <= h)) return false;
      const LinearDriveSolution::State xs = exact_->slipping(x0, u_eff, opposing, t_stop);
      advance_slipping_play(xs.angle_rad, u_eff, opposing, t_stop);
      y_[kCurrent] = xs.current_a;
      y_[kOmega] = 0.0;
      y_[kAngle] = xs.angle_rad;
      t_ += t_stop;
      update_carriage();
      ++exact_segments_;
      ++mode_switches_;
      switch_at_zero_speed();
      needs_restart_ = true;
      if (t_s > t_ && advance_exactly(t_s, depth + 1)) return true;
      return t_s <= t_;
    }
    advance_slipping_play(x1.angle_rad, u_eff, opposing, h);
    y_[kCurrent] = x1.current_a;
    y_[kOmega] = x1.omega_rad_s;
    y_[kAngle] = x1.angle_rad;
  }
  t_ = t_s;
  update_carriage();
  needs_restart_ = true;  // CVODE's history no longer matches the state
  ++exact_segments_;
  return true;
}

void LeadscrewDrive::advance_to(double t_s, bool sample_only) {
  if (!(t_s >= t_)) {
    throw std::invalid_argument("LeadscrewDrive::advance_to: time must not go backwards");
  }
  if (t_s == t_) return;
  if (advance_exactly(t_s)) return;
  if (needs_restart_) {
    resolve_mode();
    restart();
  }
  // Each pass ends at t_s or at a switching point; between switching points the
  // motor angle is monotone, so updating the carriage play there is exact.
  int guard = 0;
  while (t_ < t_s) {
    const OdeSolver::Result r = solver_->advance(t_s, y_, !sample_only);
    t_ = r.t;
    update_carriage();
    if (!r.root) break;
    ++mode_switches_;
    handle_root(solver_->root_flags());
    resolve_mode();
    // After the switch the rest of the interval is often linear again.
    if (t_ < t_s && advance_exactly(t_s)) return;
    restart();
    if (++guard > 100000) {
      throw std::runtime_error("LeadscrewDrive: too many mode switches in one interval");
    }
  }
  t_ = t_s;
}

}  // namespace ipamacs::model
