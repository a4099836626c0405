#pragma once
// The analog stage drive: one stage axis whose servo loop runs on the host. A servo amplifier
// takes a command voltage; the host reads the quadrature encoder and runs, every servo tick,
// the same replicas of the PMD trajectory generator and PID servo filter the simulated rig
// uses (pmd::TrajectoryGenerator, pmd::ServoFilter; docs/model.md#motion-card), closing the loop
// through a ServoIo (hw/analog/servo_io.h). One tick, in model::Stage's order:
//
//   c      = io.read_encoder_counts()                      [counts]
//   TG.step()                                              → p (counts), V, A (16.16 per cycle)
//   E      = p − c                                         [counts]; |E| > limit → fault
//   M      = ServoFilter(E, V, A)                          [PMD motor command, ±32767]
//   U      = clamp((M / 32767) · full_scale_v, ±output_limit_v)   [V]
//   io.write_command_v(U)
//
// All profile units follow from the servo rate: counts = mm · counts_per_mm, velocity in
// counts/tick, acceleration in counts/tick² (pmd/units.h with cycle_s = 1/servo_rate_hz).
// The servo gains are per tick, so gains identified on the PMD card (409.6 µs cycle, the
// default rate here) carry over only at that rate. full_scale_v is the command voltage of
// ±100 % (M = ±32767); with an amplifier of gain supply_v / full_scale_v the armature sees
// what the PWM stage of the card would give, and model::Stage's gains apply unchanged.
//
// Faults. A following error |E| above following_error_limit_mm, or any exception from the
// ServoIo, latches a fault in the tick that finds it: io.safe_off() (0 V; also every later
// tick while faulted), the profile halts (velocity 0, commanded position kept), and every
// motion command throws std::runtime_error with fault_message() until clear_fault(), which
// restarts the profile at rest at the encoder position with the filter reset.
//
// Two ways to run the loop:
//  - step(): one tick in the caller's thread (deterministic tests, simulated time);
//  - start(): a servo thread ticking at servo_rate_hz on a RealTimeClock (absolute
//    deadlines), at SCHED_FIFO realtime_priority with memory locked where the system
//    allows (RealtimeSetup; warnings otherwise). stop_loop() or the destructor joins it.
// Commands (move_to, set_velocity, stop, clear_fault) are validated and converted in the
// caller's thread and handed over through a one-command seqlock slot: the servo thread
// never blocks on the caller, and it picks up the newest command at its next tick (a command
// replaced before that tick never runs). Readings (position_mm(), …) are atomics updated
// every tick. Calls from several control threads are serialised by a mutex on the caller's
// side. The tick allocates nothing and throws nothing.
//
// Soft travel limits: a move_to target outside travel_limits throws std::invalid_argument;
// velocity contouring turns into a trapezoidal stop exactly at the limit once the braking
// distance reaches it (and stops at decel if the stage is already beyond it).
//
//   AnalogAxis x(io, AnalogAxisOptions{});           // the reference stage's card settings
//   x.start();  x.move_to(5.0, 2.0, 200.0, 200.0);   // or x.step() per tick, no thread

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hw/analog/servo_io.h"
#include "hw/interfaces.h"
#include "hw/latency_histogram.h"
#include "pmd/axis_params.h"
#include "pmd/servo_filter.h"
#include "pmd/trajectory_generator.h"
#include "pmd/units.h"

