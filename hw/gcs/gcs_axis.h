#pragma once
// One stage axis behind a PI GCS controller, as a hw::MotionAxis (the control program's view
// of a stage). Commands used: SVO (servo), FRF / FNL / FPL (referencing), VEL / ACC / DEC /
// MOV (moves), POS? (position), ONT? (on target), HLT (stop), TMN? / TMX? (travel), SAI? and
// CST? (axis and stage check), ACC? (the default acceleration).
//
// Nothing moves implicitly. The constructor only reads (SAI?, CST?, TMN?, TMX?, ACC?, POS?);
// servo_on() and reference() are explicit calls of the caller, and the destructor sends
// nothing (stopping is the caller's, i.e. the safety layer's, decision).
//
// ---- Velocity contouring over GCS --------------------------------------------------------
// The control program commands a signed velocity every period (set_velocity). A GCS DC-servo
// controller has no velocity mode in its common command set, so it is realised the way
// users drive these controllers: a far target at the commanded speed.
//   v ≠ 0:  "VEL <axis> |v|" then "MOV <axis> <far target in v's direction>" (plus ACC/DEC
//           when a, d changed), re-sent when the formatted |v|, the direction or a, d change,
//           or when the stage has used up half of the dead-man horizon (below). The far
//           target is |v|·deadman_s + v²/(2d) ahead of the profile (0.25 s by default),
//           clipped to the travel limit; deadman_s = 0 puts it at the travel limit. The controller
//           ramps from its current speed to |v| at ACC (speeding up) or DEC (slowing down) and
//           holds it — docs/control_laws.md#velocity-correction's type-II assumption. |v| below
//           1e-6 mm/s (VEL's printed resolution) counts as v = 0.
//   v = 0:  MOV to the stopping point p̂ + v̂·|v̂|/(2d) of the replica's state (below) with
//           VEL = |v̂|: a pure ramp-down at d, as velocity contouring to 0 does. Not HLT: HLT
//           sets error 10 (PI_CNTR_STOP) on the controller, and its deceleration is the
//           controller's, not the commanded d.
// Consequences for velocity correction (docs/control_laws.md#velocity-correction):
//   - Near the travel limit the stage does not keep v: within v²/(2d) of the limit the
//     controller brakes by itself to stop at it. The control program's own limit clipping
//     brakes earlier at the same rate, so in practice the far target is never reached.
//   - v_act, the "current velocity" the correction starts from, must be the controller's
//     profile velocity. GCS has no query for it (VEL? returns the velocity *setting*), so
//     velocity_mm_s() returns a replica of the profile (ProfileReplica): the same trapezoid
//     run from the VEL/ACC/DEC/MOV the host sent, each taking effect half way through its
//     exchange (synchronous commands), or at its write time plus half the running POS?
//     round trip (set_velocity's deferred write). Why not differences of POS?: those are the actual
//     (not the profile's) velocity averaged over the last period, late by T/2 while ramping
//     — an error of a·T/2, 2 mm/s at a = 200 mm/s² and T = 20 ms, larger than the correction
//     itself — plus encoder quantisation and the servo's following error. The replica's
//     error is a times the timing error of the command (tens of µs on loopback TCP: ~0.01
//     mm/s; about 1.5 ms at 115200 baud). measured_velocity_mm_s() gives the POS?
//     difference for cross-checks.
//     (hw/gcs/sent_replica_axis.h gives a simulated axis this same view, for a twin whose
//     host must know what this host knows: `ipamacs validate`.)
//   - The replica is wrong if the controller changes the motion by itself (limit switch,
//     servo switched off on a following error, another client); position_mm() re-anchors it
//     to the measured position whenever the replica is at rest.
//   - Each new velocity acts one transmission later than on the in-process card (≈ half a
//     round trip), which shortens the first frame by that much.
//   - Dead-man: if the link is lost (or the host stops sending) during contouring, the
//     controller runs on to the far target and stops there by itself: at most
//     |v|·deadman_s + v²/(2d) beyond where it was (0.5 mm at 2 mm/s; the tests measure it).
//     With deadman_s = 0 it would run to the travel limit. Whoever catches the
//     TransportError must still assume the stage may be moving for up to that long.
//   - The horizon costs one extra "MOV" line every deadman_s/2 of steady contouring; it
//     does not change the profile as long as the updates arrive (the target stays beyond
//     the braking distance, so the controller never starts to brake on its own).
//
// ---- Per-period cost ---------------------------------------------------------------------
// position_mm(): one query (POS?), one round trip, measured (position_round_trips()).
// set_velocity(): one write ("VEL…\nMOV…\nERR?\n"), no wait; its ERR? answer is collected by
// the next exchange, which throws GcsError if the controller refused (so a refusal surfaces
// one period late; set GcsAxisOptions::deferred_error_check = false to wait instead).
// velocity_mm_s(), travel_limits(), max_velocity_mm_s(), acceleration_mm_s2(): no I/O.
// These paths allocate nothing; errors throw (TransportError, GcsError, GcsProtocolError).
// Not thread-safe; several axes may share one GcsClient (one controller) in one thread.
//
//   auto gcs = GcsClient::open("192.168.0.5:50000");
//   GcsAxisOptions o;  o.axis_id = "1";  o.stage_name = "M-111.1DG";
//   GcsAxis x(gcs, o);  x.servo_on();  x.reference();  x.move_to(1.0, 2.0, 200.0, 200.0);

