#pragma once
// The command path from the host to the motion card (issue 16, rig keys [command_path]
// latency_s, jitter_s): when a command the host issues at t takes effect on the card.
//
//   arrival  a = t + L + J·ξ,        L = latency_s ≥ 0, J = jitter_s ≥ 0, ξ ~ U[0, 1) seeded,
//   in order a' = max(a, a_prev)      (one bus, first in first out: a command never overtakes
//                                      the one issued before it, on any axis),
//   held     a'' = max(a', hold_until) (a card busy until a known instant, see below),
//   effect   t_eff = T_c·⌈a'' / T_c⌉   (the first servo cycle at or after the arrival; the card
//                                      reads its registers at the start of a cycle).
//
// A command that arrives while the previous one is still pending (not yet at a cycle start)
// is queued behind it; two that take effect at the same cycle start both act, in issue order,
// so for one axis the later overwrites the earlier's registers: only the last one counts, as on
// a PMD card, where each command writes the axis's buffered registers and the update acts at
// the next cycle.
//
// hold_until(t_h) makes every command issued before t_h (measured when it is issued) act no
// earlier than t_h: the published camera start ([camera] motion_lag_s, 32 ms after the trigger
// start) is this hold, L = J = 0 otherwise. clear_hold() ends it; a command exempt from the hold
// (an axis already moving when the trigger starts) passes exempt = true to schedule().
//
// Time in s, on the card's clock, in which cycle starts are the multiples of T_c = cycle_s > 0.
// Bad input (negative or non-finite latency/jitter, cycle ≤ 0) → std::invalid_argument from the
// constructor; schedule() with a non-finite time → std::invalid_argument.
//
//   CommandPath path({/*latency_s=*/0.003, /*jitter_s=*/0.001, /*cycle_s=*/409.6e-6, /*seed=*/7});
//   const double acts_at = path.schedule(t_now);   // queue the command for that instant

#include <cstdint>
#include <random>

namespace ipamacs::model {

struct CommandPathParams {
  double latency_s = 0.0;  ///< L: constant host-to-card delay
  double jitter_s = 0.0;   ///< J: extra uniform delay in [0, J)
  double cycle_s = 409.6e-6;
  std::uint64_t seed = 1;  ///< of the jitter (mt19937_64, our own uniform: reproducible)
};

class CommandPath {
 public:
  explicit CommandPath(const CommandPathParams& params);

  /// The instant a command issued at t_issue_s takes effect (a cycle start ≥ t_issue_s).
  double schedule(double t_issue_s, bool exempt_from_hold = false);
  /// Commands issued from now on act no earlier than t_s (until clear_hold()).
  void hold_until(double t_s) { hold_until_s_ = t_s; }
  void clear_hold() { hold_until_s_ = -1.0; }
  double hold_until_s() const { return hold_until_s_; }

  const CommandPathParams& params() const { return params_; }
  /// True when L = J = 0 and no hold: every command acts at the cycle start at or after it.
  bool immediate() const;

 private:
  CommandPathParams params_;
  std::mt19937_64 rng_;
  double last_arrival_s_ = -1e300;
  double hold_until_s_ = -1.0;
};

}  // namespace ipamacs::model
