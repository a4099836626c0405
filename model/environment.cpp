#include "model/environment.h"

#include <algorithm>
#include <cmath>
#include <optional>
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

// Coulomb friction with stiction on the lateral channel (docs/model.md#stick-slip), regularised
// over v_f:
//   F = −µ·N·sign(v)        for |v| ≥ v_f (sliding: a constant for the interval)
//   F = −(µ_s·N / v_f)·v    for |v| < v_f (sticking: a damping term, up to µ_s·N at v_f)
// The sticking part goes into the law's damping, which the sensor integrates
// implicitly with the beam; as an explicit constant, a steep friction law held over a
// servo cycle would kick the light beam back and forth (chatter) instead of sticking.
void add_friction(ChannelLaw& law, double coefficient, double static_coefficient, double load_mn,
                  double vx_mm_s, double v_f_mm_s) {
  if (std::fabs(vx_mm_s) >= v_f_mm_s) {
    const double limit = coefficient * load_mn;
    law.constant_mn += vx_mm_s > 0 ? -limit : limit;
  } else {
    law.damping_mn_s_per_mm += static_coefficient * load_mn / v_f_mm_s;
  }
}

ChannelLaw spring_law(double stiffness, double rest_mm, double damping) {
  ChannelLaw law;
  law.stiffness_mn_per_mm = stiffness;
  law.rest_mm = rest_mm;
  law.damping_mn_s_per_mm = damping;
  return law;
}

// An environment's contact layer (absent unless [contact_layer] enabled) and the tip's
// penetration and contact at the last update(), i.e. at the start of the interval the next
// update() closes (see Environment::update).
class LayerTrack {
 public:
  LayerTrack(const EnvironmentParams& p, KelvinVoigt surface, double interval_s) {
    if (p.layer.enabled) {
      layer_.emplace(surface, KelvinVoigt{p.layer.stiffness_mn_per_mm, p.layer.damping_mn_s_per_mm},
                     interval_s);
    }
  }
  bool enabled() const { return layer_.has_value(); }
  ChannelLaw law(double rest_mm) const { return layer_->law(rest_mm); }
  double compression_mm() const { return layer_ ? layer_->compression_mm() : 0.0; }
  // Closes the interval that started at the previous call (or at this one): in contact over it
  // if the tip was in contact at its start (the law was held in contact, even past the surface).
  void update(bool in_contact_at_end, double d_end_mm, double dt_s) {
    if (!layer_) return;
    const bool held = started_ ? in_contact_ : in_contact_at_end;
    const double d0 = started_ ? d_mm_ : d_end_mm;
    if (held) {
      layer_->advance_in_contact(d0, d_end_mm, dt_s);
    } else {
      layer_->relax_free(dt_s);
    }
    mark(in_contact_at_end, d_end_mm);
  }
  // Records the start of the next interval without advancing (the pad decides its contact
  // after its own state update).
  void mark(bool in_contact, double d_mm) {
    started_ = true;
    in_contact_ = in_contact;
    d_mm_ = d_mm;
  }

 private:
  std::optional<ContactLayer> layer_;
  bool started_ = false;
  bool in_contact_ = false;
  double d_mm_ = 0.0;
};

class FreeEnvironment final : public Environment {
 public:
  ContactLaw contact_law(const TipState& /*tip*/) const override { return {}; }
  EnvironmentKind kind() const override { return EnvironmentKind::kFree; }
};

class PlaneEnvironment final : public Environment {
 public:
  PlaneEnvironment(const EnvironmentParams& p, double interval_s)
      : p_(p),
        tan_alpha_(std::tan(p.wedge_angle_deg * kPi / 180.0)),
        layer_(p, {p.contact_stiffness_mn_per_mm, p.contact_damping_mn_s_per_mm}, interval_s) {}

  ContactLaw contact_law(const TipState& tip) const override {
    const double z_s = surface_mm(tip);
    ContactLaw law;
    if (!(tip.z_mm <= z_s)) return law;
    law.z = layer_.enabled()
                ? layer_.law(z_s)
                : spring_law(p_.contact_stiffness_mn_per_mm, z_s, p_.contact_damping_mn_s_per_mm);
    const double f_n = std::max(tip.normal_force_mn, 0.0);
    law.x.constant_mn = -f_n * tan_alpha_;
    add_friction(law.x, p_.friction_coefficient, p_.static_friction_coefficient, f_n, tip.vx_mm_s,
                 p_.friction_velocity_mm_s);
    return law;
  }
  void update(const TipState& tip, double dt_s) override {
    const double z_s = surface_mm(tip);
    layer_.update(tip.z_mm <= z_s, z_s - tip.z_mm, dt_s);
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kPlane; }
  double layer_compression_mm() const override { return layer_.compression_mm(); }

