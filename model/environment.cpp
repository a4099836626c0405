#include "model/environment.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ipamacs::model {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxWedgeAngleDeg = 45.0;
constexpr double kKgPerMg = 1e-6;
constexpr double kMnPerN = 1e3;
// The weight is set down only once the tip sinks this far below the lift-off height, so
// the carried mass does not flicker while the tip hovers there. The force is continuous
// across it (see WeightEnvironment).
constexpr double kWeightHysteresisMm = 1e-3;

struct KindName {
  const char* name;
  EnvironmentKind kind;
};
constexpr KindName kKindNames[] = {
    {"free", EnvironmentKind::kFree},   {"plane", EnvironmentKind::kPlane},
    {"wedge", EnvironmentKind::kPlane}, {"weight", EnvironmentKind::kWeight},
    {"probe", EnvironmentKind::kProbe}, {"pad", EnvironmentKind::kPad},
};

std::string accepted_names() {
  std::string names;
  for (const KindName& k : kKindNames) {
    if (!names.empty()) names += ", ";
    names += k.name;
  }
  return names;
}

[[noreturn]] void reject(const char* field, const char* requirement, double value) {
  std::ostringstream msg;
  msg << "EnvironmentParams." << field << " must be " << requirement << " (got " << value << ")";
  throw std::invalid_argument(msg.str());
}

void require_finite(const char* field, double v) {
  if (!std::isfinite(v)) reject(field, "finite", v);
}
void require_positive(const char* field, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) reject(field, "finite and > 0", v);
}
void require_non_negative(const char* field, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) reject(field, "finite and >= 0", v);
}

// Coulomb friction on the lateral channel, regularised over v_f:
//   F = −µ·N·sign(v)        for |v| ≥ v_f (sliding: a constant for the interval)
//   F = −(µ·N / v_f)·v      for |v| < v_f (sticking: a damping term)
// The sticking part goes into the law's damping, which the sensor integrates
// implicitly with the beam; as an explicit constant, a steep friction law held over a
// servo cycle would kick the light beam back and forth (chatter) instead of sticking.
void add_friction(ChannelLaw& law, double coefficient, double load_mn, double vx_mm_s,
                  double v_f_mm_s) {
  const double limit = coefficient * load_mn;
  if (std::fabs(vx_mm_s) >= v_f_mm_s) {
    law.constant_mn += vx_mm_s > 0 ? -limit : limit;
  } else {
    law.damping_mn_s_per_mm += limit / v_f_mm_s;
  }
}

ChannelLaw spring_law(double stiffness, double rest_mm, double damping) {
  ChannelLaw law;
  law.stiffness_mn_per_mm = stiffness;
  law.rest_mm = rest_mm;
  law.damping_mn_s_per_mm = damping;
  return law;
}

class FreeEnvironment final : public Environment {
 public:
  ContactLaw contact_law(const TipState& /*tip*/) const override { return {}; }
  EnvironmentKind kind() const override { return EnvironmentKind::kFree; }
};

class PlaneEnvironment final : public Environment {
 public:
  explicit PlaneEnvironment(const EnvironmentParams& p)
      : p_(p), tan_alpha_(std::tan(p.wedge_angle_deg * kPi / 180.0)) {}

  ContactLaw contact_law(const TipState& tip) const override {
    const double z_s = p_.surface_z0_mm + tip.x_mm * tan_alpha_;
    ContactLaw law;
    if (!(tip.z_mm <= z_s)) return law;
    law.z = spring_law(p_.contact_stiffness_mn_per_mm, z_s, p_.contact_damping_mn_s_per_mm);
    const double f_n = std::max(tip.normal_force_mn, 0.0);
    law.x.constant_mn = -f_n * tan_alpha_;
    add_friction(law.x, p_.friction_coefficient, f_n, tip.vx_mm_s, p_.friction_velocity_mm_s);
    return law;
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kPlane; }

 private:
  EnvironmentParams p_;
  double tan_alpha_;
};

class ProbeEnvironment final : public Environment {
 public:
  explicit ProbeEnvironment(const EnvironmentParams& p) : p_(p) {}

  ContactLaw contact_law(const TipState& tip) const override {
    ContactLaw law;
    if (tip.z_mm <= p_.probe_z_mm) {
      law.z =
          spring_law(p_.contact_stiffness_mn_per_mm, p_.probe_z_mm, p_.contact_damping_mn_s_per_mm);
    }
    return law;
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kProbe; }

 private:
  EnvironmentParams p_;
};

