#pragma once
// Contact environments under the force-sensor tip (docs/model.md#force-sensor,
// docs/model.md#environments).
//
// Frames and signs. Positions are in the stage frame [mm]: the tip sits at
// (x_stage + w_x, y_stage, z_stage + w_z) where w are the beam deflections of the
// lateral (X) and normal (Z) channels. +Z is up; the environments lie below the tip,
// so pressing down onto a surface pushes the tip up. Forces are those the
// environment exerts ON the tip, along +axis [mN]: pressing gives F_z > 0, adhesion
// (pulling on the tip downwards while Z retracts upwards) gives F_z < 0.
//
// Each servo cycle the sensor asks the environment for its contact law over the
// next interval, linear in the tip position q of each channel:
//
//   F(q, q̇) = constant_mn + stiffness_mn_per_mm·(rest_mm − q) − damping·q̇     (in contact)
//   F = constant_mn                                                          (stiffness = 0)
//
// and integrates the beam with that law held (exactly, so a stiff contact is
// stable). The docs/model.md#force-sensor dead-zone law F = k_F·(d − dist₊) is the limit of a rigid
// contact (stiffness ≫ k_F): the beam then deflects by the imposed displacement.
// Environments may keep state (weight picked up, contact time of a pad); update()
// advances it with the actual tip motion after each interval.
//
// The kinds (k_c = contact_stiffness, c = contact_damping, v_f = friction_velocity,
// F_n = max(TipState::normal_force_mn, 0), fric(µ, L) = Coulomb friction on the X
// channel: the constant −µ·L·sign(vx) while sliding (|vx| ≥ v_f), and while sticking
// (|vx| < v_f) a damping µ·L/v_f instead, which the sensor integrates implicitly so the
// tip sticks rather than chattering):
//  - kFree: no contact on either channel.
//  - kPlane: surface z_s(x) = z₀ + x·tan α. In contact while z ≤ z_s(x): Z law k_c, rest
//    z_s(x), damping c; X constant −F_n·tan α + fric(µ, F_n) (the normal reaction's lateral
//    component plus Coulomb friction). The tilt's second-order effects (vertical
//    penetration vs normal, cos α = 0.996 at 5°; friction's Z component, µ·sin α) are
//    neglected.
//  - kWeight: a wire of pick-up height h_p, stiffness k_c and damping c, with mass m on a
//    rod. Slack below h_p; taut above it, pulling down with k_c·(h_p − z) while the rod
//    still bears the rest; at z ≥ h_p + m·g/k_c the weight lifts off and the tip carries
//    it: Z constant −m·g, added mass m. The force is continuous in z; only the carried
//    mass has a 1 µm hysteresis (the weight sets down below h_p + m·g/k_c − 1 µm). The
//    swinging after pick-up is the beam ringing with the added mass (no pendulum term).
//  - kProbe: as kPlane at probe_z with α = 0, µ = 0 (frictionless, rigid).
//  - kPad: surface at z_p, stiffness k_p, damping c. Contact starts when z ≤ z_p; the
//    pad then stays attached (Z law k_p, rest z_p, so above z_p the force is adhesive,
//    < 0) until the tension k_p·(z − z_p) exceeds the adhesion capacity
//      A = a·L_peak·(1 − exp(−t_c/τ)) / (1 + max(vz, 0)/v_ref),
//    t_c the attached time, L_peak the peak elastic load k_p·(z_p − z); it then detaches
//    (t_c, L_peak reset; no force until z ≤ z_p again). X while attached:
//    fric(µ_pad, F_n + A).
//
//   auto env = make_environment(EnvironmentParams{});   // free
//   ContactLaw law = env->contact_law(tip);

#include <memory>
#include <string>

