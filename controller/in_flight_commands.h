#pragma once
// The velocity commands of one axis still on their way to the card (docs/control_laws.md#modes):
// with a command latency L every command acts L after it is issued, so at 1 kHz on the twin
// (L = 16 ms) sixteen of them are in flight. To plan a new command from where the stage will be
// when it acts, the host replays them: the profile's velocity ramps at ±a towards the velocity
// of the last command that has acted, switching target as each pending one acts in turn.
//
//   predict(now, v_act, a, L):
//     u = v_act, target = the newest command with act_time ≤ now (none: v_act itself)
//     for each pending command c (now < c.act_time ≤ now + L, in order):
//       ramp u towards target over [t, c.act_time]  (type2_distance), target = c.v
//     ramp u towards target over [t, now + L]
//   → the distance travelled and the velocity at now + L.
// With one command per period T and L < T no command is pending at the next period, and this is
// the ramp from v_act towards the last command over L. A move (not a velocity) clears the record
// (the profile is then the card's own).
//
// Memory: a fixed ring reserved once (reserve()); record() never allocates — when full, the
// oldest record is dropped (it acted long ago if capacity ≥ L/T + 2). Not thread-safe.
//
// Example:
//   InFlightCommands f;  f.reserve(20);
//   f.record(now + L, v);                      // after issuing v at `now`
//   auto [d, u] = f.predict(now, v_act, a, L); // where it will be when the next command acts

#include <cstddef>
#include <vector>

namespace ipamacs::controller {

class InFlightCommands {
 public:
  struct Prediction {
    double distance_mm = 0.0;    ///< travelled from now to now + L (signed)
    double velocity_mm_s = 0.0;  ///< the profile's velocity at now + L
  };

  /// Room for `capacity` ≥ 1 records (allocates; call before the loop).
  void reserve(std::size_t capacity);
  void clear() { size_ = 0; }
  /// A command of velocity v that acts at act_time_s (issue time + L). Times must not decrease.
  void record(double act_time_s, double v_mm_s);
  /// See the header. a > 0; horizon_s ≥ 0. Drops records superseded before `now_s`.
  Prediction predict(double now_s, double v_act_mm_s, double a_mm_s2, double horizon_s);
  std::size_t size() const { return size_; }

 private:
  struct Entry {
    double act_time_s, v_mm_s;
  };
  const Entry& at(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  void pop_front();
  std::vector<Entry> ring_;
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace ipamacs::controller
