#include "pmd/trajectory_generator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::pmd {
namespace {

using Tg = TrajectoryGenerator;

void check_rate(Fixed16 value, const char* what) {
  if (value <= 0 || value > Tg::kMaxRegister) {
    throw std::invalid_argument(std::string("TrajectoryGenerator: ") + what + " = " +
                                std::to_string(value) + " must be in (0, " +
                                std::to_string(Tg::kMaxRegister) + "] (Fixed16)");
  }
}

void check_position(std::int64_t counts, const char* what) {
  if (counts < -Tg::kMaxRegister || counts > Tg::kMaxRegister) {
    throw std::invalid_argument(std::string("TrajectoryGenerator: ") + what + " = " +
                                std::to_string(counts) + " counts is outside the 32-bit range");
  }
}

// Distance of the discrete stop that starts with one cycle at speed u and slows by d per cycle:
// u + (u−d) + (u−2d) + … over the positive terms = (m+1)·u − d·m(m+1)/2 with m = ⌊u/d⌋.
// For u, d ≤ kMaxRegister every product stays below 2^63.
std::int64_t stop_distance(std::int64_t u, std::int64_t d) {
  const std::int64_t m = u / d;
  return (m + 1) * u - (d * m) * (m + 1) / 2;
}

// Largest u ≥ 0 with stop_distance(u, d) ≤ r, for 0 ≤ r < stop_distance(kMaxRegister, d).
// On u ∈ [m·d, (m+1)·d) the distance is (m+1)·u − d·m(m+1)/2, so first find the largest m with
// d·m(m+1)/2 ≤ r (a floating estimate, corrected exactly), then solve the linear piece.
std::int64_t max_stoppable_speed(std::int64_t r, std::int64_t d) {
  const auto corner = [d](std::int64_t m) { return (d * m) * (m + 1) / 2; };
  auto m = static_cast<std::int64_t>(
      (std::sqrt(1.0 + 8.0 * static_cast<double>(r) / static_cast<double>(d)) - 1.0) / 2.0);
  while (m > 0 && corner(m) > r) --m;
  while (corner(m + 1) <= r) ++m;
  return m * d + (r - corner(m)) / (m + 1);
}

}  // namespace

TrajectoryGenerator::TrajectoryGenerator(std::int64_t position_counts) { reset(position_counts); }

void TrajectoryGenerator::reset(std::int64_t position_counts) {
  check_position(position_counts, "position");
  position_ = target_ = position_counts * kFixedOne;
  velocity_ = acceleration_ = 0;
  mode_ = ProfileMode::kTrapezoidal;
  command_velocity_ = accel_ = decel_ = 1;
}

void TrajectoryGenerator::move_to(std::int64_t target_counts, Fixed16 velocity, Fixed16 accel,
                                  Fixed16 decel) {
  check_position(target_counts, "target");
  check_rate(velocity, "velocity");
  check_rate(accel, "accel");
  check_rate(decel, "decel");
  mode_ = ProfileMode::kTrapezoidal;
  target_ = target_counts * kFixedOne;
  command_velocity_ = velocity;
  accel_ = accel;
  decel_ = decel;
  acceleration_ = 0;
}

void TrajectoryGenerator::set_velocity(Fixed16 velocity, Fixed16 accel, Fixed16 decel) {
  if (velocity < -kMaxRegister || velocity > kMaxRegister) {
    throw std::invalid_argument("TrajectoryGenerator: |velocity| = " + std::to_string(velocity) +
                                " exceeds " + std::to_string(kMaxRegister) + " (Fixed16)");
  }
  check_rate(accel, "accel");
  check_rate(decel, "decel");
  mode_ = ProfileMode::kVelocityContouring;
  command_velocity_ = velocity;
  accel_ = accel;
  decel_ = decel;
  acceleration_ = 0;
}

void TrajectoryGenerator::stop(Fixed16 decel) {
  check_rate(decel, "decel");
  set_velocity(0, decel, decel);
}

void TrajectoryGenerator::abrupt_stop() {
  mode_ = ProfileMode::kVelocityContouring;
  command_velocity_ = velocity_ = acceleration_ = 0;
}

void TrajectoryGenerator::step() {
  const Fixed16 v_old = velocity_;
  if (mode_ == ProfileMode::kTrapezoidal) {
    step_trapezoidal();
  } else {
    step_contouring();
  }
  position_ += velocity_;
  acceleration_ = velocity_ - v_old;
}

void TrajectoryGenerator::step_trapezoidal() {
  const Fixed16 r = target_ - position_;
  // Direction towards the target (at the target either sign slows v to 0 at decel).
  const Fixed16 s = r < 0 ? -1 : 1;
  const Fixed16 distance = s * r;
  const Fixed16 w = s * velocity_;
  // Highest speed the rate limits allow: speeding up at accel, or slowing/reversing at decel.
  Fixed16 w_next = std::min(w >= 0 ? w + accel_ : w + decel_, command_velocity_);
  if (w_next > 0 && stop_distance(w_next, decel_) > distance) {
    w_next = max_stoppable_speed(distance, decel_);
  }
  if (w >= 0) w_next = std::max(w_next, w - decel_);
  velocity_ = s * w_next;
}

void TrajectoryGenerator::step_contouring() {
  const Fixed16 v = velocity_;
  const Fixed16 vc = command_velocity_;
  const bool speeding_up = (v == 0 || (v > 0) == (vc > 0)) && std::abs(vc) > std::abs(v);
  const Fixed16 rate = speeding_up ? accel_ : decel_;
  velocity_ = vc > v ? std::min(vc, v + rate) : std::max(vc, v - rate);
}

std::int64_t TrajectoryGenerator::position_counts() const {
  const Fixed16 shifted = position_ + kFixedOne / 2;
  // Floor division, so that halves round towards +∞ on both sides of zero.
  return shifted >= 0 ? shifted / kFixedOne : -((-shifted + kFixedOne - 1) / kFixedOne);
}

bool TrajectoryGenerator::motion_complete() const {
  if (mode_ == ProfileMode::kTrapezoidal) return position_ == target_ && velocity_ == 0;
  return velocity_ == command_velocity_;
}

}  // namespace ipamacs::pmd