namespace ipamacs::hw {

struct AnalogAxisOptions {
  /// Servo loop rate [Hz]; the default is the reference rig's PMD cycle (1/409.6 µs, exactly
  /// 2441.40625 Hz), the rate the default gains were designed for.
  double servo_rate_hz = 2441.40625;
  /// Encoder counts per mm of carriage travel (4000 counts/rev × 2 rev/mm on the reference rig).
  double counts_per_mm = 8000.0;
  /// Servo-filter registers (chip units, per servo tick); default: the reference stage's
  /// (pmd::reference_servo_gains()). Gains fitted from a trace
  /// (identification::estimate_servo_gains) go here through servo_gains_from_fit().
  pmd::ServoGains gains = pmd::reference_servo_gains();
  /// Command voltage of the filter's full-scale output M = ±32767 [V], > 0.
  double full_scale_v = 10.0;
  /// Clip of the written command [V], in (0, io.command_limit_v()].
  double output_limit_v = 10.0;
  /// Following error |commanded − actual| above which the axis faults [mm], > 0.
  double following_error_limit_mm = 0.5;
  TravelLimits travel{-12.5, 12.5};
  double max_velocity_mm_s = 15.0;    ///< faster commands throw std::invalid_argument
  double acceleration_mm_s2 = 200.0;  ///< the default profile acceleration (reported)
  /// Per-mode profile accelerations (pmd::AxisParams; 0: acceleration_mm_s2).
  double formula_acceleration_mm_s2 = 0.0;
  double force_acceleration_mm_s2 = 0.0;
  /// SCHED_FIFO priority of the servo thread started by start(); 0: normal scheduling. Note:
  /// RealtimeSetup also locks (and at thread end unlocks) the memory of the whole process.
  int realtime_priority = 90;

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
  /// The card settings of a stage axis (servo cycle, gains, travel and limits) with its
  /// encoder scale [counts/mm] (for a model::StageParams p: for_stage(p, p.counts_per_mm()));
  /// full_scale_v and output_limit_v set to `full_scale_v` (the stage's gains then expect an
  /// amplifier of gain supply_v / full_scale_v). Not validated here: the AnalogAxis is.
  static AnalogAxisOptions for_stage(const pmd::AxisParams& stage, double counts_per_mm,
                                     double full_scale_v = 10.0);
};

/// Servo-filter registers from a fitted estimate: identification::ServoGainEstimate (the
/// least-squares fit of a motion-card trace, double-valued) or any struct with double fields
/// kp, ki, kd, kvff, kaff, bias. Each is rounded to the nearest integer register and clamped to
/// its range (gains ≥ 0, bias within ±32767); kout, the integration and output limits come from
/// `base` (the fit assumes kout = 65536). A non-finite value throws std::invalid_argument.
///   o.gains = servo_gains_from_fit(estimate_servo_gains(trace), o.gains);
template <class Estimate>
pmd::ServoGains servo_gains_from_fit(const Estimate& fit, pmd::ServoGains base = {}) {
  auto reg = [](double v, double lo, double hi) {
    if (!std::isfinite(v)) throw std::invalid_argument("servo_gains_from_fit: non-finite gain");
    return static_cast<std::int32_t>(std::lround(std::clamp(v, lo, hi)));
  };
  constexpr double kMax = 2147483647.0;
  const double kBias = pmd::kMaxMotorCommand;
  base.kp = reg(fit.kp, 0.0, kMax);
  base.ki = reg(fit.ki, 0.0, kMax);
  base.kd = reg(fit.kd, 0.0, kMax);
  base.kvff = reg(fit.kvff, 0.0, kMax);
  base.kaff = reg(fit.kaff, 0.0, kMax);
  base.bias = reg(fit.bias, -kBias, kBias);
  return base;
}

/// What a threaded servo loop did (stop_loop()).
struct ServoLoopSummary {
  double servo_rate_hz = 0.0;
  long ticks = 0;
  /// Deadlines that had already passed when the loop came to wait for them.
  long overruns = 0;
  /// Ticks dropped because the loop fell more than one period behind (the loop then
  /// re-anchors to the next deadline instead of running ticks back to back).
  long skipped_ticks = 0;
  LatencyStats latency;               ///< wake-up lateness of the servo thread
  std::string scheduling;             ///< RealtimeSetup::text()
  std::vector<std::string> warnings;  ///< RealtimeSetup::warnings()
  /// "647 ticks at 2441.41 Hz, 0 overrun(s), 0 skipped; wake-up lateness …; SCHED_FIFO 90, …",
  /// one "warning: …" line per warning.
  std::string text() const;
};

class AnalogAxis final : public MotionAxis {
 public:
  /// Validates the options against `io` (std::invalid_argument) and reads the encoder once
  /// (the profile starts at rest there; io's errors propagate). `io` must outlive the axis.
  AnalogAxis(ServoIo& io, const AnalogAxisOptions& options);
  /// Stops the servo thread (if running) and calls io.safe_off().
  ~AnalogAxis() override;
  AnalogAxis(const AnalogAxis&) = delete;
  AnalogAxis& operator=(const AnalogAxis&) = delete;

  // hw::MotionAxis. Commands throw std::runtime_error while faulted, std::invalid_argument on
  // bad arguments (non-finite, |v| above the maximum, a or d ≤ 0 or below one 16.16 unit per
  // tick², move targets outside the travel limits). They take effect at the next tick.
  void move_to(double target_mm, double v_mm_s, double a_mm_s2, double d_mm_s2) override;
  void set_velocity(double v_mm_s, double a_mm_s2, double d_mm_s2) override;
  void stop(double d_mm_s2) override;
  /// Encoder position at the last tick [mm].
  double position_mm() const override;
  /// Profile (commanded) velocity after the last tick [mm/s].
  double velocity_mm_s() const override;
  TravelLimits travel_limits() const override { return options_.travel; }
  double max_velocity_mm_s() const override { return options_.max_velocity_mm_s; }
  double acceleration_mm_s2() const override { return options_.acceleration_mm_s2; }
  double mode_acceleration_mm_s2(MotionMode mode) const override {
    const double a = mode == MotionMode::kFormula ? options_.formula_acceleration_mm_s2
                     : mode == MotionMode::kForce ? options_.force_acceleration_mm_s2
                                                  : 0.0;
    return a > 0.0 ? a : options_.acceleration_mm_s2;
  }
  /// Commanded − encoder position of the last tick [mm].
  double following_error_mm() const override;
  /// The host trajectory generator's commanded position after the last tick [mm] (exact).
  double profile_position_mm() const override { return commanded_position_mm(); }
  double encoder_resolution_mm() const override { return 1.0 / options_.counts_per_mm; }

