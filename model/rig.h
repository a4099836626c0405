#pragma once
// The whole simulated rig (docs/model.md#rig, docs/model.md#rig-model): X, Y, Z stages stacked
// left-handed (each the foundation's Stage), the 2-D force transducer on the Z carriage, one
// contact environment, the DAQ sampling clock and the camera trigger.
//
// Frame: the stage positions themselves (X at the bottom carries Y, which carries Z;
// a positive command moves the tip along +axis; +Z is up, so with +X and +Y the axes
// form a left-handed triad as on the published rig). The tip sits at the carriage
// positions plus the beam deflections; environments are placed in this frame.
//
// Time advances in servo cycles. Per cycle [t₀, t₁]: due motion commands are
// applied; the beam forces of t₀ load the X and Z drives (the contact force acts
// back on the stage that pushes); the three stages step; the environment's contact
// law at t₀ is held while the beams are advanced over the cycle, split at the DAQ
// sample instants (carriage motion interpolated linearly inside the cycle); samples
// and camera trigger edges that fall in (t₀, t₁] are buffered for read-out.
//
// Command path (docs/model.md#command-path, model/command_path.h): a motion command issued at t
// acts at the first servo-cycle start at or after t + latency + jitter (RigParams::command_path;
// 0, 0: the cycle that starts now, i.e. at once), in issue order; two commands to one axis
// acting at the same cycle start leave only the later. The camera's motion lag is the same
// path's hold: the published rig started the trigger ~32 ms before the stages moved, modelled
// causally as a hold on the *start* of motion — commands to an axis that was at rest when the
// trigger started (commanded velocity 0, profile complete, no motion command in flight),
// issued within CameraParams::motion_lag_s after it, act no earlier than the end of that lag,
// so the first frames precede the motion by the lag (0 removes it). An axis already under way
// at the trigger start (a command issued just before it, as --trigger-with-motion does) is
// exempt: the lag is one of starting, and holding the commands of a moving stage would freeze
// its velocity for the whole lag. Latency and jitter apply to every command, held or not.
//
// Forces (read-outs and ground truth) follow the sensor's convention: the force the
// sensor exerts on the object along +axis, so pressing onto a surface below is
// negative and a carried weight positive (model/force_sensor.h).
//
// Deterministic: the same parameters and seed give bit-identical results.
//
//   Rig rig(load_rig_params("data/rig/reference.toml"));
//   rig.move_to(Axis::kZ, -1.0, 0.5, 100, 100);
//   rig.advance_to(2.0);
//   ForceSample buf[4096];  std::size_t n = rig.read_samples(buf, 4096);

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/axis.h"
#include "model/command_path.h"
#include "model/environment.h"
#include "model/force_sensor.h"
#include "model/ring_buffer.h"
#include "model/stage.h"

namespace ipamacs::model {

struct CameraParams {
  /// Trigger start → stages act on commands issued with it: the command path's hold (above).
  double motion_lag_s = 0.032;
  void validate() const;
};

struct RigParams {
  std::array<StageParams, 3> stages;  ///< X, Y, Z
  ForceSensorParams sensor;
  EnvironmentParams environment;
  CameraParams camera;
  /// [command_path]: host → card latency and jitter (cycle_s and seed are the rig's own: the
  /// servo cycle, and a stream derived from `seed`; the values here are not read).
  CommandPathParams command_path;
  std::uint64_t seed = 1;
  std::string backend = "sim";          ///< [rig] backend: which implementation drives the rig
  std::size_t sample_buffer = 1 << 16;  ///< DAQ samples kept until read
  std::size_t edge_buffer = 1 << 16;    ///< trigger edges kept until read
  /// Throws std::invalid_argument naming the bad part.
  void validate() const;
};

/// Reference rig: default stages, reference sensor, free environment.
RigParams default_rig_params();

class Rig {
 public:
  explicit Rig(const RigParams& params);
  ~Rig();

  // Motion card (see the camera note above for the lag after a trigger start).
  void move_to(Axis axis, double target_mm, double v_mm_s, double a_mm_s2, double d_mm_s2);
  void set_velocity(Axis axis, double v_mm_s, double a_mm_s2, double d_mm_s2);
  void stop(Axis axis, double d_mm_s2);
  void abrupt_stop(Axis axis);
  // Camera trigger: pulses at rate_hz for duration_s from now (rate 0: none).
  void start_trigger(double rate_hz, double duration_s);
  void stop_trigger();

  /// Steps servo cycles until time_s() ≥ t_s.
  void advance_to(double t_s);
  double time_s() const { return stages_[0]->time_s(); }
  double servo_cycle_s() const { return cycle_s_; }

  // What a hardware rig offers.
  const Stage& stage(Axis axis) const { return *stages_[static_cast<int>(axis)]; }
  /// Moves up to `max` buffered DAQ samples (oldest first) into `out`; returns count. Only
  /// samples the host can have: taken at t ≤ time_s() − ForceSensorParams::host_latency_s
  /// (docs/model.md#host-latency); they keep their true time stamps, and the later ones stay
  /// buffered (the dropped count is that of one FIFO holding both).
  std::size_t read_samples(ForceSample* out, std::size_t max);
  /// Moves up to `max` buffered trigger-edge times [s] into `out`; returns count.
  std::size_t read_trigger_edges(double* out, std::size_t max);
  /// Samples and edges lost because the buffers were full.
  std::size_t dropped_samples() const { return samples_.dropped(); }
  std::size_t dropped_edges() const { return edges_.dropped(); }

  // Ground truth.
  double true_force_x_mn() const;
  double true_force_z_mn() const;
  TipState tip() const;
  const ForceSensor& sensor() const { return *sensor_; }
  const Environment& environment() const { return *environment_; }
  const RigParams& params() const { return params_; }

 private:
  struct Command {
    double apply_at_s;
    int axis;
    int kind;  // 0 move, 1 velocity, 2 stop, 3 abrupt stop
    double a, b, c, d;
  };
  void issue(const Command& c);
  void apply(const Command& c);
  void cycle();
  double y_stage_mm() const;

  RigParams params_;
  CommandPath command_path_;  // when an issued command acts (latency, jitter, camera hold)
  double cycle_s_;
  std::array<std::unique_ptr<Stage>, 3> stages_;
  std::unique_ptr<ForceSensor> sensor_;
  std::unique_ptr<Environment> environment_;
  std::vector<Command> pending_;             // issued, not yet acting; applied at their cycle start
  std::array<bool, 3> lag_exempt_{};         // under way at the last trigger start: not held back
  double carriage_velocity_[3] = {0, 0, 0};  // over the last cycle [mm/s]
  // Trigger schedule
  double trigger_start_s_ = 0.0, trigger_end_s_ = -1.0, trigger_period_s_ = 0.0;
  std::int64_t next_edge_ = 0;
  // DAQ clock: sample n at n / rate
  std::int64_t next_sample_ = 1;
  RingBuffer<ForceSample> samples_;
  RingBuffer<double> edges_;
};

}  // namespace ipamacs::model
