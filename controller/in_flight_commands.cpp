#include "controller/in_flight_commands.h"

#include <algorithm>
#include <cmath>

#include "controller/velocity_correction.h"

namespace ipamacs::controller {
namespace {

// The profile ramps from u towards `target` at ±a for dt: the distance, and u moved on.
double ramp(double& u, double target, double a, double dt) {
  if (!(dt > 0)) return 0.0;
  const double d = type2_distance(target, u, a, dt);
  u += std::clamp(target - u, -a * dt, a * dt);
  return d;
}

}  // namespace

void InFlightCommands::reserve(std::size_t capacity) {
  ring_.assign(std::max<std::size_t>(capacity, 1), Entry{0.0, 0.0});
  head_ = size_ = 0;
}

void InFlightCommands::pop_front() {
  head_ = (head_ + 1) % ring_.size();
  --size_;
}

void InFlightCommands::record(double act_time_s, double v_mm_s) {
  if (ring_.empty()) return;  // not reserved: nothing is predicted (the v_act fallback)
  if (size_ == ring_.size()) pop_front();
  ring_[(head_ + size_) % ring_.size()] = Entry{act_time_s, v_mm_s};
  ++size_;
}

InFlightCommands::Prediction InFlightCommands::predict(double now_s, double v_act_mm_s,
                                                       double a_mm_s2, double horizon_s) {
  // Keep only the newest command that has acted: the older ones are superseded.
  while (size_ >= 2 && at(1).act_time_s <= now_s) pop_front();
  double u = v_act_mm_s, target = v_act_mm_s, t = now_s, distance = 0.0;
  std::size_t i = 0;
  if (size_ > 0 && at(0).act_time_s <= now_s) target = at(i++).v_mm_s;
  const double end = now_s + horizon_s;
  for (; i < size_ && at(i).act_time_s <= end; ++i) {
    distance += ramp(u, target, a_mm_s2, at(i).act_time_s - t);
    t = std::max(t, at(i).act_time_s);
    target = at(i).v_mm_s;
  }
  distance += ramp(u, target, a_mm_s2, end - t);
  return {distance, u};
}

}  // namespace ipamacs::controller
