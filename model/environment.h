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
// F_n = max(TipState::normal_force_mn, 0), fric(µ_s, µ, L) = Coulomb friction with stiction on
// the X channel (docs/model.md#stick-slip): while sliding (|vx| ≥ v_f) the constant
// −µ·L·sign(vx); while sticking (|vx| < v_f) a damping µ_s·L/v_f instead, which the sensor
// integrates implicitly so the tip sticks rather than chattering. A sticking tip therefore
// holds up to µ_s·L (the damper's force at v_f) and breaks loose into sliding at µ·L; it
// re-sticks when |vx| falls below v_f again. The stuck/sliding state is the velocity band of the
// interval's start (no hysteresis beyond it); with µ_s = µ this is the regularised Coulomb
// law, bit for bit):
//  - kFree: no contact on either channel.
//  - kPlane: surface z_s(x) = z₀ + x·tan α. In contact while z ≤ z_s(x): Z law k_c, rest
//    z_s(x), damping c; X constant −F_n·tan α + fric(µ_s, µ, F_n) (the normal reaction's
//    lateral component plus friction). The tilt's second-order effects (vertical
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
//    fric(µ_pad, µ_pad, F_n + A) (no separate static coefficient).
//
// Contact layer (docs/model.md#contact-layer; [contact_layer], off unless enabled): a compliant
// layer on the tip (needle, epoxy sphere, tape, grease) of stiffness k_l and damping c_l, in
// series with the surface's own Kelvin–Voigt contact (k_s, c_s) = (k_c, c) of kPlane and kProbe,
// (k_p, c) of kPad. The penetration d = rest − q splits into the surface's indentation d_s and
// the layer's compression d_l, both carrying the one force
//
//   d = d_s + d_l,    F = k_s·d_s + c_s·ḋ_s = k_l·d_l + c_l·ḋ_l,
//
// so the layer's compression d_l (state, ContactLayer) obeys
//
//   τ·ḋ_l = (k_s·d + c_s·ḋ)/K − d_l,    K = k_s + k_l,  C = c_s + c_l,  τ = C/K,
//
// and F is not a function of the tip's position and velocity alone (a Maxwell-like element: the
// force relaxes with τ after a step in d). Statically F = k_s·k_l/K · d (the series spring);
// with c_s = c_l = 0 the law is exactly that spring and d_l = k_s·d/K. ContactLayer gives the
// interval's law (linear in q, so the sensor still integrates it exactly; the coefficients are
// the interval mean of the exact solution for d(t) linear over the interval) and advances d_l
// exactly in update(). Out of contact the layer relaxes freely, d_l·e^{−t·k_l/c_l}. The layer
// acts along the normal (Z) only (no shear compliance: friction and the wedge's normal reaction
// use the measured normal force as before); it applies to kPlane, kProbe and kPad — whatever the
// tip touches (for the probe, under the plate/beam junction, whatever compliance that contact
// has: a rig whose probe meets the bare plate leaves it off) — and not to kWeight (the wire
// hooks onto the beam; its stiffness is k_c). A rigid surface under a soft coating is told apart
// from a soft surface of the same static stiffness because the layer (i) goes wherever the tip
// goes (the same k_l on the wedge, probe and pad), and (ii) relaxes with τ = (c_s + c_l)/(k_s +
// k_l) and has the dynamic stiffness Z_s·Z_l/(Z_s + Z_l), Z = k + iω·c: its storage stiffness
// rises from k_s·k_l/K to (k_s·c_l² + k_l·c_s²)/C² above 1/τ, where a soft Kelvin–Voigt
// surface's stays k_c (it only adds damping).
//
//   auto env = make_environment(EnvironmentParams{}, /*interval_s=*/409.6e-6);   // free
//   ContactLaw law = env->contact_law(tip);   /* integrate the beam */   env->update(tip1, h);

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
  double friction_coefficient = 0.1;  ///< lateral = µ·normal (Teflon + grease)
  /// Static friction µ_s ≥ µ (stick–slip): a sticking tip holds up to µ_s·normal.
  /// 0: µ (no stiction), so a file that raises µ alone stays valid. Read through
  /// static_friction().
  double static_friction_coefficient = 0.0;
  double static_friction() const {
    return static_friction_coefficient > 0.0 ? static_friction_coefficient : friction_coefficient;
  }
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
  /// surface's own contact (contact_stiffness/damping; pad_stiffness and contact_damping on the
  /// pad), on kPlane, kProbe and kPad (see the header comment).
  struct Layer {
    bool enabled = false;
    double stiffness_mn_per_mm = 50.0;  ///< k_l > 0
    double damping_mn_s_per_mm = 0.0;   ///< c_l ≥ 0
  } layer;

  /// Checks the fields the chosen kind uses (finite; stiffnesses, τ, v_f, v_ref, m, g > 0;
  /// µ, damping, a ≥ 0; µ_s ≥ µ; |α| < 45°; the layer's k_l > 0, c_l ≥ 0 when enabled). Throws
  /// std::invalid_argument naming the bad field.
  void validate() const;
};