 private:
  double surface_mm(const TipState& tip) const { return p_.surface_z0_mm + tip.x_mm * tan_alpha_; }

  EnvironmentParams p_;
  double tan_alpha_;
  LayerTrack layer_;
};

class ProbeEnvironment final : public Environment {
 public:
  ProbeEnvironment(const EnvironmentParams& p, double interval_s)
      : p_(p),
        layer_(p, {p.contact_stiffness_mn_per_mm, p.contact_damping_mn_s_per_mm}, interval_s) {}

  ContactLaw contact_law(const TipState& tip) const override {
    ContactLaw law;
    if (tip.z_mm <= p_.probe_z_mm) {
      law.z = layer_.enabled() ? layer_.law(p_.probe_z_mm)
                               : spring_law(p_.contact_stiffness_mn_per_mm, p_.probe_z_mm,
                                            p_.contact_damping_mn_s_per_mm);
    }
    return law;
  }
  void update(const TipState& tip, double dt_s) override {
    layer_.update(tip.z_mm <= p_.probe_z_mm, p_.probe_z_mm - tip.z_mm, dt_s);
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kProbe; }
  double layer_compression_mm() const override { return layer_.compression_mm(); }

 private:
  EnvironmentParams p_;
  LayerTrack layer_;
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
  PadEnvironment(const EnvironmentParams& p, double interval_s)
      : p_(p), layer_(p, {p.pad_stiffness_mn_per_mm, p.contact_damping_mn_s_per_mm}, interval_s) {}

  ContactLaw contact_law(const TipState& tip) const override {
    ContactLaw law;
    if (!holds(tip)) return law;
    law.z = layer_.enabled() ? layer_.law(p_.pad_z_mm)
                             : spring_law(p_.pad_stiffness_mn_per_mm, p_.pad_z_mm,
                                          p_.contact_damping_mn_s_per_mm);
    const double load = std::max(tip.normal_force_mn, 0.0) + capacity_mn(tip);
    add_friction(law.x, p_.pad_friction_coefficient, p_.pad_friction_coefficient, load, tip.vx_mm_s,
                 p_.friction_velocity_mm_s);
    return law;
  }

  void update(const TipState& tip, double dt_s) override {
    // The layer first, over the interval that ends here; the pad's own state then sees the
    // pad's share of the penetration.
    layer_.update(layer_.enabled() && holds(tip), p_.pad_z_mm - tip.z_mm, dt_s);
    attached_ = holds(tip);
    if (!attached_) {
      contact_time_s_ = 0.0;
      peak_load_mn_ = 0.0;
    } else {
      if (dt_s > 0.0) contact_time_s_ += dt_s;
      peak_load_mn_ = std::max(peak_load_mn_, elastic_load_mn(tip));
    }
    if (layer_.enabled()) layer_.mark(holds(tip), p_.pad_z_mm - tip.z_mm);
  }
  EnvironmentKind kind() const override { return EnvironmentKind::kPad; }
  double layer_compression_mm() const override { return layer_.compression_mm(); }

 private:
  // The pad's elastic load k_p·d_s, d_s = (z_p − z) − d_l its own share of the penetration
  // (d_l = 0 without a layer); < 0 in tension.
  double elastic_load_mn(const TipState& tip) const {
    if (!layer_.enabled()) return p_.pad_stiffness_mn_per_mm * (p_.pad_z_mm - tip.z_mm);
    return p_.pad_stiffness_mn_per_mm * ((p_.pad_z_mm - tip.z_mm) - layer_.compression_mm());
  }
  // A: grows with contact time and peak load, falls with the upward (pull-off) speed.
  double capacity_mn(const TipState& tip) const {
    const double growth = 1.0 - std::exp(-contact_time_s_ / p_.pad_adhesion_time_constant_s);
    const double rate = 1.0 + std::max(tip.vz_mm_s, 0.0) / p_.pad_reference_velocity_mm_s;
    return p_.pad_adhesion_per_load * peak_load_mn_ * growth / rate;
  }
  // Pressed in, or attached and stretched by less than the adhesion capacity.
  bool holds(const TipState& tip) const {
    if (tip.z_mm <= p_.pad_z_mm) return true;
    if (!layer_.enabled()) {
      return attached_ && p_.pad_stiffness_mn_per_mm * (tip.z_mm - p_.pad_z_mm) <= capacity_mn(tip);
    }
    return attached_ && -elastic_load_mn(tip) <= capacity_mn(tip);
  }

