#pragma once
// The hardware boundary: the only things the control program (controller/) sees.
// Like ros2_control's read/write, a rig is a set of motion axes, two force channels,
// a camera trigger and a clock. The simulated rig (hw/sim) and real hardware
// implement these; the rig description file chooses which (hw/rig/rig_factory.h).
//
// Units: mm, mm/s, mm/s², s, V. Axis order everywhere: 0 = X, 1 = Y, 2 = Z.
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

struct TravelLimits {
  double min_mm = -12.5;
  double max_mm = 12.5;
};

/// One positioning axis behind a motion controller.
class MotionAxis {
 public:
  virtual ~MotionAxis() = default;
  /// Trapezoidal point-to-point move (absolute target in the axis' zero frame).
  virtual void move_to(double target_mm, double v_mm_s, double a_mm_s2, double d_mm_s2) = 0;
  /// Velocity contouring: ramp at a (or d when slowing) to the signed velocity.
  virtual void set_velocity(double v_mm_s, double a_mm_s2, double d_mm_s2) = 0;
  virtual void stop(double d_mm_s2) = 0;
  /// Actual (encoder) position [mm].
  virtual double position_mm() const = 0;
  /// Current velocity of the motion profile [mm/s] (what the controller reports as
  /// "current velocity"; the base of velocity correction).
  virtual double velocity_mm_s() const = 0;
  virtual TravelLimits travel_limits() const = 0;
  virtual double max_velocity_mm_s() const = 0;
  /// The profile acceleration the axis uses by default [mm/s²].
  virtual double acceleration_mm_s2() const = 0;
  /// Following error: profile (commanded) position − actual position [mm], as of the last
  /// position_mm() reading. Axes that cannot tell return 0.
  virtual double following_error_mm() const { return 0.0; }
  /// Profile (commanded) position of the axis' trajectory generator now [mm], where the
  /// velocity commands act: the base of position tracking (controller/position_tracking.h).
  /// NaN where the axis cannot tell; the control program then uses position_mm() (the
  /// encoder, which lags the profile by the following error).
  virtual double profile_position_mm() const { return std::numeric_limits<double>::quiet_NaN(); }
  /// Encoder resolution [mm per count]; 0 where unknown.
  virtual double encoder_resolution_mm() const { return 0.0; }
};

/// One DAQ sample of both force channels (0 = lateral X, 1 = normal Z).
struct VoltageSample {
  double time_s = 0.0;
  std::array<double, 2> volts{0.0, 0.0};
  std::array<bool, 2> saturated{false, false};
};

class ForceChannels {
 public:
  virtual ~ForceChannels() = default;
  /// Moves the samples taken since the last call (oldest first, at most `max`)
  /// into `out`; returns their number.
  virtual std::size_t read(VoltageSample* out, std::size_t max) = 0;
  virtual double sample_rate_hz() const = 0;
  /// Whether axis (0 X, 1 Y, 2 Z) has a force channel along it.
  virtual bool has_channel(int axis) const = 0;
};

class CameraTrigger {
 public:
  virtual ~CameraTrigger() = default;
  /// Pulses at rate_hz for duration_s from now (rate 0: none).
  virtual void start(double rate_hz, double duration_s) = 0;
  virtual void stop() = 0;
  /// Moves the edge times issued since the last call into `out`; returns their number.
  virtual std::size_t read_edges(double* out, std::size_t max) = 0;
};

class Clock {
 public:
  virtual ~Clock() = default;
  virtual double now_s() = 0;
  /// Returns at (or as soon as possible after) absolute time t_s on this clock.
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

/// A rig implementation: owns its devices and exposes them as handles.
class RigBackend {
 public:
  virtual ~RigBackend() = default;
  virtual RigHandles handles() = 0;
  virtual const char* name() const = 0;
  /// True when the clock is wall time (hardware): the run then writes its log from a
  /// separate thread and may ask for real-time scheduling.
  virtual bool real_time() const { return false; }
  /// What keeps the devices from running a pattern (servo off, axis not referenced, …),
  /// found without moving anything; empty when ready.
  virtual std::vector<std::string> readiness_problems() { return {}; }
  /// Makes the devices ready: servo on, and, if `reference`, the configured referencing
  /// move of every axis that is not referenced (this MOVES the stages). `stop` (may be null)
  /// interrupts referencing (the axis is halted, std::runtime_error). Throws on failure.
  virtual void prepare(bool /*reference*/, const std::atomic<int>* /*stop*/ = nullptr) {}
  /// What is connected (identification, axes, stages, limits, servo and reference state),
  /// read without moving anything: `ipamacs hw-info`.
  virtual std::string describe() { return std::string(name()) + "\n"; }
  /// What was found and corrected on connecting, for the user (e.g. an error code a
  /// controller kept from an earlier session, read and cleared); empty normally.
  virtual std::vector<std::string> notices() const { return {}; }
};

}  // namespace ipamacs::hw