// Wire of pick-up height h_p and stiffness k_c. Why not simply "carry −m·g above h_p": with
// the beam's k_F ≈ 3 mN/mm a 100 mg weight deflects the tip 0.3 mm below h_p, so such a
// switch has no equilibrium for carriage heights within m·g/k_F above h_p and chatters.
// The taut wire holds the tip at h_p while the tension builds up to m·g, as on the rig.
class WeightEnvironment final : public Environment {
 public:
  explicit WeightEnvironment(const EnvironmentParams& p)
      : p_(p),
        weight_mn_(p.weight_mass_mg * kKgPerMg * p.gravity_m_s2 * kMnPerN),
        mass_kg_(p.weight_mass_mg * kKgPerMg),
        lift_z_mm_(p.weight_pickup_z_mm + weight_mn_ / p.contact_stiffness_mn_per_mm),
        set_down_z_mm_(std::max(p.weight_pickup_z_mm, lift_z_mm_ - kWeightHysteresisMm)),
        swing_rad_s_(std::sqrt(p.gravity_m_s2 / (p.weight_wire_length_mm * 1e-3))) {}

  ContactLaw contact_law(const TipState& tip) const override {
    ContactLaw law;
    if (tip.z_mm >= lift_z_mm_) {
      law.z.constant_mn = -weight_mn_;
      // Swinging after lift-off: the wire, tilted by θ(t) = θ₀·e^{−t/τ}·cos(ω_p·t),
      // pulls the tip sideways with m·g·sin θ (the vertical change, O(θ²), is neglected).
      if (picked_up_ && p_.weight_swing_rad > 0.0) {
        const double t = std::max(tip.time_s - lift_time_s_, 0.0);
        const double theta = p_.weight_swing_rad * std::exp(-t / p_.weight_swing_decay_s) *
                             std::cos(swing_rad_s_ * t);
        law.x.constant_mn = -weight_mn_ * std::sin(theta);
      }
    } else if (tip.z_mm >= p_.weight_pickup_z_mm) {
      law.z = spring_law(p_.contact_stiffness_mn_per_mm, p_.weight_pickup_z_mm,
                         p_.contact_damping_mn_s_per_mm);
    }
    if (carries(tip)) law.z.added_mass_kg = mass_kg_;
    return law;
  }
  void update(const TipState& tip, double /*dt_s*/) override {
    const bool carries_now = carries(tip);
    if (carries_now && !picked_up_) lift_time_s_ = tip.time_s;
    picked_up_ = carries_now;
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kWeight; }
  /// Angular frequency of the swing, √(g/L) [rad/s].
  double swing_rad_s() const { return swing_rad_s_; }

 private:
  bool carries(const TipState& tip) const {
    return tip.z_mm >= (picked_up_ ? set_down_z_mm_ : lift_z_mm_);
  }

  EnvironmentParams p_;
  double weight_mn_;        // m·g
  double mass_kg_;          // m
  double lift_z_mm_;        // h_p + m·g/k_c: the wire tension reaches m·g
  double set_down_z_mm_;    // lift height less the hysteresis (not below h_p)
  double swing_rad_s_;      // pendulum ω_p = √(g/L)
  bool picked_up_ = false;  // the weight hangs on the wire (shows as added_mass_kg)
  double lift_time_s_ = 0.0;
};

class PadEnvironment final : public Environment {
 public:
  explicit PadEnvironment(const EnvironmentParams& p) : p_(p) {}

  ContactLaw contact_law(const TipState& tip) const override {
    ContactLaw law;
    if (!holds(tip)) return law;
    law.z = spring_law(p_.pad_stiffness_mn_per_mm, p_.pad_z_mm, p_.contact_damping_mn_s_per_mm);
    const double load = std::max(tip.normal_force_mn, 0.0) + capacity_mn(tip);
    add_friction(law.x, p_.pad_friction_coefficient, load, tip.vx_mm_s, p_.friction_velocity_mm_s);
    return law;
  }

  void update(const TipState& tip, double dt_s) override {
    attached_ = holds(tip);
    if (!attached_) {
      contact_time_s_ = 0.0;
      peak_load_mn_ = 0.0;
      return;
    }
    if (dt_s > 0.0) contact_time_s_ += dt_s;
    peak_load_mn_ = std::max(peak_load_mn_, p_.pad_stiffness_mn_per_mm * (p_.pad_z_mm - tip.z_mm));
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kPad; }

 private:
  // A: grows with contact time and peak load, falls with the upward (pull-off) speed.
  double capacity_mn(const TipState& tip) const {
    const double growth = 1.0 - std::exp(-contact_time_s_ / p_.pad_adhesion_time_constant_s);
    const double rate = 1.0 + std::max(tip.vz_mm_s, 0.0) / p_.pad_reference_velocity_mm_s;
    return p_.pad_adhesion_per_load * peak_load_mn_ * growth / rate;
  }
  // Pressed in, or attached and stretched by less than the adhesion capacity.
  bool holds(const TipState& tip) const {
    if (tip.z_mm <= p_.pad_z_mm) return true;
    return attached_ && p_.pad_stiffness_mn_per_mm * (tip.z_mm - p_.pad_z_mm) <= capacity_mn(tip);
  }