  EnvironmentParams p_;
  LayerTrack layer_;
  bool attached_ = false;
  double contact_time_s_ = 0.0;  // t_c
  double peak_load_mn_ = 0.0;    // L_peak
};

}  // namespace

ContactLayer::ContactLayer(KelvinVoigt surface, KelvinVoigt layer, double interval_s)
    : k_s_(surface.stiffness_mn_per_mm),
      c_s_(surface.damping_mn_s_per_mm),
      k_l_(layer.stiffness_mn_per_mm),
      c_l_(layer.damping_mn_s_per_mm) {
  const auto check = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("ContactLayer: ") + what);
  };
  check(k_s_ > 0.0 && std::isfinite(k_s_), "the surface stiffness must be finite and > 0");
  check(c_s_ >= 0.0 && std::isfinite(c_s_), "the surface damping must be finite and >= 0");
  check(k_l_ > 0.0 && std::isfinite(k_l_), "the layer stiffness must be finite and > 0");
  check(c_l_ >= 0.0 && std::isfinite(c_l_), "the layer damping must be finite and >= 0");
  check(interval_s >= 0.0 && std::isfinite(interval_s), "interval_s must be finite and >= 0");
  k_sum_ = k_s_ + k_l_;
  tau_s_ = (c_s_ + c_l_) / k_sum_;
  if (tau_s_ == 0.0) {  // two springs: the series spring, no state in the force
    stiffness_ = k_s_ * k_l_ / k_sum_;
    damping_ = 0.0;
    lambda_ = 0.0;
    return;
  }
  const double h = interval_s;
  // ψ = (1 − e^{−h/τ})/h, ψ·(τ + h/2) − 1; both → their h → 0 limits 1/τ and 0.
  const double psi = h > 0.0 ? -std::expm1(-h / tau_s_) / h : 1.0 / tau_s_;
  const double excess = h > 0.0 ? psi * (tau_s_ + 0.5 * h) - 1.0 : 0.0;
  const double mu = (k_l_ * c_s_ - c_l_ * k_s_) / k_sum_;
  lambda_ = psi * mu;
  stiffness_ = (k_l_ - lambda_) * k_s_ / k_sum_;
  damping_ = std::max(((k_l_ - lambda_) * c_s_ + k_s_ * mu * excess) / k_sum_, 0.0);
}

ChannelLaw ContactLayer::law(double rest_mm) const {
  ChannelLaw law = spring_law(stiffness_, rest_mm, damping_);
  law.constant_mn = lambda_ * d_l_;
  return law;
}

void ContactLayer::advance_in_contact(double d0_mm, double d1_mm, double dt_s) {
  if (!(dt_s > 0.0)) return;
  if (tau_s_ == 0.0) {
    d_l_ = k_s_ * d1_mm / k_sum_;
    return;
  }
  const double v = (d1_mm - d0_mm) / dt_s;
  const double g0 = (k_s_ * d0_mm + c_s_ * v) / k_sum_;
  const double g1 = (k_s_ * d1_mm + c_s_ * v) / k_sum_;
  const double tau_g = tau_s_ * k_s_ * v / k_sum_;  // τ·g'
  d_l_ = g1 - tau_g + (d_l_ - g0 + tau_g) * std::exp(-dt_s / tau_s_);
}

void ContactLayer::relax_free(double dt_s) {
  if (!(dt_s > 0.0)) return;
  d_l_ = c_l_ > 0.0 ? d_l_ * std::exp(-dt_s * k_l_ / c_l_) : 0.0;
}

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

std::unique_ptr<Environment> make_environment(const EnvironmentParams& params, double interval_s) {
  params.validate();
  if (!(interval_s >= 0.0) || !std::isfinite(interval_s)) {
    reject("(make_environment) interval_s", "finite and >= 0", interval_s);
  }
  switch (params.kind) {
    case EnvironmentKind::kFree:
      return std::make_unique<FreeEnvironment>();
    case EnvironmentKind::kPlane:
      return std::make_unique<PlaneEnvironment>(params, interval_s);
    case EnvironmentKind::kWeight:
      return std::make_unique<WeightEnvironment>(params);
    case EnvironmentKind::kProbe:
      return std::make_unique<ProbeEnvironment>(params, interval_s);
    case EnvironmentKind::kPad:
      return std::make_unique<PadEnvironment>(params, interval_s);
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
