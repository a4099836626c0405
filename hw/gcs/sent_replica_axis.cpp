#include "hw/gcs/sent_replica_axis.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace ipamacs::hw {

SentReplicaAxis::SentReplicaAxis(MotionAxis& inner, Clock& clock)
    : ForwardingAxis(inner), clock_(clock), replica_(clock.now_s(), inner.position_mm()) {}

void SentReplicaAxis::move_to(double target_mm, double v, double a, double d) {
  inner().move_to(target_mm, v, a, d);  // refuses bad arguments before the replica moves
  replica_.move(clock_.now_s(), target_mm, v, a, d);
  stopping_ = false;
}

void SentReplicaAxis::set_velocity(double v, double a, double d) {
  inner().set_velocity(v, a, d);
  const double t = clock_.now_s();
  if (v == 0.0) {
    if (!stopping_) replica_stop(t, a, d);
    return;
  }
  const TravelLimits limits = inner().travel_limits();
  replica_.move(t, v > 0.0 ? limits.max_mm : limits.min_mm, std::fabs(v), a, d);
  stopping_ = false;
}

void SentReplicaAxis::stop(double d) {
  inner().stop(d);
  replica_stop(clock_.now_s(), inner().acceleration_mm_s2(), d);
}

void SentReplicaAxis::replica_stop(double t, double a, double d) {
  replica_.advance(t);
  stopping_ = true;
  const double u = replica_.velocity_mm_s();
  if (u == 0.0) {
    replica_.reset(t, replica_.position_mm());
    return;
  }
  const TravelLimits limits = inner().travel_limits();
  replica_.move(t,
                std::clamp(replica_.position_mm() + u * std::fabs(u) / (2.0 * d), limits.min_mm,
                           limits.max_mm),
                std::fabs(u), a, d);
}

double SentReplicaAxis::position_mm() const {
  const double p = inner().position_mm();
  const double t = clock_.now_s();
  replica_.advance(t);
  following_error_mm_ = replica_.position_mm() - p;
  if (replica_.at_rest()) replica_.reset(t, p);
  return p;
}

double SentReplicaAxis::velocity_mm_s() const {
  replica_.advance(clock_.now_s());
  return replica_.velocity_mm_s();
}

double SentReplicaAxis::profile_position_mm() const {
  replica_.advance(clock_.now_s());
  return replica_.position_mm();
}

std::array<bool, 3> sent_replica_axes(const RigHandles& handles) {
  std::array<bool, 3> out{};
  for (std::size_t a = 0; a < 3; ++a) {
    out[a] = handles.axes[a] && handles.axes[a]->profile_is_sent_replica();
  }
  return out;
}

SentReplicaView::SentReplicaView(const RigHandles& handles, const std::array<bool, 3>& which)
    : handles_(handles) {
  for (std::size_t a = 0; a < 3; ++a) {
    if (which[a] && handles_.axes[a] && handles_.clock) {
      handles_.axes[a] = &axes_[a].emplace(*handles_.axes[a], *handles_.clock);
    }
  }
}

}  // namespace ipamacs::hw