/// A surface's own contact or a layer: a spring and a damper in parallel.
struct KelvinVoigt {
  double stiffness_mn_per_mm = 0.0;  ///< > 0
  double damping_mn_s_per_mm = 0.0;  ///< ≥ 0
};

/// The layer in series with a surface (header comment; docs/model.md#contact-layer): its
/// compression d_l [mm] is the state. With d linear over an interval of h (slope v = ḋ) the
/// exact solution is
///   d_l(h) = g(h) − τ·g' + (d_l(0) − g(0) + τ·g')·e^{−h/τ},   g = (k_s·d + c_s·v)/K, g' = k_s·v/K,
/// and its interval mean force F̄ = k_l·mean(d_l) + c_l·(d_l(h) − d_l(0))/h is linear in the
/// mean penetration d̄ and in v:
///   F̄ = A·d̄ + B·v + λ·d_l(0),   ψ = (1 − e^{−h/τ})/h,  µ = (k_l·c_s − c_l·k_s)/K,  λ = ψ·µ,
///   A = (k_l − λ)·k_s/K,   B = ((k_l − λ)·c_s + k_s·µ·(ψ·(τ + h/2) − 1))/K,
/// which is law(): stiffness A, damping B, constant λ·d_l(0) (A > 0, B ≥ 0). h = interval_s; for
/// h → 0 (interval_s = 0) ψ = 1/τ, the instantaneous response. With c_s = c_l = 0 (τ = 0): A =
/// k_s·k_l/K, B = λ = 0. Nothing throws or allocates after construction.
///
///   ContactLayer layer({500.0, 0.5}, {3.0, 0.0}, 409.6e-6);
///   ChannelLaw z = layer.law(z_s);   /* integrate */   layer.advance_in_contact(d0, d1, h);
class ContactLayer {
 public:
  /// Throws std::invalid_argument unless both stiffnesses are finite and > 0, both dampings
  /// finite and ≥ 0, interval_s finite and ≥ 0.
  ContactLayer(KelvinVoigt surface, KelvinVoigt layer, double interval_s);

  /// The law over the next interval for a surface at rest_mm (d = rest_mm − q).
  ChannelLaw law(double rest_mm) const;
  /// In contact over dt_s, the penetration going linearly from d0_mm to d1_mm: the exact step.
  void advance_in_contact(double d0_mm, double d1_mm, double dt_s);
  /// Out of contact over dt_s: d_l·e^{−dt·k_l/c_l} (0 at once when c_l = 0).
  void relax_free(double dt_s);

  double compression_mm() const { return d_l_; }
  /// τ = (c_s + c_l)/(k_s + k_l) [s].
  double time_constant_s() const { return tau_s_; }
  /// k_s·k_l/(k_s + k_l): the static stiffness of the chain [mN/mm].
  double static_stiffness_mn_per_mm() const { return k_s_ * k_l_ / k_sum_; }

 private:
  double k_s_, c_s_, k_l_, c_l_;
  double k_sum_, tau_s_;
  double stiffness_, damping_, lambda_;  // A, B, λ of law()
  double d_l_ = 0.0;
};

class Environment {
 public:
  virtual ~Environment() = default;
  /// The law the tip sees over the next interval, given its state now.
  virtual ContactLaw contact_law(const TipState& tip) const = 0;
  /// Advances internal state with the tip's state at the end of an interval of dt_s (the
  /// interval starts at the tip of the previous update(), or at this one for the first).
  /// Neither contact_law() nor update() throws or allocates.
  virtual void update(const TipState& /*tip*/, double /*dt_s*/) {}
  virtual EnvironmentKind kind() const = 0;
  /// The contact layer's compression d_l [mm] (0 without a layer or for kinds it skips).
  virtual double layer_compression_mm() const { return 0.0; }
};

/// interval_s: how long each contact_law() is held (the rig's servo cycle); only the contact
/// layer's law depends on it (0: instantaneous). Throws std::invalid_argument on invalid
/// parameters.
std::unique_ptr<Environment> make_environment(const EnvironmentParams& params,
                                              double interval_s = 0.0);

/// "free", "plane", "wedge", "weight", "probe", "pad" → kind. "plane" and "wedge" are
/// both kPlane (the angle is a parameter; a caller that means a flat plane sets it to
/// 0). Throws std::invalid_argument naming the accepted names.
EnvironmentKind parse_environment_kind(const std::string& name);
const char* environment_kind_name(EnvironmentKind kind);

}  // namespace ipamacs::model