  /// One servo tick in the calling thread. Throws std::logic_error while the thread runs.
  void step();
  /// Starts the servo thread; returns once it has set up its scheduling (warnings are then
  /// in realtime_warnings()). Throws std::logic_error if already running.
  void start();
  /// Stops and joins the servo thread (the output keeps its last value: call stop() first
  /// and wait, or rely on the destructor's safe_off). No-op summary if not running. start()
  /// and stop_loop() are for one owning thread, not to be called concurrently.
  ServoLoopSummary stop_loop();
  bool running() const { return running_.load(); }

  bool faulted() const { return fault_.load(); }
  /// Why the axis faulted (empty if it has not since the last clear_fault()).
  std::string fault_message() const;
  /// Ends a fault (no-op without one): the next tick restarts the profile at rest at the encoder
  /// position, resets the filter and drives again.
  void clear_fault();

  std::int64_t encoder_counts() const { return encoder_counts_.load(); }
  double commanded_position_mm() const;
  /// The voltage written at the last tick [V] (0 while faulted).
  double command_v() const { return command_v_.load(); }
  /// The PMD motor command of the last tick (filter output, ±32767).
  std::int16_t motor_command() const { return motor_command_.load(); }
  /// Trapezoid at its target with v = 0, or contouring velocity reached (as of the last tick).
  bool motion_complete() const { return motion_complete_.load(); }
  long ticks() const { return ticks_.load(); }
  /// Overruns of the running (or last) servo thread so far.
  long overruns() const { return overruns_.load(); }
  /// Contouring commands turned into a stop at a travel limit.
  long limit_stops() const { return limit_stops_.load(); }
  std::vector<std::string> realtime_warnings() const;
  const AnalogAxisOptions& options() const { return options_; }
  const pmd::PmdUnits& units() const { return units_; }

 private:
  enum class Kind : int { kNone = 0, kMove, kVelocity, kStop };
  struct Command {
    Kind kind = Kind::kNone;
    std::int64_t target_counts = 0;
    pmd::Fixed16 velocity = 0, accel = 0, decel = 0;
  };

  void post(const Command& c);  // caller's thread
  bool take(Command& c);        // servo thread
  void check_fault() const;
  void check_motion(double v_mm_s, double a_mm_s2, double d_mm_s2, bool positive_v) const;
  pmd::Fixed16 accel_fixed(double a_mm_s2, const char* what) const;
  void tick() noexcept;
  void apply(const Command& c);
  void guard_travel();
  void halt_output() noexcept;
  void latch_following_error(std::int64_t error_counts) noexcept;
  void latch_device(const char* what) noexcept;
  void drop_pending_and_fault() noexcept;
  void publish() noexcept;
  void run_loop();

  ServoIo& io_;
  AnalogAxisOptions options_;
  pmd::PmdUnits units_;
  double limit_counts_;
  std::int64_t min_counts_, max_counts_;

  // Owned by whoever ticks (the servo thread, or step()'s caller).
  pmd::TrajectoryGenerator tg_;
  pmd::ServoFilter filter_;
  std::uint64_t last_seq_ = 0;
  pmd::Fixed16 contour_decel_ = 1, contour_accel_ = 1;
  bool contouring_ = false;
  std::int64_t counts_ = 0;

  // The command slot: a seqlock (odd sequence: being written). Writers hold writer_mutex_.
  std::mutex writer_mutex_;
  std::atomic<std::uint64_t> seq_{0};
  std::atomic<int> slot_kind_{0};
  std::atomic<std::int64_t> slot_target_{0}, slot_velocity_{0}, slot_accel_{0}, slot_decel_{0};
  std::atomic<bool> reset_requested_{false};

  // Readings, published every tick.
  std::atomic<std::int64_t> encoder_counts_{0}, commanded_fixed_{0}, velocity_fixed_{0};
  std::atomic<std::int64_t> following_error_counts_{0};
  std::atomic<double> command_v_{0.0};
  std::atomic<std::int16_t> motor_command_{0};
  std::atomic<bool> motion_complete_{true};
  std::atomic<long> ticks_{0}, overruns_{0}, limit_stops_{0};

  std::atomic<bool> fault_{false};
  mutable std::mutex fault_mutex_;
  char fault_text_[320] = {};

  // The servo thread.
  std::thread thread_;
  std::atomic<bool> running_{false}, quit_{false};
  mutable std::mutex loop_mutex_;  // guards the four below
  std::condition_variable started_cv_;
  bool started_ = false;      // the thread has set up its scheduling
  ServoLoopSummary summary_;  // written by the thread before it ends
  std::vector<std::string> warnings_;
};

}  // namespace ipamacs::hw
