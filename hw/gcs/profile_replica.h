#pragma once
// The host's replica of a motion controller's point-to-point profile, in continuous time.
// GCS has no query for the profile's *current* velocity (VEL? returns the velocity setting),
// yet velocity correction (docs/control_laws.md#velocity-correction) needs the velocity the
// controller's profile is at when a new command arrives. The host sent every VEL/ACC/DEC/MOV
// itself, so it can run the same profile: this class (see gcs_axis.h for why it beats
// differentiating POS?).
//
// Profile (the trapezoid every GCS DC-servo controller runs for MOV), with r = target − p,
// s = sign(r), w = s·v the speed towards the target, R = |r|:
//   w < 0 (moving away)          slow down at d, then turn;
//   w²/(2d) ≥ R (time to brake)  brake at w²/(2R) (= d on schedule) and land on the target;
//   w > v_max                    slow down at d to v_max;
//   w < v_max                    speed up at a until v_max or the braking point;
//   otherwise                    cruise at v_max to the braking point.
// Each phase has constant acceleration, so advance() is exact (phase by phase, no time
// step). State: time [s], position [mm], velocity [mm/s]; a, d [mm/s²] > 0, v_max > 0.
// Allocation-free and never throws after construction; bad move() arguments throw
// std::invalid_argument and leave the state unchanged.
//
//   ProfileReplica p(0.0, 0.0);
//   p.move(0.0, 1.0, 2.0, 100.0, 100.0);   p.advance(0.5);   // p.velocity_mm_s() == 2

namespace ipamacs::hw {

class ProfileReplica {
 public:
  /// At rest at `position_mm` at time t_s.
  explicit ProfileReplica(double t_s = 0.0, double position_mm = 0.0);
  /// At rest at `position_mm` from t_s on (after a measured position, or a halt).
  void reset(double t_s, double position_mm);
  /// New target from the state at t_s (the replica is advanced to t_s first).
  void move(double t_s, double target_mm, double v_max_mm_s, double a_mm_s2, double d_mm_s2);
  /// Advances to t_s; earlier times are ignored.
  void advance(double t_s);

  double time_s() const { return t_; }
  double position_mm() const { return p_; }
  double velocity_mm_s() const { return v_; }
  double target_mm() const { return target_; }
  /// At the target with v = 0 (exactly 0.0: the profile has ended).
  bool at_rest() const { return rest_; }

 private:
  double t_, p_, v_ = 0.0, target_;
  double v_max_ = 1.0, a_ = 1.0, d_ = 1.0;
  bool rest_ = true;
};

}  // namespace ipamacs::hw