  EnvironmentParams p_;
  bool attached_ = false;
  double contact_time_s_ = 0.0;  // t_c
  double peak_load_mn_ = 0.0;    // L_peak
};

}  // namespace

void EnvironmentParams::validate() const {
  if (layer.enabled) {
    require_positive("contact_layer stiffness_mn_per_mm", layer.stiffness_mn_per_mm);
    require_non_negative("contact_layer damping_mn_s_per_mm", layer.damping_mn_s_per_mm);
  }
  switch (kind) {
    case EnvironmentKind::kFree:
      return;
    case EnvironmentKind::kPlane:
      require_finite("surface_z0_mm", surface_z0_mm);
      if (!(std::fabs(wedge_angle_deg) < kMaxWedgeAngleDeg)) {
        reject("wedge_angle_deg", "in (-45, 45) deg", wedge_angle_deg);
      }
      require_non_negative("friction_coefficient", friction_coefficient);
      if (!(static_friction_coefficient >= friction_coefficient) ||
          !std::isfinite(static_friction_coefficient)) {
        reject("static_friction_coefficient", ">= friction_coefficient",
               static_friction_coefficient);
      }
      require_positive("contact_stiffness_mn_per_mm", contact_stiffness_mn_per_mm);
      require_non_negative("contact_damping_mn_s_per_mm", contact_damping_mn_s_per_mm);
      require_positive("friction_velocity_mm_s", friction_velocity_mm_s);
      return;
    case EnvironmentKind::kWeight:
      require_positive("weight_mass_mg", weight_mass_mg);
      require_finite("weight_pickup_z_mm", weight_pickup_z_mm);
      require_positive("gravity_m_s2", gravity_m_s2);
      require_positive("contact_stiffness_mn_per_mm", contact_stiffness_mn_per_mm);
      require_non_negative("contact_damping_mn_s_per_mm", contact_damping_mn_s_per_mm);
      require_positive("weight_wire_length_mm", weight_wire_length_mm);
      require_non_negative("weight_swing_rad", weight_swing_rad);
      require_positive("weight_swing_decay_s", weight_swing_decay_s);
      return;
    case EnvironmentKind::kProbe:
      require_finite("probe_z_mm", probe_z_mm);
      require_positive("contact_stiffness_mn_per_mm", contact_stiffness_mn_per_mm);
      require_non_negative("contact_damping_mn_s_per_mm", contact_damping_mn_s_per_mm);
      return;
    case EnvironmentKind::kPad:
      require_finite("pad_z_mm", pad_z_mm);
      require_positive("pad_stiffness_mn_per_mm", pad_stiffness_mn_per_mm);
      require_non_negative("pad_adhesion_per_load", pad_adhesion_per_load);
      require_positive("pad_adhesion_time_constant_s", pad_adhesion_time_constant_s);
      require_non_negative("pad_friction_coefficient", pad_friction_coefficient);
      require_positive("pad_reference_velocity_mm_s", pad_reference_velocity_mm_s);
      require_positive("friction_velocity_mm_s", friction_velocity_mm_s);
      require_non_negative("contact_damping_mn_s_per_mm", contact_damping_mn_s_per_mm);
      return;
  }
  throw std::invalid_argument("EnvironmentParams.kind is not a known environment kind");
}

std::unique_ptr<Environment> make_environment(const EnvironmentParams& params) {
  params.validate();
  switch (params.kind) {
    case EnvironmentKind::kFree:
      return std::make_unique<FreeEnvironment>();
    case EnvironmentKind::kPlane:
      return std::make_unique<PlaneEnvironment>(params);
    case EnvironmentKind::kWeight:
      return std::make_unique<WeightEnvironment>(params);
    case EnvironmentKind::kProbe:
      return std::make_unique<ProbeEnvironment>(params);
    case EnvironmentKind::kPad:
      return std::make_unique<PadEnvironment>(params);
  }
  throw std::invalid_argument("EnvironmentParams.kind is not a known environment kind");
}

EnvironmentKind parse_environment_kind(const std::string& name) {
  for (const KindName& k : kKindNames) {
    if (name == k.name) return k.kind;
  }
  throw std::invalid_argument("unknown environment '" + name +
                              "' (expected one of: " + accepted_names() + ")");
}

const char* environment_kind_name(EnvironmentKind kind) {
  switch (kind) {
    case EnvironmentKind::kFree:
      return "free";
    case EnvironmentKind::kPlane:
      return "plane";
    case EnvironmentKind::kWeight:
      return "weight";
    case EnvironmentKind::kProbe:
      return "probe";
    case EnvironmentKind::kPad:
      return "pad";
  }
  return "unknown";
}

}  // namespace ipamacs::model
