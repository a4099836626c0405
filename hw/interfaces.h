#pragma once
// The hardware boundary: the only things the control program (controller/) sees.
// Like ros2_control's read/write, a rig is a set of motion axes, two force channels,
// a camera trigger and a clock. The simulated rig (hw/sim) and real hardware
// implement these; the rig description file chooses which (hw/rig/rig_factory.h).
// docs/hardware_boundary.md describes the boundary as a whole.
//
// The contract every implementation keeps:
//  - Units: mm, mm/s, mm/s², s, V, Hz. Axis order everywhere: 0 = X, 1 = Y, 2 = Z. Positions
//    are in the axis' zero frame (the program's frame: a backend shifts the controller's own
//    frame into it, hw/rig/hardware_rig.h FramedAxis).
//  - Time base: one per rig, the rig's Clock. now_s() starts near 0 when the backend is made
//    (simulated time: exactly 0; wall time: CLOCK_MONOTONIC since construction), and every
//    time stamp a device hands back (VoltageSample::time_s, camera edge times) is on it.
//  - Threading: the control program calls every function from one thread (its loop, or the
//    CLI before the loop); implementations are not required to be thread-safe towards callers.
//    A backend that runs threads of its own (a host servo loop, an emulator, a DAQ buffer)
//    synchronises them internally.
//  - Blocking: the per-period calls (move_to, set_velocity, stop, the readings, read,
//    read_edges, now_s) return within a bounded time that is short against a control period:
//    the simulated rig computes, a GCS axis does one round trip on its link (bounded by its
//    answer timeout), an analog axis hands the command to its servo thread. Only
//    Clock::wait_until() sleeps, and RigBackend's lifecycle calls may take long (referencing).
//  - Errors: a call that cannot do what it was asked throws a std::exception: the device's
//    error (link lost, controller refused the command, DAQ overflow, …) as std::runtime_error
//    or a subclass, an argument outside what the axis can do (|v| above its maximum, a
//    deceleration <= 0) as std::invalid_argument. Nothing is swallowed: the control program
//    relies on these exceptions for its faults — any exception from a call in the run loop
//    ends the run as "device error: <what()>", after stop() of every axis (whose own failures
//    are reported as stop failures, never thrown on). The configuration readings
//    (travel_limits, max_velocity_mm_s, acceleration_mm_s2, encoder_resolution_mm,
//    sample_rate_hz, has_channel) return values fixed when the backend was configured and do
//    not throw.
//  - Allocation: the per-period calls allocate nothing on their success path
//    (tests/controller/no_allocation_test.cpp, tests/hw/gcs_no_allocation_test.cpp,
//    tests/hw/analog_no_allocation_test.cpp).
//
//   RigHandles rig = backend->handles();
//   rig.axes[2]->set_velocity(-0.1, 100, 100);
//   rig.clock->wait_until(0.02);

#include <array>
#include <atomic>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "hw/latency_histogram.h"