namespace ipamacs::model {

/// Tip kinematics in the stage frame.
struct TipState {
  double time_s = 0.0;
  double x_mm = 0.0, y_mm = 0.0, z_mm = 0.0;
  double vx_mm_s = 0.0, vy_mm_s = 0.0, vz_mm_s = 0.0;
  /// F_z on the tip over the last interval, sign as above (pressing > 0); friction laws
  /// use max(F_z, 0).
  double normal_force_mn = 0.0;
};

/// Linear law for one channel over one interval (see header comment).
struct ChannelLaw {
  double constant_mn = 0.0;
  double stiffness_mn_per_mm = 0.0;  ///< 0: no contact on this channel
  double rest_mm = 0.0;              ///< tip coordinate where the contact force is zero
  double damping_mn_s_per_mm = 0.0;
  double added_mass_kg = 0.0;  ///< mass the tip carries (a picked-up weight)
};

struct ContactLaw {
  ChannelLaw x;  ///< lateral
  ChannelLaw z;  ///< normal
};

enum class EnvironmentKind { kFree, kPlane, kWeight, kProbe, kPad };

/// Parameters of every kind (only the chosen kind's are used); units in names.
struct EnvironmentParams {
  EnvironmentKind kind = EnvironmentKind::kFree;
  // plane / wedge: z(x) = z0 + x·tan(α)
  double surface_z0_mm = -1.0;
  double wedge_angle_deg = 5.0;
  double friction_coefficient = 0.1;           ///< lateral = µ·normal (Teflon + grease)
  /// Static friction µ_s ≥ µ (stick–slip): a sticking tip holds up to µ_s·normal.
  double static_friction_coefficient = 0.1;
  double contact_stiffness_mn_per_mm = 500.0;  ///< "rigid": ≫ k_F (≈ 3–9 mN/mm); also probe, wire
  double contact_damping_mn_s_per_mm = 0.5;  ///< also probe, wire and pad
  double friction_velocity_mm_s = 1e-3;      ///< regularisation of sign(v) in friction
  // calibration weight on a wire
  double weight_mass_mg = 100.0;
  double weight_pickup_z_mm = 0.5;  ///< tip height at which the wire tightens
  double gravity_m_s2 = 9.81;
  double weight_wire_length_mm = 60.0;  ///< pendulum length: swing at √(g/L)/2π ≈ 2 Hz
  double weight_swing_rad = 0.05;       ///< swing amplitude right after lift-off (0: none)
  double weight_swing_decay_s = 1.0;    ///< e-folding time of the swing (dies out in ~3 s)
  // rigid probe at the plate/beam junction (spring-constant calibration)
  double probe_z_mm = -1.0;
  // insect pad (simple): adhesion and friction grow with contact time and load
  double pad_z_mm = -1.0;
  double pad_stiffness_mn_per_mm = 50.0;
  double pad_adhesion_per_load = 0.5;          ///< adhesion capacity per mN of peak load
  double pad_adhesion_time_constant_s = 10.0;  ///< growth with contact time
  double pad_friction_coefficient = 1.0;       ///< lateral = µ·(load + adhesion capacity)
  double pad_reference_velocity_mm_s = 0.5;    ///< adhesion falls with pull-off velocity
  /// [contact_layer]: a compliant layer (needle, epoxy sphere, tape, grease) in series with the
  /// surface's own contact_stiffness/damping.
  struct Layer {
    bool enabled = false;
    double stiffness_mn_per_mm = 50.0;
    double damping_mn_s_per_mm = 0.0;
  } layer;

  /// Checks the fields the chosen kind uses (finite; stiffnesses, τ, v_f, v_ref, m, g > 0;
  /// µ, damping, a ≥ 0; |α| < 45°). Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class Environment {
 public:
  virtual ~Environment() = default;
  /// The law the tip sees over the next interval, given its state now.
  virtual ContactLaw contact_law(const TipState& tip) const = 0;
  /// Advances internal state with the tip's state at the end of an interval of dt_s.
  /// Neither contact_law() nor update() throws or allocates.
  virtual void update(const TipState& /*tip*/, double /*dt_s*/) {}
  virtual EnvironmentKind kind() const = 0;
};

/// Throws std::invalid_argument on invalid parameters.
std::unique_ptr<Environment> make_environment(const EnvironmentParams& params);

/// "free", "plane", "wedge", "weight", "probe", "pad" → kind. "plane" and "wedge" are
/// both kPlane (the angle is a parameter; a caller that means a flat plane sets it to
/// 0). Throws std::invalid_argument naming the accepted names.
EnvironmentKind parse_environment_kind(const std::string& name);
const char* environment_kind_name(EnvironmentKind kind);

}  // namespace ipamacs::model
