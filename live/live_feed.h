#pragma once
// What a live view shows of one run: the control loop's side (a controller::RunMonitor that
// copies each period into a lock-free ring, live/period_ring.h) and the run's side (what
// runs, its state, how it ended), for the server (live/live_server.h) to read.
//
// Threads: period() is the control loop's; it stores only atomics (no lock, no allocation, no
// system call but the wall-clock read that stamps the row). set_run(), set_state() and
// set_result() are the caller's (the CLI's main thread), under a mutex; the server's threads
// read through rows_since(), status_json() and result_json().
//
//   LiveFeed feed(1000.0);
//   feed.set_run(info_json);
//   session.run(progress, &feed);      // the loop publishes into the feed
//   feed.set_result(result_json);      // the page shows how it ended

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "controller/run_monitor.h"
#include "live/period_ring.h"

namespace ipamacs::live {

/// The record of one period in the ring: these fields, in this order
/// (docs/live_view.md#event-stream names them as the page receives them).
enum Field : std::size_t {
  kTime,         ///< n·T [s]
  kWallMs,       ///< wall clock (ms since the Unix epoch) when the loop published it
  kPattern,      ///< 0-based
  kPatternTime,  ///< [s] into the pattern
  kPatternLength,
  kModeX,  ///< 0 abs, 1 formula, 2 force (controller::ModeKind)
  kModeY,
  kModeZ,
  kX,
  kY,
  kZ,
  kIdealX,  ///< NaN: no ideal (force mode)
  kIdealY,
  kIdealZ,
  kLateral,  ///< [mN]
  kNormal,
  kLateralRef,  ///< NaN unless X is in force mode
  kNormalRef,   ///< NaN unless Z is in force mode
  kVoltsX,
  kVoltsZ,
  kCamera,
  kLimitEvents,
  kUncorrectable,
  kCameraFrames,
  kOverruns,
  kMissedStreak,
  kLimitAxis,  ///< −1 none
  kLimitWhat,  ///< 0 none, 1 velocity limit, 2 travel limit
  kFieldCount
};

/// The page's column names of the fields, in Field order.
const std::array<const char*, kFieldCount>& field_names();

enum class RunState { kPreparing, kRunning, kEnded };
const char* run_state_name(RunState s);

class LiveFeed final : public controller::RunMonitor {
 public:
  using Ring = PeriodRing<kFieldCount>;
  /// `frequency_hz`: the control rate (the ring holds ≥ 16 s of it, at least 4096 rows).
  explicit LiveFeed(double frequency_hz);

  void period(const controller::PeriodView& v) noexcept override;
  void ended(const controller::RunSummary& summary) noexcept override;

  /// What runs (a JSON object the page shows: patterns, modes, rig, …). Before the run.
  void set_run(std::string info_json);
  /// How it ended (JSON object: outcome, exit status, stop reason, log rows); the state
  /// becomes kEnded and the event stream sends it and closes.
  void set_result(std::string result_json);
  void set_state(RunState s) { state_.store(s); }
  RunState state() const { return state_.load(); }
  /// The loop's part has ended (ended() was called).
  bool loop_ended() const { return loop_ended_.load(); }
  double frequency_hz() const { return frequency_hz_; }

  const Ring& ring() const { return ring_; }
  /// The status document of GET /api/status (docs/live_view.md#endpoints).
  std::string status_json() const;
  std::string run_json() const;
  std::string result_json() const;  ///< empty until set_result()
  /// Stop requests from the page so far (POST /api/stop).
  long stop_requests() const { return stop_requests_.load(); }
  void count_stop_request() { ++stop_requests_; }

 private:
  double frequency_hz_;
  Ring ring_;
  std::atomic<RunState> state_{RunState::kPreparing};
  std::atomic<bool> loop_ended_{false};
  std::atomic<long> stop_requests_{0};
  mutable std::mutex mutex_;
  std::string run_;
  std::string result_;
};

}  // namespace ipamacs::live