namespace ipamacs::hw {

/// The operation mode a motion command serves (the host sets a profile acceleration per mode:
/// MotionAxis::mode_acceleration_mm_s2).
enum class MotionMode { kAbsolute, kFormula, kForce };

struct TravelLimits {
  double min_mm = -12.5;
  double max_mm = 12.5;
};

/// One positioning axis behind a motion controller. Commands act from the instant of the
/// call (the clock's now) and return without waiting for the motion.
class MotionAxis {
 public:
  virtual ~MotionAxis() = default;
  /// Trapezoidal point-to-point move to the absolute `target_mm` (the axis' zero frame) at
  /// most `v_mm_s`, accelerating at `a_mm_s2` and decelerating at `d_mm_s2` (all > 0); replaces
  /// any motion under way. Throws std::invalid_argument for v above max_velocity_mm_s() or a
  /// or d <= 0, the device's error otherwise. A target outside travel_limits() is the caller's
  /// to avoid (the control program checks patterns against the limits before the run); the
  /// device may refuse it (throws) or stop at its own limit.
  virtual void move_to(double target_mm, double v_mm_s, double a_mm_s2, double d_mm_s2) = 0;
  /// Velocity contouring: ramps at `a_mm_s2` (or `d_mm_s2` when slowing) to the signed
  /// velocity `v_mm_s` and keeps it until the next command (or the travel limit, where the
  /// device stops). Throws as move_to().
  virtual void set_velocity(double v_mm_s, double a_mm_s2, double d_mm_s2) = 0;
  /// Decelerates at `d_mm_s2` (> 0) to standstill and holds the position. Used by every
  /// fault stop, so it must work whatever state the axis is in; throws only when the device
  /// cannot be reached (the caller then reports that the stage may still move).
  virtual void stop(double d_mm_s2) = 0;
  /// Actual (encoder) position [mm], read now. Throws the device's error.
  virtual double position_mm() const = 0;
  /// Current velocity of the motion profile [mm/s] (what the controller reports as
  /// "current velocity"; the base of velocity correction). Throws the device's error.
  virtual double velocity_mm_s() const = 0;
  /// The positions the axis may command [mm] (min < max), in its zero frame; fixed after the
  /// backend is configured. Does not throw.
  virtual TravelLimits travel_limits() const = 0;
  /// The largest |v| move_to() and set_velocity() accept [mm/s] (> 0). Does not throw.
  virtual double max_velocity_mm_s() const = 0;
  /// The profile acceleration the axis uses by default [mm/s²] (> 0; also the deceleration of
  /// fault stops). Does not throw.
  virtual double acceleration_mm_s2() const = 0;
  /// The profile acceleration the host sets for commands serving `mode` [mm/s²] (> 0): the rig
  /// file's [stage] formula_acceleration_mm_s2 / force_acceleration_mm_s2 where the backend
  /// knows them (the simulated rig, analog axes), acceleration_mm_s2() otherwise and for
  /// absolute moves. Does not throw.
  virtual double mode_acceleration_mm_s2(MotionMode mode) const {
    (void)mode;
    return acceleration_mm_s2();
  }
  /// Following error: profile (commanded) position − actual position [mm], as of the last
  /// position_mm() reading. Axes that cannot tell return 0.
  virtual double following_error_mm() const { return 0.0; }
  /// Profile (commanded) position of the axis' trajectory generator now [mm], where the
  /// velocity commands act: the base of position tracking (controller/position_tracking.h).
  /// NaN where the axis cannot tell; the control program then uses position_mm() (the
  /// encoder, which lags the profile by the following error).
  virtual double profile_position_mm() const { return std::numeric_limits<double>::quiet_NaN(); }
  /// True where velocity_mm_s() and profile_position_mm() are the host's replica of the profile
  /// that lets every command act when it is sent (a GCS controller, which has no profile query):
  /// behind a command path that delays commands by L they describe the stage L from now, the
  /// state a new command acts on, so the control program does not replay the commands in flight
  /// on top of them (controller/in_flight_commands.h). False (the trajectory generator's own
  /// state now, as on the simulated rig) by default.
  virtual bool profile_is_sent_replica() const { return false; }
  /// Encoder resolution [mm per count]; 0 where unknown.
  virtual double encoder_resolution_mm() const { return 0.0; }
};

/// One DAQ sample of both force channels (0 = lateral X, 1 = normal Z).
struct VoltageSample {
  double time_s = 0.0;
  std::array<double, 2> volts{0.0, 0.0};
  std::array<bool, 2> saturated{false, false};
};

/// The two force channels of the DAQ card, sampled continuously at sample_rate_hz() into a
/// buffer that read() drains. The acquisition may start at the first read() (a hardware
/// backend arms the card then, so a long preparation cannot overflow its buffer).
class ForceChannels {
 public:
  virtual ~ForceChannels() = default;
  /// Moves the samples taken since the last call (oldest first, at most `max`) into `out`;
  /// returns their number (0 when none are new; samples beyond `max` wait for the next call).
  /// Time stamps are on the rig's clock. Throws the device's error (e.g. a buffer overrun:
  /// samples were lost).
  virtual std::size_t read(VoltageSample* out, std::size_t max) = 0;
  /// Samples per second and channel [Hz] (> 0), fixed after the backend is configured; the
  /// control program sizes its per-period buffers from it. Does not throw.
  virtual double sample_rate_hz() const = 0;
  /// Whether axis (0 X, 1 Y, 2 Z) has a force channel along it. Does not throw.
  virtual bool has_channel(int axis) const = 0;
};

/// The camera's trigger line: a pulse train whose edges are time-stamped on the rig's clock.
class CameraTrigger {
 public:
  virtual ~CameraTrigger() = default;
  /// Pulses at `rate_hz` for `duration_s` from now (rate 0: none); replaces a train under
  /// way. Throws the device's error.
  virtual void start(double rate_hz, double duration_s) = 0;
  /// Ends the pulse train now (no effect when none runs). Used by every fault stop; throws
  /// only when the device cannot be reached.
  virtual void stop() = 0;
  /// Moves the edge times issued since the last call (oldest first, at most `max`) into
  /// `out`; returns their number. Throws the device's error.
  virtual std::size_t read_edges(double* out, std::size_t max) = 0;
};

/// The rig's time base [s]: simulated time (wait_until() advances the model to t, as fast as
/// the model allows) or wall time (wait_until() sleeps to an absolute deadline).
class Clock {
 public:
  virtual ~Clock() = default;
  /// The time now [s] on this rig's time base (see the file comment). Monotonic. Does not
  /// throw.
  virtual double now_s() = 0;
  /// Returns at (or as soon as possible after) absolute time t_s on this clock; at once when
  /// t_s has passed (counted in overruns()). Blocks: the only call of the boundary that
  /// waits. Throws what advancing the simulated devices throws.
  virtual void wait_until(double t_s) = 0;
  /// Periods whose deadline had already passed when wait_until() was called.
  virtual long overruns() const { return 0; }
  /// Wake-up lateness statistics (real-time clocks; empty for simulated time).
  virtual LatencyStats latency() const { return {}; }
  /// Deadlines missed in a row up to now (real-time clocks).
  virtual long missed_streak() const { return 0; }
};

/// What a backend hands to the control program. Non-owning.
struct RigHandles {
  std::array<MotionAxis*, 3> axes{nullptr, nullptr, nullptr};
  ForceChannels* force = nullptr;
  CameraTrigger* camera = nullptr;
  Clock* clock = nullptr;
};

/// Where a backend is in its lifecycle (RigBackend below).
enum class RigState { kUnconfigured, kInactive, kActive };

/// A rig implementation: owns its devices and exposes them as handles.
///
/// Lifecycle, after ros2_control's hardware components:
///
///   unconfigured --configure()--> inactive --activate()--> active --deactivate()--> inactive
///
///  - configure(): validates the configuration and opens every device (connects to the
///    controllers, checks axes, stages and boards, reads travel and state) without moving
///    anything or switching any servo on. make_rig_backend() returns a configured backend.
///  - readiness_problems() (inactive): what activate() would have to change before a run.
///  - activate(reference, stop): makes the devices ready to move: servos on, host servo loops
///    running, and, with `reference`, the configured referencing move of each unreferenced axis
///    (this MOVES the stages). The CLI calls it without `reference` only after
///    readiness_problems() came back empty, so it switches nothing on that the user did not
///    ask for: the servos stay off until `ipamacs run --reference`.
///  - deactivate(): after the run; halts what activate() started in this process (see each
///    backend; a backend keeps a controller's own servo on where switching it off would lose
///    what the next run needs).
/// The state changes only when the call succeeds. The transitions are not thread-safe and
/// are made from the thread that runs the control program.
class RigBackend {
 public:
  virtual ~RigBackend() = default;
  /// The devices as handles, valid while the backend lives; requires configure() (the
  /// factory's backends are configured). Does not throw.
  virtual RigHandles handles() = 0;
  virtual const char* name() const = 0;
  /// True when the clock is wall time (hardware): the run then writes its log from a
  /// separate thread and may ask for real-time scheduling.
  virtual bool real_time() const { return false; }