#include <array>
#include <atomic>
#include <memory>
#include <string>

#include "hw/gcs/gcs_client.h"
#include "hw/gcs/profile_replica.h"
#include "hw/interfaces.h"

namespace ipamacs::hw {

/// How reference() finds the reference point: FRF (reference switch), FNL / FPL (negative /
/// positive limit switch).
enum class ReferenceMethod { kReferenceSwitch, kNegativeLimit, kPositiveLimit };

/// "frf", "fnl", "fpl" (any case) → method; throws std::invalid_argument otherwise.
ReferenceMethod parse_reference_method(const std::string& name);
/// "FRF", "FNL" or "FPL".
const char* reference_command(ReferenceMethod method);

struct GcsAxisOptions {
  std::string axis_id = "1";  ///< the controller's axis identifier (SAI?)
  /// Expected stage name; if set, CST? must return it (a wrongly configured controller is
  /// refused before anything moves). Empty: not checked.
  std::string stage_name;
  ReferenceMethod reference_method = ReferenceMethod::kReferenceSwitch;
  /// The stage's rated maximum [mm/s] (rig file); faster commands throw before sending.
  double max_velocity_mm_s = 15.0;
  /// Default profile acceleration [mm/s²]; 0: the controller's ACC? at construction.
  double acceleration_mm_s2 = 0.0;
  /// The profile acceleration of commands serving position formulas and force feedback
  /// [mm/s²] (the rig file's [stage] formula_/force_acceleration_mm_s2, as on the simulated rig
  /// and analog axes; ACC/DEC are sent with each such command); 0: acceleration_mm_s2.
  double formula_acceleration_mm_s2 = 0.0;
  double force_acceleration_mm_s2 = 0.0;
  double reference_timeout_s = 60.0;  ///< reference() gives up (and halts) after this
  /// Dead-man horizon of velocity contouring [s]: the far target is placed
  /// |v|·deadman_s + v²/(2d) ahead of the profile (within the travel limits) and pushed on
  /// as the stage approaches it, so if the host stops sending (lost link, hung process) the
  /// controller brakes to a stop within that distance by itself. 0: the far target is the
  /// travel limit (no dead-man).
  double deadman_s = 0.25;
  /// set_velocity()'s ERR? is read with the next exchange instead of waited for.
  bool deferred_error_check = true;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class GcsAxis final : public MotionAxis {
 public:
  /// Checks the axis (SAI?) and stage (CST?), reads travel (TMN?, TMX?), default
  /// acceleration (ACC?) and position (POS?). Throws std::invalid_argument for bad options or
  /// an axis/stage the controller does not have, or the client's errors.
  GcsAxis(std::shared_ptr<GcsClient> client, GcsAxisOptions options);

  // hw::MotionAxis. Arguments are validated like the simulated stage's (std::invalid_argument:
  // non-positive or too high velocity, non-positive a or d, non-finite values).
  void move_to(double target_mm, double v_mm_s, double a_mm_s2, double d_mm_s2) override;
  void set_velocity(double v_mm_s, double a_mm_s2, double d_mm_s2) override;
  /// DEC d, then HLT (error 10, PI_CNTR_STOP, which HLT always sets, is expected).
  void stop(double d_mm_s2) override;
  double position_mm() const override;
  /// The replica of the controller's profile velocity (see above).
  double velocity_mm_s() const override;
  /// The replica lets each command act when sent (hw/interfaces.h).
  static constexpr bool kProfileIsSentReplica = true;
  bool profile_is_sent_replica() const override { return kProfileIsSentReplica; }
  TravelLimits travel_limits() const override { return limits_; }
  double max_velocity_mm_s() const override { return options_.max_velocity_mm_s; }
  double acceleration_mm_s2() const override { return acceleration_mm_s2_; }
  double mode_acceleration_mm_s2(MotionMode mode) const override {
    const double a = mode == MotionMode::kFormula ? options_.formula_acceleration_mm_s2
                     : mode == MotionMode::kForce ? options_.force_acceleration_mm_s2
                                                  : 0.0;
    return a > 0.0 ? a : acceleration_mm_s2_;
  }
  /// The replica's profile position − POS? at the last position_mm() (GCS has no query for
  /// the controller's commanded position): the following error to within the replica's
  /// timing error times the speed (≈ 1 µm at 15 mm/s over loopback TCP).
  double following_error_mm() const override { return following_error_mm_; }
  /// The replica's profile position now (GCS has no query for it; see above for its
  /// accuracy: the command timing error times the speed).
  double profile_position_mm() const override;

  // GCS-specific; each is one synchronous exchange.
  void servo_on();
  void servo_off();
  bool servo_enabled() const;  ///< SVO?
  bool referenced() const;     ///< FRF?
  bool on_target() const;      ///< ONT?
  /// Starts the configured referencing move and waits (FRF? every 20 ms) until the axis
  /// reports referenced. On timeout: HLT and std::runtime_error.
  /// `stop` (may be null): polled while waiting; when it becomes non-zero the axis is halted
  /// and std::runtime_error thrown ("referencing interrupted").
  void reference(const std::atomic<int>* stop = nullptr);
  /// Re-reads TMN?/TMX? (after the controller's limits were changed).
  void refresh_limits();
  /// (p₁ − p₀)/(t₁ − t₀) of the last two position_mm() readings [mm/s]; 0 before two.
  double measured_velocity_mm_s() const;
  /// Round trips of position_mm()'s POS?.
  const RoundTripStats& position_round_trips() const { return pos_stats_; }
  /// Collects a deferred ERR? now (throws GcsError if set_velocity() was refused).
  void flush() { client_->flush(); }
  const std::string& axis_id() const { return options_.axis_id; }
  GcsClient& client() { return *client_; }

 private:
  using Text = std::array<char, 32>;
  void format_query(Text& out, const char* command) const;
  // Appends "<CMD> <axis> <value>" to batch if `value` formats differently from `last`.
  void append_if_changed(std::string_view cmd, double value, Text& last, bool force);
  void append(std::string_view cmd, double value);
  double now_s() const;
  double effect_time(double t_write) const { return t_write + 0.5 * rtt_estimate_s_; }
  // After any error of the client the controller's state is not what was sent: forget it.
  void check_caches();

  std::shared_ptr<GcsClient> client_;
  GcsAxisOptions options_;
  TravelLimits limits_;
  double acceleration_mm_s2_ = 0.0;
  Text pos_query_{}, ont_query_{}, svo_query_{}, frf_query_{};
  // What the controller was last sent (formatted), so unchanged values are not re-sent.
  Text vel_sent_{}, acc_sent_{}, dec_sent_{};
  long errors_seen_ = 0;     // client errors when the caches below were last valid
  bool contouring_ = false;  // the last MOV was set_velocity's far target
  bool stopping_ = false;    // the last MOV was set_velocity(0)'s stopping point
  double contouring_target_ = 0.0;
  std::array<char, GcsClient::kMaxLine> batch_{};
  std::size_t batch_len_ = 0;
  // Mutable: the MotionAxis reads are const but query the controller and track its profile.
  mutable ProfileReplica replica_;
  mutable RoundTripStats pos_stats_;
  mutable double rtt_estimate_s_ = 0.0;
  mutable double last_pos_mm_[2] = {0.0, 0.0};
  mutable double last_pos_t_s_[2] = {0.0, 0.0};
  mutable int pos_readings_ = 0;
  mutable double following_error_mm_ = 0.0;
};

}  // namespace ipamacs::hw
