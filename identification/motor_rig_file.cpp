#include "identification/motor_rig_file.h"

#include "identification/rig_overlay.h"

namespace ipamacs::identification {

std::string motor_rig_file(const MotorFitResult& result, const std::string& base_rig,
                           model::Axis axis, const std::vector<std::string>& sources) {
  const model::DriveParams& d = result.fitted.drive;
  const std::string a = "axes." + std::string(1, model::axis_name(axis)) + ".";
  std::vector<std::string> comment{"Written by `ipamacs fit motor`: the " +
                                   std::string(1, model::axis_name(axis)) +
                                   " motor's parameters fitted from"};
  for (const std::string& s : sources) comment.push_back("  " + s);
  comment.push_back("on top of the base rig below. Use it wherever --rig is accepted.");
  std::vector<RigOverlayTable> tables{
      {a + "friction",
       {{"viscous_nm_s_per_rad", d.friction.viscous_nm_s_per_rad},
        {"coulomb_nm", d.friction.coulomb_nm},
        {"static_nm", d.friction.static_nm}}},
      {a + "dead_zone", {{"upper_v", d.dead_zone.upper_v}, {"lower_v", d.dead_zone.lower_v}}},
      {a + "backlash", {{"velocity_rad_s", d.velocity_backlash_rad_s}}}};
  bool motor = false;
  for (const FittedValue& v : result.values) {
    motor = motor || v.parameter == MotorParameter::kResistance ||
            v.parameter == MotorParameter::kInductance || v.parameter == MotorParameter::kBackEmf ||
            v.parameter == MotorParameter::kInertia;
  }
  if (motor) {
    tables.push_back({a + "motor",
                      {{"resistance_ohm", d.resistance_ohm},
                       {"inductance_h", d.inductance_h},
                       {"back_emf_v_s_per_rad", d.back_emf_v_s_per_rad},
                       {"torque_constant_nm_per_a", d.torque_constant_nm_per_a},
                       {"rotor_inertia_kg_m2", d.rotor_inertia_kg_m2}}});
  }
  // The uncertainty of what was fitted (the torque constant follows the back EMF: Km = Ke).
  model::RigFitUncertainty u;
  std::vector<std::size_t> from;  // u's entry → result.values index
  for (std::size_t i = 0; i < result.values.size(); ++i) {
    const FittedValue& v = result.values[i];
    std::vector<std::string> keys;
    switch (v.parameter) {
      case MotorParameter::kViscous:
        keys = {"friction.viscous_nm_s_per_rad"};
        break;
      case MotorParameter::kCoulomb:
        keys = {"friction.coulomb_nm"};
        break;
      case MotorParameter::kStatic:
        keys = {"friction.static_nm"};
        break;
      case MotorParameter::kUpper:
        keys = {"dead_zone.upper_v"};
        break;
      case MotorParameter::kLower:
        keys = {"dead_zone.lower_v"};
        break;
      case MotorParameter::kBacklash:
        keys = {"backlash.velocity_rad_s"};
        break;
      case MotorParameter::kResistance:
        keys = {"motor.resistance_ohm"};
        break;
      case MotorParameter::kInductance:
        keys = {"motor.inductance_h"};
        break;
      case MotorParameter::kBackEmf:
        keys = {"motor.back_emf_v_s_per_rad", "motor.torque_constant_nm_per_a"};
        break;
      case MotorParameter::kInertia:
        keys = {"motor.rotor_inertia_kg_m2"};
        break;
    }
    for (const std::string& k : keys) {
      u.keys.push_back(a + k);
      u.values.push_back(v.value);
      u.std_errors.push_back(v.standard_error);
      from.push_back(i);
    }
  }
  const std::size_t p = result.values.size(), q = u.keys.size();
  const bool defined = result.covariance_ok && result.correlation.size() == p * p;
  if (defined) {
    u.correlation.resize(q * q);
    for (std::size_t i = 0; i < q; ++i) {
      for (std::size_t j = 0; j < q; ++j) {
        u.correlation[i * q + j] = result.correlation[from[i] * p + from[j]];
      }
    }
  }
  return rig_overlay_text(comment, base_rig, tables, defined ? &u : nullptr);
}

}  // namespace ipamacs::identification