  /// Unconfigured → inactive; no effect when already configured. Throws std::runtime_error
  /// naming the rig file's section for a device that does not answer or does not match
  /// (DeviceInUseError, hw/device_lock.h, when another process holds it); the backend then
  /// stays unconfigured, to be discarded (a second configure() is not supported).
  void configure() {
    if (state_ != RigState::kUnconfigured) return;
    on_configure();
    state_ = RigState::kInactive;
  }
  /// What keeps the devices from running a pattern (servo off, axis not referenced, …),
  /// found without moving anything; empty when ready. Requires configure().
  virtual std::vector<std::string> readiness_problems() { return {}; }
  /// Inactive → active (configures first when unconfigured); no effect when active. Makes the
  /// devices ready: servo on, and, if `reference`, the configured referencing move of every
  /// axis that is not referenced (this MOVES the stages). `stop` (may be null) interrupts
  /// referencing (the axis is halted, std::runtime_error). Throws on failure; the backend
  /// then stays inactive.
  void activate(bool reference, const std::atomic<int>* stop = nullptr) {
    if (state_ == RigState::kActive) return;
    configure();
    on_activate(reference, stop);
    state_ = RigState::kActive;
  }
  /// Active → inactive; no effect otherwise. Does not throw: what it cannot halt was already
  /// reported by the run's own stop (controller::RunSummary::stop_failures).
  void deactivate() noexcept {
    if (state_ != RigState::kActive) return;
    on_deactivate();
    state_ = RigState::kInactive;
  }
  RigState state() const { return state_; }

  /// What is connected (identification, axes, stages, limits, servo and reference state),
  /// read without moving anything: `ipamacs hw-info`.
  virtual std::string describe() { return std::string(name()) + "\n"; }
  /// What was found and corrected on connecting, for the user (e.g. an error code a
  /// controller kept from an earlier session, read and cleared); empty normally.
  virtual std::vector<std::string> notices() const { return {}; }

 protected:
  /// The backend's part of each transition (defaults: nothing to do, as for the simulated
  /// rig). on_deactivate() must not throw.
  virtual void on_configure() {}
  virtual void on_activate(bool /*reference*/, const std::atomic<int>* /*stop*/) {}
  virtual void on_deactivate() noexcept {}

 private:
  RigState state_ = RigState::kUnconfigured;
};

}  // namespace ipamacs::hw
