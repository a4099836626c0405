#pragma once
// SIGINT/SIGTERM as a safe stop: while a StopOnSignals exists, the first of them sets its
// flag() to the signal number, which the control program reads at its next period
// (ControlOptions::stop_request: it halts every axis, stops the trigger and finishes the
// log) and which interrupts referencing (RigBackend::activate); later ones only write
// "stopping all axes and finishing the log..." to stderr, so a second Ctrl-C never cuts the
// stop short and never leaves a stage moving. The destructor puts the previous handlers back.
//
// The flag is process-wide (signals are): one StopOnSignals at a time; constructing a second
// while one exists throws std::logic_error.
//
//   StopOnSignals signals;
//   options.stop_request = signals.flag();

#include <atomic>
#include <memory>

namespace ipamacs::session {

class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

  /// 0 until SIGINT or SIGTERM arrives, then that signal's number.
  const std::atomic<int>* flag() const;
  /// Exactly what the arrival of `signal` does (the flag, or the "stopping" line for a later
  /// one), from any thread: the live view's Stop button (live/live_server.h). Async-signal-
  /// and thread-safe; a no-op effect-wise while no StopOnSignals exists (nobody reads the flag).
  static void request(int signal) noexcept;

 private:
  struct Saved;
  std::unique_ptr<Saved> saved_;
};

}  // namespace ipamacs::session
