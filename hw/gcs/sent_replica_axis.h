#pragma once
// An axis as the host sees it behind a GCS controller: the motion is the inner axis', but
// velocity_mm_s() and profile_position_mm() are the host's replica of the profile it sent
// (ProfileReplica), each command acting when sent — what GcsAxis reports, since GCS has no
// query for the profile's current velocity (gcs_axis.h). profile_is_sent_replica() is true.
//
// Why: a twin whose stages are a model of a card that *can* be read (the simulated rig) gives
// its host the profile's true state, which lags the commands by the command path's latency L;
// the host of the same stages behind GCS controllers reads the replica, which does not lag.
// With L unknown to the host the two hosts then correct velocities from different v_act, and
// the runs differ by ~v·L in the approach (12 µm on the published twin with a 96 mm/s² force-mode
// profile): a difference of the host's knowledge, not of the plant. `ipamacs validate` runs
// the twin's axes behind this wherever the measured rig's axes are such replicas
// (tuning/task.h, predict_logged_run), so the twin predicts what that host does.
//
// The replica follows the commands as GcsAxis sends them, without its dead-man horizon (the
// inner axis moves; the far target only needs to stay beyond the braking distance, so it is
// the travel limit here, as GcsAxis's deadman_s = 0):
//   move_to(p, v, a, d)        MOV p at VEL v, ACC a, DEC d;
//   set_velocity(v ≠ 0, a, d)  MOV to the travel limit in v's direction at |v|;
//   set_velocity(0, a, d)      MOV to the stopping point p̂ + v̂·|v̂|/(2d) at |v̂| (nothing if at
//                              rest or already stopping);
//   stop(d)                    the same stopping point, at the default acceleration.
// position_mm() reads the inner axis, keeps the following error (replica − reading) and
// re-anchors a replica at rest to the reading, as GcsAxis does. Times come from `clock`.
// Not thread-safe (one control loop). Never throws beyond what the inner axis throws.
//
//   hw::SimRig sim(rig);  hw::RigHandles h = sim.handles();
//   hw::SentReplicaAxis z(*h.axes[2], *h.clock);  h.axes[2] = &z;
// or, for the axes a rig file puts on GCS controllers (hw/rig/hardware_config.h,
// sent_replica_axes()):
//   hw::SentReplicaView view(sim.handles(), {true, true, true});  // view.handles()

#include <array>
#include <optional>

#include "hw/forwarding_axis.h"
#include "hw/gcs/profile_replica.h"

namespace ipamacs::hw {

class SentReplicaAxis final : public ForwardingAxis {
 public:
  /// The replica at rest at the inner axis' position now.
  SentReplicaAxis(MotionAxis& inner, Clock& clock);

  void move_to(double target_mm, double v, double a, double d) override;
  void set_velocity(double v, double a, double d) override;
  void stop(double d) override;
  double position_mm() const override;
  double velocity_mm_s() const override;
  double profile_position_mm() const override;
  double following_error_mm() const override { return following_error_mm_; }
  bool profile_is_sent_replica() const override { return true; }

 private:
  // MOV to where the replica stops when it ramps down at d now (at rest: nothing).
  void replica_stop(double t, double a, double d);

  Clock& clock_;
  bool stopping_ = false;  // the last replica move was a stop
  mutable ProfileReplica replica_;
  mutable double following_error_mm_ = 0.0;
};

/// X, Y, Z: true where the axis of `handles` is such a replica (profile_is_sent_replica(),
/// a GCS axis): the view a twin of that rig gives its host (SentReplicaView). A rig file's
/// hardware sections say the same without connecting (hw/rig/hardware_config.h).
std::array<bool, 3> sent_replica_axes(const RigHandles& handles);

/// A rig's handles with the axes flagged in `which` behind a SentReplicaAxis each (owned
/// here), the others and the rest of the handles as they are: what the control program gets
/// when its host sees those axes as GCS axes. Not copyable or movable (the handles point into
/// it).
class SentReplicaView {
 public:
  SentReplicaView(const RigHandles& handles, const std::array<bool, 3>& which);
  SentReplicaView(const SentReplicaView&) = delete;
  SentReplicaView& operator=(const SentReplicaView&) = delete;
  const RigHandles& handles() const { return handles_; }

 private:
  std::array<std::optional<SentReplicaAxis>, 3> axes_;
  RigHandles handles_;
};

}  // namespace ipamacs::hw
